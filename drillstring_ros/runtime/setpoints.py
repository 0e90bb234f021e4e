"""The command intake of the node's stepping loop, without ROS: speed and WOB setpoints and
the travelling block's velocity.

Top-drive speed setpoints (:meth:`SetpointIntake.speed_command`) are checked at arrival and
taken by the stepping thread before the next control period. WOB setpoints
(:meth:`SetpointIntake.wob_command`) are queued with the node time of their arrival; before the
next control period the stepping thread hands them, in order, to ``Simulator.set_wob_setpoint``
(:meth:`SetpointIntake.take`), which accepts or refuses them; block velocities
(:meth:`SetpointIntake.block_command`, m/s, positive lowers) likewise, to
``Simulator.set_block_velocity``. Which of the two a run takes is the simulator's rule: under
``hoisting.model hook_load`` it refuses block commands, under ``block`` WOB setpoints (the WOB
then follows from the block through the line and the string). Every command is counted, recorded
as received and, when refused, warned about (throttled). The intake keeps its state behind its
own lock; the loop hands it the speed limit, the node time, the recorder and the logger.
"""

from __future__ import annotations

import collections
import threading
from collections.abc import Callable

from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.runtime.accounting import Logger, Throttle
from drillstring_ros.stream import BlockCommand, Command, Event, Header, WobCommand, speed_refusal


class SetpointIntake:
    """Setpoints from the command topics: ``node_time()`` is the node's time (s), ``record``
    takes the events for the recorders; :meth:`limit` sets the speed limit."""

    def __init__(
        self,
        node_time: Callable[[], float],
        record: Callable[[Event], None],
        log: Logger,
        throttle: Throttle,
    ) -> None:
        self.node_time = node_time
        self.record = record
        self.log = log
        self.throttle = throttle
        self._lock = threading.Lock()
        self._max_top_speed = 0.0  # rad/s
        self._speed: float | None = None
        self._wobs: collections.deque[tuple[float, float, Header | None]] = collections.deque()
        self._blocks: collections.deque[tuple[float, float, Header | None]] = collections.deque()
        kinds = ('', 'wob_', 'block_')
        self._counts = {f'{k}{what}': 0 for k in kinds for what in ('accepted', 'rejected')}

    def counts(self) -> dict[str, int]:
        """Speed, WOB and block commands accepted and rejected so far (fields of ``RunStats``)."""
        with self._lock:
            return dict(self._counts)

    def limit(self, max_top_speed: float) -> None:
        """The largest speed setpoint accepted from now on (rad/s, operation.max_top_speed)."""
        with self._lock:
            self._max_top_speed = max_top_speed

    def speed_command(self, speed: float, header: Header | None = None) -> None:
        """A top-drive setpoint (rad/s), taken unless ``stream.speed_refusal`` refuses it;
        recorded with the sender's ``header``."""
        stamp = self.node_time()
        with self._lock:
            reason = speed_refusal(speed, self._max_top_speed)
            if not reason:
                self._speed = speed
        self._answer(Command(stamp, speed, not reason, header), '', 'top_drive/speed_cmd', reason)

    def speed_refused(self) -> None:
        """Count a taken speed setpoint the simulator refused (its limit changed since)."""
        with self._lock:
            self._counts['rejected'] += 1

    def wob_command(self, wob: float, header: Header | None = None) -> None:
        """A WOB setpoint (N), applied by the stepping thread before the next control period;
        recorded with the sender's ``header``."""
        stamp = self.node_time()
        with self._lock:
            self._wobs.append((stamp, wob, header))

    def block_command(self, velocity: float, header: Header | None = None) -> None:
        """A block velocity (m/s, positive lowers), applied by the stepping thread before the
        next control period; recorded with the sender's ``header``."""
        stamp = self.node_time()
        with self._lock:
            self._blocks.append((stamp, velocity, header))

    def take(self, sim: Simulator) -> float | None:
        """The stepping thread, before a control period: hand the queued WOB setpoints and
        block velocities to ``sim``; returns the latest speed setpoint received (None: none
        since the last call)."""
        with self._lock:
            speed, self._speed = self._speed, None
            wobs = [self._wobs.popleft() for _ in range(len(self._wobs))]
            blocks = [self._blocks.popleft() for _ in range(len(self._blocks))]
        drawworks = (
            (wobs, sim.set_wob_setpoint, WobCommand, 'wob_', 'drawworks/wob_cmd'),
            (blocks, sim.set_block_velocity, BlockCommand, 'block_', 'drawworks/block_cmd'),
        )
        for queued, apply, kind, prefix, topic in drawworks:
            for stamp, value, header in queued:
                try:
                    apply(value)
                    reason = ''
                except ValueError as exc:
                    reason = str(exc)
                self._answer(kind(stamp, value, not reason, header), prefix, topic, reason)
        return speed

    def _answer(self, event: Event, prefix: str, topic: str, reason: str) -> None:
        """Count (``prefix`` of the counts) and record a command; warn, throttled, when it was
        refused for ``reason``."""
        with self._lock:
            self._counts[f'{prefix}{"rejected" if reason else "accepted"}'] += 1
            rejected = self._counts[f'{prefix}rejected']
        self.record(event)
        if reason and self.throttle.ready(topic):
            self.log.warning(f'{topic} rejected: {reason} ({rejected} rejected so far)')
