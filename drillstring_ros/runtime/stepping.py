"""The node's stepping loop, without ROS: pacing, commands, pause, reset policy, accounting.

One thread runs :meth:`SteppingLoop.run`. It advances a :class:`~drillstring_ros.dynamics.evolve.
SampleStream` (the stream of ``drillstring simulate``: one sample per control period, the lateral
profile by the same schedule), hands each sample to ``publish`` and the recorders, and waits as
the real-time factor asks; ``intake`` takes the commands received at the start of each period
(free running: of every ``pacing.FREE_PERIODS`` periods, computed in one compiled call, whose
samples the ``emitter`` thread publishes and records while the next call runs: the compiled
call releases the GIL).
Other threads (the ROS callbacks) only call the small methods ``request_reset``, ``pause``,
``step``, ``cancel_step`` (:mod:`~drillstring_ros.runtime.loop_requests`), ``update``,
``record``, ``snapshot`` and the command intake ``setpoints``, which exchange values under
locks and never wait for the model. In lock-step (:mod:`~drillstring_ros.runtime.lockstep`)
each period waits for the answers to the state published last. Wall time comes from ``clock``
and waits go through ``wait`` (a fake clock in tests).
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import threading
import time
import traceback
from collections.abc import Callable
from typing import Any

from drillstring_ros.analysis.summary import RunSummary
from drillstring_ros.config import Config
from drillstring_ros.dynamics.evolve import SampleStream
from drillstring_ros.dynamics.simulator import Simulator, SolverError
from drillstring_ros.recorders.sinks import OpenSink
from drillstring_ros.runtime.accounting import Logger, RunStats, Snapshot, Throttle
from drillstring_ros.runtime.emitter import Emitter
from drillstring_ros.runtime.lockstep import Lockstep, topic_list
from drillstring_ros.runtime.loop_requests import LoopRequests
from drillstring_ros.runtime.metrics_window import MetricsWindow
from drillstring_ros.runtime.pacing import Pacer, free_periods
from drillstring_ros.runtime.priority import ThreadPriority
from drillstring_ros.runtime.service_requests import ResetRequest, StepRequest, reset_simulator
from drillstring_ros.runtime.setpoints import SetpointIntake
from drillstring_ros.stream import Event, Sample, play, write_samples

PAUSE_POLL = 0.1  # s of wall time between looks at the pause flag while paused
EXIT_OK, EXIT_SOLVER = 0, 1


class SteppingLoop(LoopRequests):
    """The simulator of a node run: see the module docstring. ``values`` are the parameter
    values (:mod:`drillstring_ros.runtime.options`); ``publish(sample, lateral)`` gets every
    sample, stamped with the node's time (monotonic across resets)."""

    def __init__(
        self,
        sim: Simulator,
        values: dict[str, Any],
        publish: Callable[[Sample, bool], None],
        sinks: list[OpenSink],
        log: Logger,
        stop: threading.Event,
        clock: Callable[[], float] = time.monotonic,
        cpu_clock: Callable[[], float] = time.thread_time,
        wait: Callable[[float], Any] | None = None,
        intake: Callable[[], None] = lambda: None,
    ) -> None:
        self.sim = sim
        self.config: Config = sim.config
        self.sinks = sinks
        self.log = log
        self.stop = stop
        self.clock = clock
        self.cpu_clock = cpu_clock
        self.wake = threading.Event()
        self.wait = self.wake.wait if wait is None else wait
        self.throttle = Throttle(clock)
        self.summary = RunSummary()
        self.priority = ThreadPriority(log)
        self.emitter = Emitter('drillstring_sim_publish')
        self.exit_code = EXIT_OK
        self._publish = publish
        self._intake = intake
        self._lock = threading.Lock()
        self._values = dict(values)
        self._stats = RunStats()
        self._events: collections.deque[Event] = collections.deque()
        self._paused = bool(values.get('start_paused', False))
        self._steps: StepRequest | None = None
        self._reset: ResetRequest | None = None
        self._failure: str | None = None
        self._sink_errors: dict[str, str] = {}
        self.setpoints = SetpointIntake(self.node_time, self.record, log, self.throttle)
        self.metrics = MetricsWindow(self.record)
        self.lockstep = (
            Lockstep(topic_list(values['lockstep_topics']), values['lockstep_timeout'], clock)
            if values.get('lockstep')
            else None
        )

    # -- called from other threads ----------------------------------------------------------

    def update(self, values: dict[str, Any]) -> None:
        """New parameter values (those that apply now do at the next control period)."""
        with self._lock:
            self._values.update(values)
        self.wake.set()

    def record(self, event: Event) -> None:
        """An event for the recorders (if any), written by the stepping thread."""
        if self.sinks:
            self._events.append(event)

    def node_time(self) -> float:
        """Simulated time (s) of the last sample computed, monotonic across resets."""
        with self._lock:
            return self._stats.node_time

    def snapshot(self, reset_peaks: bool = False) -> Snapshot:
        """The counters and state now; ``reset_peaks`` starts new maxima of step cost and
        iterations."""
        with self._lock:
            stats = dataclasses.replace(self._stats, **self.setpoints.counts())
            if reset_peaks:
                self._stats.cost_max = 0.0
                self._stats.iterations_max = 0
            paused, target, failure = self._paused, self._values['real_time_factor'], self._failure
        sim = self.sim
        return Snapshot(
            stats,
            paused,
            target,
            failure,
            sim.realization,
            sim.seed,
            sim.config.uncertainty.delta,
            sim.stats,
        )

    @property
    def sink_errors(self) -> dict[str, str]:
        return dict(self._sink_errors)

    # -- the stepping thread ----------------------------------------------------------------

    def run(self) -> None:
        """The loop, until ``stop`` is set, ``duration`` is reached or the solver fails."""
        try:
            try:
                self._loop()
            finally:
                self.emitter.settle()
        except SolverError as exc:
            self.fail(f'solver error at t = {self._stats.node_time:.6f} s: {exc}')
        except Exception as exc:  # a bug: keep the traceback in the log
            self.fail(f'{type(exc).__name__}: {exc}\n{traceback.format_exc()}')

    def fail(self, text: str) -> None:
        """Log ``text`` (first line: the reason), stop the run with exit code 1."""
        self.log.error(text)
        with self._lock:
            self._failure = text.splitlines()[0]
            self.exit_code = EXIT_SOLVER
        self.stop.set()

    def _stream(self, values: dict[str, Any]) -> SampleStream:
        self.metrics.restart(self.config, values)
        self.setpoints.limit(self.config.operation.max_top_speed)
        take = functools.partial(self.setpoints.take, self.sim)
        return SampleStream(self.sim, values['publish_rate'], values['lateral_rate'], take)

    def _loop(self) -> None:
        pacer = Pacer(clock=self.clock)
        offset = 0.0  # node time = offset + simulator time: monotonic across resets
        with self._lock:
            values = dict(self._values)
        stream_key = (values['publish_rate'], values['lateral_rate'])
        stream = self._stream(values)
        while self._held() and not self.stop.is_set():  # a paused start publishes nothing
            self._intake()
            self.wait(PAUSE_POLL)
        self._emit([stream.current()], offset)
        paced: float | None = None  # the real-time factor of the pacer's anchor, None: none
        warm = False  # the first period (JIT compilation, caches) is not paced
        behind = False  # the schedule was re-anchored since `paced` was set: the model is slower
        while not self.stop.is_set():
            self.wake.clear()
            self._intake()
            with self._lock:
                values = dict(self._values)
                request, self._reset = self._reset, None
                paused = self._paused
                step = self._steps if paused else None
            rtf = values['real_time_factor']
            key = (values['publish_rate'], values['lateral_rate'])
            free = rtf == 0.0 and request is None and not paused and key == stream_key
            free &= self.lockstep is None
            if not free:  # the samples of the last free-running call are out (module docstring)
                self.emitter.settle()
                self._drain()
            pacing = rtf > 0.0 and not behind and step is None  # never while stepping flat out
            self.priority.want(values['thread_priority'] if pacing else 0)
            if request is not None:
                before, began = self._stats.node_time, self.clock()
                try:
                    sample = self._apply_reset(request, values)
                finally:
                    request.done.set()
                offset = before + 1.0 / values['publish_rate'] - sample.time
                if request.time:  # node time 0 at the state (the next sample is one period on)
                    offset, before = -sample.time, -1.0 / values['publish_rate']
                    if self.lockstep is not None:
                        self.lockstep.restart()
                stream_key, stream = key, self._stream(values)
                self._emit([stream.current()], offset)
                # the reset state is due one period after `before` on the running schedule, so
                # the time the reset took is caught up; a new schedule after a long rebuild
                if paced != rtf or self.clock() - began > pacer.max_lag or request.time:
                    pacer.anchor(before, rtf)
                    paced, behind = rtf, False
                behind |= self._pace(pacer, offset + sample.time)
            if paused and step is None:
                self.wait(PAUSE_POLL)
                paced = None  # resumed at the asked pace, without catching up on the pause
                continue
            if key != stream_key:
                stream_key, stream = key, self._stream(values)
                stream.current()  # already published
            if paced != rtf:
                pacer.anchor(self._stats.node_time, rtf)
                paced, behind = rtf, False
            period0 = self.clock()  # the wall time of the period, lock-step's wait included
            if self.lockstep is not None and not self._answered():
                continue  # interrupted: a pause, a reset, a step or the end
            most = free_periods(values, offset + self.sim.time) if free else 1
            wall0, cpu0 = self.clock(), self.cpu_clock()
            try:
                samples, error = stream.advance(most)
            except ValueError as exc:  # a setpoint the simulator refused; the period is redone
                self.setpoints.speed_refused()
                if self.throttle.ready('setpoint'):
                    self.log.warning(f'setpoint refused by the simulator: {exc}')
                continue
            cost, step_cpu = self.clock() - wall0, self.cpu_clock() - cpu0
            if free:
                self.emitter.hand(functools.partial(self._output, samples, offset))
                self._count(samples, offset)
            else:
                self._emit(samples, offset)
            with self._lock:
                for sample, _ in samples:
                    self._stats.account(cost / len(samples), sample.iterations)
            if error is not None:
                raise error
            node_time = offset + sample.time
            if 0.0 < values['duration'] <= node_time + 1e-9:
                self.log.info(f'duration {values["duration"]} s reached')
                self.stop.set()
                break
            if step is not None:
                self._stepped(step)
                paced = None
                continue
            if not warm:
                warm = True
                pacer.anchor(node_time, rtf)
                continue
            behind |= self._pace(pacer, node_time)
            with self._lock:
                s = self._stats
                s.overruns = pacer.overruns
                s.run_sim += len(samples) / values['publish_rate']
                s.run_wall += self.clock() - period0
                s.run_cpu += self.cpu_clock() - cpu0
                s.run_step_cpu += step_cpu
                s.publish_cpu = self.emitter.cpu

    def _answered(self) -> bool:
        """Lock-step: wait for the answers to the last state; False when interrupted."""
        answered = self.lockstep.hold(self._intake, self.wait, self.wake.is_set)
        if answered is False and self.throttle.ready('lockstep'):
            missing = ', '.join(self.lockstep.missing())
            self.log.warning(
                f'lockstep: no answer on {missing} to the state of t = '
                f'{self._stats.node_time:.3f} s within {self.lockstep.timeout:g} s; going on '
                f'with the last commands ({self.lockstep.timeouts} timeouts so far)'
            )
        return answered is not None

    def _pace(self, pacer: Pacer, node_time: float) -> bool:
        """Wait until ``node_time`` is due; warn (throttled) when behind by more than 1 s.
        Returns whether the schedule was re-anchored (behind)."""
        report = pacer.after_step(node_time)
        if report.overrun and self.throttle.ready('pace'):
            self.log.warning(
                f'cannot keep real_time_factor {pacer.rtf:g}: {report.lag:.3f} s behind; '
                'simulated time stays consistent, the run is slower than asked'
            )
        if report.delay > 0.0:
            self.wait(report.delay)
        return report.overrun

    def _apply_reset(self, request: ResetRequest, values: dict[str, Any]) -> Sample:
        """A new initial state (``service_requests.reset_simulator``; the state kept unless
        ``request.state``), answered in ``request``."""
        if request.state:
            reset = reset_simulator(self.sim, self.config, values, values['reset_germ'] == 'same')
            self.sim, self.config, sample, what = reset
        else:
            sample, what = self.sim.sample(), 'the state kept'
        what += ', time 0' if request.time else ''
        with self._lock:
            self._stats.resets += 1
        request.ok = True
        request.message = f'reset at t = {self._stats.node_time:.3f} s: {what}'
        self.log.info(request.message)
        return sample

    def _emit(self, samples: list[tuple[Sample, bool]], offset: float) -> None:
        """Publish, record and count samples (node time ``offset`` + their time)."""
        self._output(samples, offset)
        self._count(samples, offset)
        if self.lockstep is not None:
            self.lockstep.expect(offset + samples[-1][0].time)

    def _output(self, samples: list[tuple[Sample, bool]], offset: float) -> None:
        """Publish and record samples, then the events queued (the emitter's job in free
        running, while the stepping thread counts them)."""
        published = []
        for sample, lateral in samples:
            t = offset + sample.time
            shifted = sample if t == sample.time else dataclasses.replace(sample, time=t)
            self._publish(shifted, lateral)
            self.summary.add(shifted)
            published.append((shifted, lateral))
        for opened in self.sinks:
            write_samples(opened.sink, published)
        self.metrics.add([sample for sample, _ in published])
        self._drain()

    def _count(self, samples: list[tuple[Sample, bool]], offset: float) -> None:
        """The node time and the stall counts of samples computed (the stepping thread)."""
        with self._lock:
            for sample, _ in samples:
                self._stats.node_time = offset + sample.time
                self._stats.bit_stalled = sample.stalled
                self._stats.stalled_samples += sample.stalled

    def _drain(self) -> None:
        """Feed the queued events to the recorders and report a recorder that stopped."""
        events = self._events
        play([o.sink for o in self.sinks], (events.popleft() for _ in range(len(events))))
        for kind, where, sink in self.sinks:
            if sink.error and kind not in self._sink_errors:
                self._sink_errors[kind] = sink.error
                self.log.error(f'{kind} recording to {where} stopped: {sink.error}')

    # -- the end ----------------------------------------------------------------------------

    def finish(self) -> None:
        """After the stepping thread ended: answer a pending reset, write what is queued, close
        the recorders."""
        with self._lock:
            request, self._reset = self._reset, None
            step, self._steps = self._steps, None
        for pending in (request, step):
            if pending is not None:
                pending.done.set()
        self.emitter.close()
        self._drain()
        for opened in self.sinks:
            opened.sink.close()
        self._drain()
