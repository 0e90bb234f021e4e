"""Pacing of simulated time against the wall clock by a real-time factor.

Simulated time is never skipped: when the model is slower than the requested pace, the run
simply goes slower, the lag is reported, and the schedule is re-anchored so that the
simulation does not race afterwards to pay back an old debt.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

FREE_PERIODS = 25  # control periods per compiled call when free running (real_time_factor 0)


def free_periods(values: dict[str, Any], node_time: float) -> int:
    """Periods of the next free-running call from ``node_time`` (s): ``FREE_PERIODS``, fewer
    to end at the node parameter ``duration`` (0: none)."""
    if values['duration'] <= 0.0:
        return FREE_PERIODS
    left = (values['duration'] - node_time) * values['publish_rate']
    return max(1, min(FREE_PERIODS, math.ceil(left - 1e-6)))


@dataclass
class PaceReport:
    """What :meth:`Pacer.after_step` decided: wait ``delay`` s; ``overrun`` if re-anchored."""

    delay: float
    lag: float  # s of wall time behind the schedule (negative = ahead)
    overrun: bool


class Pacer:
    """Wall-clock schedule for simulated time: sim time t is due at wall0 + (t - sim0) / rtf.

    Small lags (below ``max_lag`` s of wall time) are caught up by not waiting; larger ones
    re-anchor the schedule at the current instant and count as an overrun.
    """

    def __init__(self, max_lag: float = 1.0, clock: Callable[[], float] = time.monotonic):
        self.max_lag = max_lag
        self.clock = clock
        self.rtf = 1.0
        self.overruns = 0
        self._wall0 = 0.0
        self._sim0 = 0.0

    def anchor(self, sim_time: float, rtf: float) -> None:
        """Start a new schedule at ``sim_time`` now, at real-time factor ``rtf`` (0 = free)."""
        self.rtf = rtf
        self._wall0 = self.clock()
        self._sim0 = sim_time

    def due(self, sim_time: float) -> float:
        """Wall-clock instant at which ``sim_time`` is due (now when running free)."""
        if self.rtf <= 0.0:
            return self.clock()
        return self._wall0 + (sim_time - self._sim0) / self.rtf

    def after_step(self, sim_time: float) -> PaceReport:
        """Called once ``sim_time`` has been computed: how long to wait before going on."""
        if self.rtf <= 0.0:
            return PaceReport(0.0, 0.0, False)
        now = self.clock()
        lag = now - self.due(sim_time)
        if lag > self.max_lag:
            self.overruns += 1
            self._wall0 = now
            self._sim0 = sim_time
            return PaceReport(0.0, lag, True)
        return PaceReport(max(0.0, -lag), lag, False)
