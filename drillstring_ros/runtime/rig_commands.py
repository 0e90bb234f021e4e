"""The drawworks' commands in the node's stepping loop, without ROS: which one the hoisting
model takes, and the block velocity commands.

Under ``hoisting.model hook_load`` (the paper: a commanded hook force) the drawworks takes WOB
setpoints (drawworks/wob_cmd) and refuses block commands; under ``block`` it takes block
velocities (drawworks/block_cmd, m/s, positive lowers) and refuses WOB setpoints, since the WOB
then follows from the block through the line and the string. Block commands received by the
callbacks are queued with the node time of their arrival and handed, in order, to
``Simulator.set_block_velocity`` before the next control period; each one is recorded as
received and counted, a refused one warned about (one throttled line with its reason).
"""

from __future__ import annotations

import collections
from typing import TYPE_CHECKING, Any

from drillstring_ros.stream import BlockCommand, Header

if TYPE_CHECKING:
    from drillstring_ros.runtime.stepping import SteppingLoop

WOB_UNDER_BLOCK = (
    'under hoisting.model block the WOB follows the travelling block: command the block on '
    'drawworks/block_cmd (m/s) or run the autodriller'
)
BLOCK_UNDER_HOOK_LOAD = (
    'under hoisting.model hook_load the hook load is commanded: send drawworks/wob_cmd (N) or '
    'run with hoisting.model block'
)


def hoisting_model(config: Any) -> str:
    """The configuration's ``hoisting.model``; ``hook_load`` (the paper's case) for one
    without a hoisting section."""
    hoisting = getattr(config, 'hoisting', None)
    return 'hook_load' if hoisting is None else hoisting.model


def wob_refusal(config: Any) -> str | None:
    """Why a WOB setpoint is refused under this configuration's hoisting (None: taken)."""
    return WOB_UNDER_BLOCK if hoisting_model(config) == 'block' else None


class BlockIntake:
    """The block velocity commands of ``loop`` (see the module docstring), counted in its
    ``block_accepted`` and ``block_rejected`` (the node's diagnostics)."""

    def __init__(self, loop: SteppingLoop) -> None:
        self.loop = loop
        self._queue: collections.deque[tuple[float, float, Header | None]] = collections.deque()

    def command(self, velocity: float, header: Header | None = None) -> None:
        """A block velocity (m/s, positive lowers), applied by the stepping thread before the
        next control period; recorded with the sender's ``header``."""
        with self.loop._lock:
            self._queue.append((self.loop._stats.node_time, velocity, header))

    def before_period(self) -> None:
        """Hand the queued block commands to the simulator (the stepping thread)."""
        loop = self.loop
        with loop._lock:
            taken = [self._queue.popleft() for _ in range(len(self._queue))]
        for stamp, velocity, header in taken:
            reason = None
            if hoisting_model(loop.config) != 'block':
                reason = BLOCK_UNDER_HOOK_LOAD
            else:
                try:
                    loop.sim.set_block_velocity(velocity)
                except ValueError as exc:
                    reason = str(exc)
            with loop._lock:
                if reason is None:
                    loop._stats.block_accepted += 1
                else:
                    loop._stats.block_rejected += 1
                rejected = loop._stats.block_rejected
            loop.record(BlockCommand(stamp, velocity, reason is None, header))
            if reason is not None and loop.throttle.ready('block_command'):
                loop.log.warning(
                    f'drawworks/block_cmd {velocity!r} m/s rejected: {reason} '
                    f'({rejected} rejected so far)'
                )
