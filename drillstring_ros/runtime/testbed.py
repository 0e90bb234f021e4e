"""The controls testbed in the node's stepping loop, without ROS: commands and metrics.

Top-drive speed setpoints (``speed_command``) are checked at arrival and taken by the stepping
thread before the next control period. WOB setpoints received by the callbacks
(``wob_command``) are queued with the node time of their arrival; before the next control
period the stepping thread hands them, in order, to ``Simulator.set_wob_setpoint``
(``before_period``; the block commands too, :mod:`~drillstring_ros.runtime.rig_commands`),
which accepts or refuses them (under ``hoisting.model block`` every WOB setpoint is refused):
counted, recorded as received and, when refused, warned about (throttled). Every published
sample feeds a sliding window of stick-slip metrics (``after_samples``), reported every
``METRICS_PERIOD`` s of simulated time after the
first sample of a stream (``restart``: at the start, after a reset and a change of rate).
"""

from __future__ import annotations

import collections
import dataclasses
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from drillstring_ros.analysis.metrics import PeriodicMetrics, StickSlipMetrics
from drillstring_ros.runtime.rig_commands import BlockIntake, wob_refusal
from drillstring_ros.stream import Command, Header, Metrics, Sample, WobCommand, command_accepted

if TYPE_CHECKING:
    from drillstring_ros.runtime.stepping import SteppingLoop

METRICS_PERIOD = 1.0  # s of simulated time between drillstring/metrics reports


class Testbed:
    """WOB commands and metrics of ``loop``; ``publish_metrics`` gets every report."""

    def __init__(
        self,
        loop: SteppingLoop,
        publish_metrics: Callable[[StickSlipMetrics], None] = lambda metrics: None,
    ) -> None:
        self.loop = loop
        self.publish_metrics = publish_metrics
        self._wobs: collections.deque[tuple[float, float, Header | None]] = collections.deque()
        self._metrics: PeriodicMetrics | None = None
        self.block = BlockIntake(loop)

    def speed_command(self, speed: float, header: Header | None = None) -> None:
        """A top-drive setpoint (rad/s): accepted when finite and within [0, max_top_speed];
        recorded with the sender's ``header``."""
        loop = self.loop
        limit = loop.config.operation.max_top_speed
        ok = command_accepted(speed, limit)
        with loop._lock:
            if ok:
                loop._setpoint = speed
                loop._stats.accepted += 1
            else:
                loop._stats.rejected += 1
            stamp, rejected = loop._stats.node_time, loop._stats.rejected
        loop.record(Command(stamp, speed, ok, header))
        if not ok and loop.throttle.ready('command'):
            loop.log.warning(
                f'top_drive/speed_cmd {speed!r} rad/s rejected: the setpoint must be finite and '
                f'within [0, {limit}] rad/s ({rejected} rejected so far)'
            )

    def wob_command(self, wob: float, header: Header | None = None) -> None:
        """A WOB setpoint (N), applied by the stepping thread before the next control period;
        recorded with the sender's ``header``."""
        with self.loop._lock:
            self._wobs.append((self.loop._stats.node_time, wob, header))

    def before_period(self) -> None:
        """Hand the queued WOB and block commands to the simulator (the stepping thread)."""
        loop = self.loop
        self.block.before_period()
        with loop._lock:
            wobs = [self._wobs.popleft() for _ in range(len(self._wobs))]
        for stamp, wob, header in wobs:
            try:
                if (refusal := wob_refusal(loop.config)) is not None:
                    raise ValueError(refusal)
                loop.sim.set_wob_setpoint(wob)
                ok, reason = True, ''
            except ValueError as exc:
                ok, reason = False, str(exc)
            with loop._lock:
                if ok:
                    loop._stats.wob_accepted += 1
                else:
                    loop._stats.wob_rejected += 1
                rejected = loop._stats.wob_rejected
            loop.record(WobCommand(stamp, wob, ok, header))
            if not ok and loop.throttle.ready('wob_command'):
                loop.log.warning(
                    f'drawworks/wob_cmd {wob!r} N rejected: {reason} ({rejected} rejected so far)'
                )

    def restart(self, values: dict[str, Any]) -> None:
        """A new metrics window for a stream at ``values['publish_rate']``."""
        window = values['metrics_window'] or None
        rate = values['publish_rate']
        self._metrics = PeriodicMetrics(self.loop.config, rate, window, METRICS_PERIOD)

    def after_samples(self, samples: list[Sample]) -> None:
        """Feed published samples (node time) to the window; publish and record the reports
        that fell due."""
        for metrics in self._metrics.add_many(samples):
            self.publish_metrics(metrics)
            values = dataclasses.asdict(metrics)
            self.loop.record(Metrics(values.pop('time'), values))
