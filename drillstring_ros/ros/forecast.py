"""The node's ``~/forecast`` action: what-if forecasts under uncertainty from the live state.

A goal is checked at once (``studies.forecast.check_request``: a bad one is aborted with a
message naming the field, the node goes on). A good one asks the stepping thread for a snapshot
of the simulator, which it takes between two control periods (``poll``, a hook of the node's
intake), and is queued: goals run one at a time, in order of arrival, in worker processes
(``studies.forecast_pool``), so the stepping thread keeps its pace. Feedback: realizations
done of the total. A cancel is answered at once: a queued goal ends there, a running one stops
its workers within a control period of theirs. Each result is also published on
``drillstring/forecast`` (``Forecast_Result``) for viewers. The execute callback awaits a future
that the forecast's own thread completes, so no executor thread waits for the workers.
"""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from drillstring_msgs.action import Forecast
from drillstring_msgs.msg import ForecastBand
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.task import Future

from drillstring_ros.dynamics.evolve import control_steps
from drillstring_ros.messages import schemas
from drillstring_ros.ros.messages import reliable
from drillstring_ros.runtime.stepping import SteppingLoop
from drillstring_ros.stream import ForecastResult
from drillstring_ros.studies.forecast import Limits, Request, Scenario, check_request
from drillstring_ros.studies.forecast_pool import Forecaster
from drillstring_ros.studies.forecast_rows import Cancelled, take_snapshot

RESULT_DEPTH = 4  # drillstring/forecast results kept for late subscribers (transient local)


@dataclass(eq=False)
class Job:
    """A goal on its way: its request, then its snapshot, then its result in ``future``."""

    request: Request
    future: Future
    feedback: Callable[[int, int], None]
    snapshot: object = None
    start_time: float = 0.0
    period_steps: int = 1
    started: bool = False
    lock: threading.Lock = field(default_factory=threading.Lock)

    def finish(self, result: Forecast.Result) -> bool:
        """Complete the job with ``result`` unless it is complete already."""
        with self.lock:
            if self.future.done():
                return False
            self.future.set_result(result)
            return True


class ForecastServer:
    """The action server of ``node`` on ``loop``'s simulator (``rate()``: the control rate,
    Hz); ``poll`` must run on the stepping thread, ``close`` once the stepping has ended."""

    def __init__(self, node: Node, loop: SteppingLoop, rate: Callable[[], float]) -> None:
        self._node = node
        self._loop = loop
        self._rate = rate
        self._lock = threading.Lock()
        self._waiting: list[Job] = []  # for a snapshot
        self._queue: queue.Queue[Job | None] = queue.Queue()
        self._running: Job | None = None
        self._jobs: dict[bytes, Job] = {}  # the goals being executed, by goal id
        self._forecaster: Forecaster | None = None
        self.publisher = node.create_publisher(
            Forecast.Result, schemas.FORECAST.node_name, reliable(RESULT_DEPTH)
        )
        self._server = ActionServer(
            node,
            Forecast,
            '~/forecast',
            execute_callback=self._execute,
            goal_callback=lambda goal: GoalResponse.ACCEPT,
            cancel_callback=self._cancel,
        )
        self._thread = threading.Thread(
            target=self._work, name='drillstring_forecast', daemon=True
        )
        self._thread.start()

    # -- executor callbacks -----------------------------------------------------------------

    async def _execute(self, goal_handle) -> Forecast.Result:
        sim = self._loop.sim
        try:
            request = _request(goal_handle.request, sim)
        except ValueError as exc:
            goal_handle.abort()
            return _failed(f'refused: {exc}')
        future = Future(executor=self._node.executor)
        future.add_done_callback(lambda f: None)  # its completion wakes the executor
        job = Job(request, future, lambda done, total: _feedback(goal_handle, done, total))
        key = bytes(goal_handle.goal_id.uuid)
        with self._lock:
            self._jobs[key] = job
            self._waiting.append(job)
        try:
            result = await future
        finally:
            with self._lock:
                del self._jobs[key]
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif result.success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result

    def _cancel(self, goal_handle) -> CancelResponse:
        with self._lock:
            job = self._jobs.get(bytes(goal_handle.goal_id.uuid))
            running = job is not None and job is self._running
        if job is not None:
            if running and self._forecaster is not None:
                self._forecaster.cancel()
            elif not running:
                job.finish(_failed('cancelled before it started'))
        return CancelResponse.ACCEPT

    # -- the stepping thread ----------------------------------------------------------------

    def poll(self) -> None:
        """Take the snapshot of the goals waiting for one (the stepping thread, between two
        control periods)."""
        if not self._waiting:
            return
        with self._lock:
            jobs, self._waiting = self._waiting, []
        sim = self._loop.sim
        snapshot = take_snapshot(sim)
        node_time = self._loop.snapshot().stats.node_time
        steps = control_steps(sim.dt, self._rate())
        for job in jobs:
            job.snapshot, job.start_time, job.period_steps = snapshot, node_time, steps
            self._queue.put(job)

    # -- the forecast's thread --------------------------------------------------------------

    def _work(self) -> None:
        while (job := self._queue.get()) is not None:
            with self._lock:
                if job.future.done():  # cancelled while queued
                    continue
                self._running = job
            try:
                result = self._run(job)
            except Cancelled:
                result = _fields(False, 'cancelled')
            except Exception as exc:  # a bug: the goal ends with it, the node goes on
                result = _fields(False, f'{type(exc).__name__}: {exc}')
            with self._lock:
                self._running = None
            result['start_time'] = job.start_time
            if job.finish(_message(result)) and result['success']:
                self.publisher.publish(_message(result))
                self._loop.record(ForecastResult(job.start_time, result))

    def _run(self, job: Job) -> dict:
        basis = job.snapshot.basis
        if self._forecaster is None or self._forecaster.basis is not basis:
            if self._forecaster is not None:
                self._forecaster.close()
            self._forecaster = Forecaster(basis, os.cpu_count() or 1)
        request = job.request
        job.feedback(0, request.realizations * len(request.scenarios))
        bands = self._forecaster.run(job.snapshot, request, job.period_steps, job.feedback)
        failed = sum(b.failed for b in bands)
        message = (
            f'{len(bands)} scenario(s) x {request.realizations} realization(s) over '
            f'{request.horizon:g} s (delta {request.delta:g}, seed {request.seed})'
            + (f', {failed} failed' if failed else '')
        )
        return _fields(True, message, [b.fields() for b in bands])

    def close(self) -> None:
        """End the queued and running goals and the workers."""
        with self._lock:
            jobs, self._waiting = self._waiting, []
        for job in jobs:
            job.finish(_failed('the node stopped'))
        if self._forecaster is not None:
            self._forecaster.cancel()
        self._queue.put(None)
        self._thread.join()
        while not self._queue.empty():
            job = self._queue.get()
            if job is not None:
                job.finish(_failed('the node stopped'))
        if self._forecaster is not None:
            self._forecaster.close()
        self._server.destroy()


def _request(goal: Forecast.Goal, sim) -> Request:
    """The checked request of a goal (ValueError naming the field)."""
    scenarios = [
        Scenario(s.name, tuple(s.times), tuple(s.top_speed), tuple(s.wob)) for s in goal.scenarios
    ]
    args = (goal.horizon, goal.realizations, goal.delta, goal.seed, scenarios)
    limits = Limits.of(sim)
    return check_request(
        *args, list(goal.quantiles), goal.severity_threshold, limits, sim.config.uncertainty.delta
    )


def _fields(success: bool, message: str, bands: tuple = ()) -> dict:
    """The Forecast_Result fields (start time 0, bands as dicts of their fields)."""
    return {'success': success, 'message': message, 'start_time': 0.0, 'bands': list(bands)}


def _message(fields: dict) -> Forecast.Result:
    """The Forecast_Result message of its fields (``_fields``)."""
    bands = [ForecastBand(**band) for band in fields['bands']]
    return Forecast.Result(**{**fields, 'bands': bands})


def _failed(message: str) -> Forecast.Result:
    return _message(_fields(False, message))


def _feedback(goal_handle, done: int, total: int) -> None:
    goal_handle.publish_feedback(
        Forecast.Feedback(realizations_done=done, realizations_total=total)
    )
