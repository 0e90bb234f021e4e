"""The node's stepping loop without ROS, under a fake wall clock: pacing, resets, pause, commands.

The fake clock stands still while the model computes and advances by exactly what the loop asks
to wait, so every wall-clock figure below is a closed form of the real-time factor.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

from drillstring_ros.analysis.metrics import SlidingMetrics
from drillstring_ros.config import load_config, replace
from drillstring_ros.dynamics.evolve import evolve
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.runtime.accounting import WARN_PERIOD
from drillstring_ros.runtime.options import SPECS, config_defaults
from drillstring_ros.runtime.pacing import FREE_PERIODS
from drillstring_ros.runtime.stepping import SteppingLoop

CONFIG = load_config()
RATE = 100.0
PERIOD = 1.0 / RATE


class FakeTime:
    """Wall and CPU clock of the loop; ``at(t, action)`` runs an action once the clock reaches
    ``t`` (s), from inside a wait, as a callback of another thread would interleave."""

    def __init__(self) -> None:
        self.now = 1000.0
        self.actions: list[tuple[float, object]] = []

    def __call__(self) -> float:
        return self.now

    def at(self, t: float, action) -> None:
        self.actions.append((self.now + t, action))
        self.actions.sort(key=lambda a: a[0])

    def wait(self, timeout: float) -> bool:
        self.now += timeout
        while self.actions and self.actions[0][0] <= self.now + 1e-12:
            self.actions.pop(0)[1]()
        return False


class WantedPriority:
    """Records the scheduling the loop asks for (the test process keeps its own)."""

    def __init__(self, run: Run) -> None:
        self.run = run

    def want(self, priority: int) -> None:
        changes = self.run.priorities
        if not changes or changes[-1][1] != priority:
            t = self.run.published[-1][0] if self.run.published else 0.0
            changes.append((round(t, 6), priority))


class Run:
    """A loop on the default scenario with a fake clock; ``published`` holds (node time, fake
    wall time, sample, lateral) of every sample."""

    def __init__(self, sim: Simulator | None = None, intake=lambda: None, **values) -> None:
        self.time = FakeTime()
        self.published: list[tuple[float, float, object, bool]] = []
        self.metrics: list = []
        self.log = logging.getLogger('test_stepping_loop')
        v = {s.name: s.default for s in SPECS} | config_defaults(CONFIG)
        v.update(publish_rate=RATE, lateral_rate=10.0, real_time_factor=1.0)
        v.update(values)
        self.loop = SteppingLoop(
            sim or Simulator(CONFIG),
            v,
            self._publish,
            [],
            self.log,
            threading.Event(),
            clock=self.time,
            cpu_clock=self.time,
            wait=self.time.wait,
            intake=intake,
        )
        self.loop.metrics.publish = self.metrics.append
        self.priorities: list[tuple[float, int]] = []  # (node time, priority) of every change
        self.loop.priority = WantedPriority(self)

    def _publish(self, sample, lateral: bool) -> None:
        self.published.append((sample.time, self.time.now, sample, lateral))

    def run(self) -> None:
        self.loop.run()
        assert self.loop.exit_code == 0


def stamps(run: Run) -> np.ndarray:
    return np.array([p[0] for p in run.published])


def walls(run: Run) -> np.ndarray:
    return np.array([p[1] for p in run.published])


PROFILES = ('lateral_y', 'lateral_z', 'radial')


def assert_stream_of_evolve(run: Run, duration: float) -> None:
    """The samples published are those of ``evolve`` bit for bit; the lateral profiles are
    computed for the samples that carry one (those published on the lateral topic) only."""
    offline = list(evolve(Simulator(CONFIG), RATE, 10.0, duration))
    assert len(run.published) == len(offline) == round(duration * RATE) + 1
    for (_, _, sample, lateral), (expected, expected_lateral) in zip(
        run.published, offline, strict=True
    ):
        assert lateral == expected_lateral
        for field in dataclasses.fields(sample):
            name = field.name
            if name in PROFILES and not lateral:
                assert getattr(sample, name).size == 0, name
            else:
                assert np.array_equal(getattr(sample, name), getattr(expected, name)), name


def test_the_stream_is_that_of_evolve_and_paced_by_the_real_time_factor():
    run = Run(real_time_factor=2.0, duration=1.0)
    run.run()
    assert_stream_of_evolve(run, 1.0)
    # after the unpaced first period, a sample is published as soon as computed, once the
    # previous one is due: (t_(k-1) - t_1) / 2 s after sample 1
    t, w = stamps(run), walls(run)
    np.testing.assert_allclose(w[2:] - w[1], (t[1:-1] - t[1]) / 2.0, atol=1e-9)


def test_free_running_never_waits():
    run = Run(real_time_factor=0.0, duration=0.5)
    run.run()
    assert np.all(walls(run) == walls(run)[0])


@pytest.mark.parametrize('duration', [1.0, 0.57])
def test_free_running_computes_the_same_stream_in_calls_of_several_periods(duration):
    seen: list[float] = []  # node time when the intake runs

    def intake() -> None:
        seen.append(run.loop.snapshot().stats.node_time)
        if len(seen) == 3:
            run.loop.setpoints.speed_command(9.0)

    run = Run(real_time_factor=0.0, duration=duration, intake=intake)
    run.run()
    calls = np.arange(0.0, duration, FREE_PERIODS / RATE)
    np.testing.assert_allclose(seen, calls, atol=1e-9)  # once per call, the last one shorter
    setpoints = np.array([p[2].top_setpoint for p in run.published])
    t = stamps(run)
    assert np.all(setpoints[t <= calls[2] + 1e-9] == CONFIG.operation.top_speed)
    assert np.all(setpoints[t > calls[2] + 1e-9] == 9.0)  # from the call after the intake
    assert run.loop.snapshot().stats.steps == round(duration * RATE)


def test_free_running_publishes_the_stream_of_evolve():
    run = Run(real_time_factor=0.0, duration=1.0)
    run.run()
    assert_stream_of_evolve(run, 1.0)


def test_the_stepping_thread_asks_for_its_priority_only_while_it_paces_on_schedule():
    run = Run(duration=4.0, thread_priority=40)
    at = run.time.at  # wall-clock seconds from now
    at(0.5, lambda: setattr(run.time, 'now', run.time.now + 2.0))  # 2 s lost: behind
    at(3.0, lambda: run.loop.update({'real_time_factor': 2.0}))  # a new schedule
    at(3.5, lambda: run.loop.update({'thread_priority': 0}))
    at(4.0, lambda: run.loop.update({'thread_priority': 30}))
    at(4.25, lambda: run.loop.update({'real_time_factor': 0.0}))  # free running
    run.run()
    assert [p for _, p in run.priorities] == [40, 0, 40, 0, 30, 0]
    # at the simulated times of the changes (the 2 s jump falls at 0.5 s, the factor 2 halves
    # the wall time of the rest), within the periods a change waits to be seen (the first
    # period is not paced, the wait that runs a change ends the period before the next look)
    expected = [0.0, 0.5, 1.0, 2.0, 3.0, 3.5]
    np.testing.assert_allclose([t for t, _ in run.priorities], expected, atol=4 * PERIOD)
    assert len(run.published) == 401


PRIORITY_PROBE = """
import json, logging, os, sys, threading
from drillstring_ros.runtime.priority import ThreadPriority, process_threads
logging.basicConfig(level=logging.INFO, stream=sys.stderr, format='%(message)s')
started, done = threading.Event(), threading.Event()
worker = threading.Thread(target=lambda: (started.set(), done.wait()))
worker.start()
started.wait()
def policies():  # the policies of the threads (this one, the worker, the libraries' own)
    return sorted({os.sched_getscheduler(tid) for tid in process_threads()})
wanted = ThreadPriority(logging.getLogger('probe'))
out = {}
for priority in (10, 10, 0):
    wanted.want(priority)
    out.setdefault(str(priority), []).append([wanted.applied, policies()])
done.set()
print(json.dumps(out))
"""


def test_thread_priority_applies_to_every_thread_of_the_process_or_is_refused_in_one_line():
    proc = subprocess.run(
        [sys.executable, '-c', PRIORITY_PROBE], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    other, fifo = os.SCHED_OTHER, os.SCHED_FIFO
    assert out['0'] == [[0, [other]]]
    if out['10'][0][0] == 10:  # permitted (root, CAP_SYS_NICE or an rtprio limit)
        assert out['10'] == [[10, [fifo]]] * 2 and proc.stderr == ''
    else:
        assert out['10'] == [[0, [other]]] * 2
        assert proc.stderr.count('\n') == 1 and 'thread_priority 10 not applied' in proc.stderr


def test_a_reset_storm_never_runs_ahead_of_wall_time_and_stamps_stay_monotonic():
    run = Run(duration=3.0)
    answers = []

    def storm(k: int = 0) -> None:
        answers.append(run.loop.request_reset())
        if k < 39:
            run.time.at(0.05, lambda: storm(k + 1))

    run.time.at(0.5, storm)
    run.run()
    assert len(answers) == 40 and all(a.done.is_set() and a.ok for a in answers)
    assert run.loop.snapshot().stats.resets == 40
    t, w = stamps(run), walls(run)
    np.testing.assert_allclose(np.diff(t), PERIOD, rtol=1e-9)  # one period apart, resets too
    # simulated time since the first paced sample runs ahead of the wall time since then by
    # the one period computed before its due time, resets included (not one more per reset)
    ahead = (t[2:] - t[1]) - (w[2:] - w[1])
    np.testing.assert_allclose(ahead, PERIOD, atol=1e-9)
    depths = [p[2].depth for p in run.published]
    assert sum(d == 0.0 for d in depths) == 41  # the start and each reset begin again from 0


def test_pause_stops_the_stream_and_resume_does_not_catch_up():
    run = Run(duration=2.0)
    run.time.at(0.5, lambda: run.loop.pause(True))
    run.time.at(1.5, lambda: run.loop.pause(False))
    run.run()
    t, w = stamps(run), walls(run)
    gap = np.argmax(np.diff(w))
    assert w[gap + 1] - w[gap] == pytest.approx(1.0 + PERIOD, abs=0.1 + 1e-9)
    np.testing.assert_allclose(np.diff(t), PERIOD, rtol=1e-9)  # no simulated time skipped
    after = slice(gap + 1, None)
    np.testing.assert_allclose(w[after] - w[gap + 1], t[after] - t[gap + 1], atol=1e-9)


def test_a_paused_start_publishes_nothing_until_steps_which_run_unpaced_exact_periods():
    run = Run(duration=0.5, start_paused=True)
    answers = []
    refused = run.loop.step(3)  # while the loop has not started: paused, so queued
    assert not refused.done.is_set()
    answers.append(refused)

    def then_more() -> None:
        answers.append(run.loop.step(7))
        run.time.at(1.0, lambda: answers.append(run.loop.step(0)))
        run.time.at(2.0, lambda: run.loop.pause(False))

    run.time.at(5.0, then_more)
    run.run()
    first, second, nothing = answers
    assert first.ok and first.message == 'stepped to t = 0.030 s'
    assert second.ok and second.message == 'stepped to t = 0.100 s'
    assert nothing.ok and all(a.done.is_set() for a in answers)
    t, w = stamps(run), walls(run)
    np.testing.assert_allclose(t, PERIOD * np.arange(len(t)), atol=1e-12)
    assert len(t) == 51
    assert np.all(w[:4] == w[0]) and w[0] == pytest.approx(1000.0, abs=0.2)  # unpaced
    assert np.all(w[4:11] == w[4]) and w[4] == pytest.approx(1005.0, abs=0.2)
    assert w[11] >= 1007.0  # the rest after the resume, paced
    assert run.loop.step(1).message == 'the simulation has stopped'
    fresh = Run(duration=0.1)
    refused = fresh.loop.step(1)
    assert refused.done.is_set() and not refused.ok and 'not paused' in refused.message


def test_commands_apply_at_the_next_period_and_rejections_are_counted_and_throttled(caplog):
    run = Run(duration=12.0, real_time_factor=1.0)
    limit = CONFIG.operation.max_top_speed

    def commands() -> None:
        run.loop.setpoints.speed_command(8.0)
        for bad in (math.nan, math.inf, -1.0, limit + 1.0):
            run.loop.setpoints.speed_command(bad)

    for k in range(1100):
        run.time.at(0.5 + 0.01 * k, commands)
    with caplog.at_level(logging.WARNING, logger=run.log.name):
        run.run()
    stats = run.loop.snapshot().stats
    assert stats.accepted == 1100 and stats.rejected == 4400
    warnings = [r for r in caplog.records if 'rejected' in r.getMessage()]
    assert len(warnings) == math.ceil(11.0 / WARN_PERIOD)  # the first, then one per 5 s
    start = walls(run)[0]
    for _, wall, sample, _ in run.published:
        if wall < start + 0.5 - 1e-9:
            assert sample.top_setpoint == CONFIG.operation.top_speed
        elif wall > start + 0.5 + 1e-9:
            assert sample.top_setpoint == 8.0


def test_the_intake_runs_before_every_period_and_its_commands_apply_in_that_period():
    seen: list[float] = []  # node time when the intake runs

    def intake() -> None:
        seen.append(run.loop.snapshot().stats.node_time)
        if len(seen) == 50:
            run.loop.setpoints.speed_command(9.0)

    run = Run(duration=1.0, intake=intake)
    run.run()
    t = stamps(run)
    assert len(run.published) == 101
    np.testing.assert_array_equal(seen, t[:-1])  # once before each of the 100 periods
    setpoints = [p[2].top_setpoint for p in run.published]
    assert setpoints[:50] == [CONFIG.operation.top_speed] * 50
    assert setpoints[50:] == [9.0] * 51  # from the period that followed the intake


def test_a_new_germ_keeps_the_model_and_a_new_time_step_rebuilds_it():
    run = Run(duration=1.0)
    loop, first = run.loop, run.loop.sim
    answers, kept = [], []

    def reset(**values) -> None:
        kept.append(loop.sim is first)
        loop.update(values)
        answers.append(loop.request_reset())

    run.time.at(0.1, lambda: reset(delta=0.1))
    run.time.at(0.2, reset)
    run.time.at(0.3, lambda: reset(seed=5))
    run.time.at(0.4, lambda: reset(dt=0.001))
    run.run()
    messages = [a.message.split(': ', 1)[1] for a in answers]
    assert messages == [
        'new configuration, realization 0 (delta 0.1)',
        'same configuration, realization 1 (delta 0.1)',
        'seed 5, realization 0 (delta 0.1)',
        'new configuration, realization 0 (delta 0.1)',
    ]
    assert kept == [True, True, True, True] and loop.sim is not first
    assert loop.sim.dt == 0.001 and loop.sim.seed == 5


def test_wob_commands_apply_before_the_next_period_as_in_the_simulator():
    """Commands received during a period are checked in order before the next one: the
    accepted one gives the stream of a simulator given that setpoint at that period."""
    run = Run(duration=2.0)
    received = []

    def commands() -> None:
        received.append(run.loop.snapshot().stats.node_time)
        for wob in (150e3, math.nan, -1.0, 1.0e9):
            run.loop.setpoints.wob_command(wob)

    run.time.at(0.5, commands)
    run.run()
    stats = run.loop.snapshot().stats
    assert (stats.wob_accepted, stats.wob_rejected) == (1, 3)
    (t_cmd,) = received
    sim = Simulator(CONFIG)
    offline = [sim.sample()]
    for k in range(1, 201):
        if abs((k - 1) * PERIOD - t_cmd) < 1e-9:
            sim.set_wob_setpoint(150e3)
        offline.append(sim.step(k * PERIOD))
    for (_, _, sample, _), expected in zip(run.published, offline, strict=True):
        assert sample.hook_load == expected.hook_load and sample.wob == expected.wob
    hook = [p[2].hook_load for p in run.published]
    assert hook[-1] < hook[0]  # the hook load follows the new setpoint down


def test_metrics_every_simulated_second_over_the_window():
    """A report per second after the first sample, each that of a sliding window fed the
    published samples up to it."""
    run = Run(real_time_factor=0.0, duration=3.0, metrics_window=1.5)
    run.run()
    assert [m.time for m in run.metrics] == pytest.approx([1.0, 2.0, 3.0], abs=1e-9)
    reference = SlidingMetrics.from_config(CONFIG, RATE, 1.5)
    expected = []
    for _, _, sample, _ in run.published:
        reference.add(sample)
        if any(abs(sample.time - m.time) < 1e-9 for m in run.metrics):
            expected.append(reference.result())
    assert run.metrics == expected
    assert run.metrics[-1].window == pytest.approx(1.5 - PERIOD)


def test_a_bit_stalled_on_the_rock_is_counted_for_the_diagnostics():
    # Realization 54 of delta 0.1, seed 0 (G12 = 0.106) has no drilling root: it stalls at once.
    sim = Simulator(replace(CONFIG, uncertainty={'delta': 0.1}), realization=54)
    run = Run(sim, duration=0.5, real_time_factor=0.0)
    run.run()
    stalled = sum(sample.stalled for _, _, sample, _ in run.published)
    stats = run.loop.snapshot().stats
    assert stalled > 40 and stats.stalled_samples == stalled and stats.bit_stalled
