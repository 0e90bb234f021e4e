"""The simulation states of the node and their transitions, without ROS.

The states of ROS 2 ``simulation_interfaces`` over the stepping loop's own pause, step and
reset: PLAYING (running), PAUSED, STOPPED (paused after a reset of state and time: node time
0; the state a stopped node starts from again) and QUITTING (the run ends: recordings
finalized, exit code 0). A paused start (``start_paused``) is PAUSED. Transitions:

- to PLAYING from PAUSED or STOPPED (resume);
- to PAUSED from PLAYING; from STOPPED it is an incorrect transition;
- to STOPPED from PLAYING or PAUSED (pause, then reset state and time);
- to QUITTING from any state; asking for the state the node is in changes nothing.

Steps run only while PAUSED.
"""

from __future__ import annotations

import enum
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from drillstring_ros.runtime.service_requests import ResetRequest, StepRequest

if TYPE_CHECKING:
    from drillstring_ros.runtime.stepping import SteppingLoop

PLAYING, PAUSED, STOPPED, QUITTING = 'playing', 'paused', 'stopped', 'quitting'
STATES = (PLAYING, PAUSED, STOPPED, QUITTING)


class Outcome(enum.Enum):
    """How a request ended (the ROS layer maps each to a result code)."""

    OK = 'ok'
    ALREADY = 'already in the target state'
    INCORRECT_TRANSITION = 'incorrect transition'
    FAILED = 'failed'


@dataclass(frozen=True)
class Answer:
    """An outcome and the sentence that explains it."""

    outcome: Outcome
    message: str


class SimulationStates:
    """The state of ``loop`` (a :class:`~drillstring_ros.runtime.stepping.SteppingLoop`)."""

    def __init__(self, loop: SteppingLoop) -> None:
        self.loop = loop
        self._lock = threading.Lock()
        self._stopped = False
        self._quitting = False

    def state(self) -> str:
        """The current state, one of :data:`STATES`."""
        with self._lock:
            if self._quitting or self.loop.stop.is_set():
                return QUITTING
            if self._stopped:
                return STOPPED
        return PAUSED if self.loop.snapshot().paused else PLAYING

    def set_state(self, target: str, wait: Callable[[ResetRequest], None]) -> Answer:
        """Go to ``target`` (one of :data:`STATES`); ``wait`` waits for a reset to be applied.
        Unknown targets: ValueError."""
        if target not in STATES:
            raise ValueError(f'unknown state {target!r}')
        now = self.state()
        if target == now:
            return Answer(Outcome.ALREADY, f'already {now}')
        if now == QUITTING:
            return Answer(Outcome.FAILED, 'the node is quitting')
        if target == QUITTING:
            with self._lock:
                self._quitting = True
            self.loop.stop.set()
            self.loop.wake.set()
            return Answer(Outcome.OK, 'quitting: the recordings are finalized, exit code 0')
        if target == PAUSED and now == STOPPED:
            return Answer(
                Outcome.INCORRECT_TRANSITION, 'stopped: play first, a stopped node is not paused'
            )
        if target == STOPPED:
            self.loop.pause(True)
            request = ResetRequest(state=True, time=True)
            wait(self.loop.request_reset(request))
            if not request.ok:
                return Answer(Outcome.FAILED, request.message)
            with self._lock:
                self._stopped = True
            return Answer(Outcome.OK, f'stopped: {request.message}')
        with self._lock:
            self._stopped = False
        return Answer(Outcome.OK, self.loop.pause(target == PAUSED))

    def step(self, periods: int) -> StepRequest:
        """A step of ``periods`` control periods (done at once when refused: not PAUSED)."""
        if self.state() != PAUSED:
            request = StepRequest(periods)
            request.message = (
                f'not paused ({self.state()}): a step runs control periods while paused'
            )
            request.done.set()
            return request
        return self.loop.step(periods)

    def reset(self, state: bool, time: bool) -> ResetRequest:
        """Queue a reset of the state (``reset_germ`` says which germ) and/or of the time to
        0; the state (PLAYING, PAUSED, STOPPED) is kept."""
        request = ResetRequest(state=state, time=time)
        return self.loop.request_reset(request)
