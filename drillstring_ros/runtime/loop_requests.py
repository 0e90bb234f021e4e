"""The requests other threads make of the stepping loop: pause, step, reset, cancel.

:class:`LoopRequests` is the part of :class:`~drillstring_ros.runtime.stepping.SteppingLoop`
that the service and action callbacks call: each exchanges small values under the loop's lock
and returns at once (a step or reset request is answered by the stepping thread through the
request's ``done``), so a running step never keeps a pause, a resume or a reset waiting.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

from drillstring_ros.runtime.service_requests import MAX_STEP_PERIODS, ResetRequest, StepRequest

if TYPE_CHECKING:
    from drillstring_ros.runtime.accounting import RunStats


class LoopRequests:
    """Pause, step, reset and cancel of the stepping loop (its attributes: see
    :class:`~drillstring_ros.runtime.stepping.SteppingLoop`)."""

    _lock: threading.Lock
    _stats: RunStats
    _paused: bool
    _steps: StepRequest | None
    _reset: ResetRequest | None
    _failure: str | None
    stop: threading.Event
    wake: threading.Event

    def request_reset(self, request: ResetRequest | None = None) -> ResetRequest:
        """Queue a reset (it ends a running step); its ``done`` is set once the stepping thread
        has applied it."""
        request = ResetRequest() if request is None else request
        with self._lock:
            step, self._steps = self._steps, None
            if self._failure is None and not self.stop.is_set():
                self._reset = request
            else:
                request.done.set()
        if step is not None:
            self._end_step(step, 'ended by a reset before the last of the periods')
        self.wake.set()
        return request

    def pause(self, on: bool) -> str:
        """Pause or resume the stepping; the answer names the state and the time (s)."""
        with self._lock:
            was, self._paused = self._paused, on
            t = self._stats.node_time
            step = None if on else self._steps
            self._steps = None if step else self._steps
        if step is not None:
            self._end_step(step, f'resumed at t = {t:.3f} s before the last of the periods')
        self.wake.set()
        word = 'paused' if on else 'running'
        return f'{"already " if was == on else ""}{word} at t = {t:.3f} s'

    def step(self, periods: int) -> StepRequest:
        """Run ``periods`` control periods while paused, unpaced; the request's ``done`` is set
        once they ran. Refused (done at once) unless paused or while another step runs."""
        request = StepRequest(periods)
        queued = False
        with self._lock:
            if self._failure is not None or self.stop.is_set():
                pass
            elif not self._paused:
                request.message = 'not paused: a step runs control periods while paused'
            elif self._steps is not None:
                request.message = 'a step is running'
            elif periods > MAX_STEP_PERIODS:
                request.message = f'{periods} periods: at most {MAX_STEP_PERIODS} per request'
            elif periods <= 0:
                request.ok, request.message = True, f'at t = {self._stats.node_time:.3f} s'
            else:
                self._steps, queued = request, True
        if queued:
            self.wake.set()
        else:
            request.done.set()
        return request

    def cancel_step(self, request: StepRequest) -> None:
        """End ``request`` before its last period (answered at once, not ok)."""
        with self._lock:
            running = self._steps is request
            self._steps = None if running else self._steps
            t = self._stats.node_time
        if running:
            self._end_step(request, f'cancelled at t = {t:.3f} s')

    def _held(self) -> bool:
        with self._lock:
            return self._paused and self._steps is None

    def _stepped(self, step: StepRequest) -> None:
        """One period of ``step`` ran."""
        with self._lock:
            step.periods -= 1
            if step.periods > 0 or self._steps is not step:
                return
            self._steps = None
            t = self._stats.node_time
        step.ok = True
        self._end_step(step, f'stepped to t = {t:.3f} s')

    @staticmethod
    def _end_step(step: StepRequest, message: str) -> None:
        step.message = message
        step.done.set()
