"""Stick-slip metrics over a sliding window of samples (SI units, no ROS).

Over the last ``window`` s of samples (a ring buffer; O(1) per sample, the figures vectorised
over the buffer when asked for):

- severity: (max - min) / (2 mean) of the bit speed (0 for a steady bit, 1 when it stalls
  with a symmetric oscillation), :func:`severity`, also the run summary's;
- stall fraction: share of samples with the bit speed below ``STICK_RATIO`` times the top speed
  (the stick phase, ``analysis.stick_phase``);
- mean ROP (m/s), mean WOB (N), mean surface torque (N m);
- mechanical specific energy (Teale 1965), Pa: the energy spent per volume of rock drilled,
  ``MSE = WOB / A + mean(w_top T_top) / (A ROP)``, means over the window, ``A`` the bit area
  (hole diameter); for a steady state it is Teale's ``WOB / A + 2 pi N T / (A ROP)``. It is
  infinite when the mean ROP is not positive (energy spent without drilling).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillstring_ros.analysis.stick_phase import sticking
from drillstring_ros.config import Config
from drillstring_ros.model.torsion import first_period
from drillstring_ros.stream import Sample

WINDOW_PERIODS = 2.0  # default window, in first torsional periods


def severity(low: float, high: float, mean: float) -> float:
    """Stick-slip severity of a bit speed between ``low`` and ``high`` about ``mean`` (rad/s):
    ``(high - low) / (2 mean)``, the contract's definition; infinite when the mean is 0."""
    return (high - low) / (2.0 * mean) if mean != 0.0 else math.inf


# Columns of the ring buffer.
_BIT_SPEED, _TOP_SPEED, _ROP, _WOB, _TOP_TORQUE = range(5)


@dataclass(frozen=True)
class StickSlipMetrics:
    """Figures over the window that ends at ``time`` (s); see the module for their meaning."""

    time: float
    window: float  # s covered by the samples in the buffer
    severity: float
    stall_fraction: float
    mean_rop: float
    mean_wob: float
    mean_surface_torque: float
    mse: float


def default_window(config: Config) -> float:
    """``WINDOW_PERIODS`` first torsional periods of the string (s)."""
    return WINDOW_PERIODS * first_period(config)


def bit_area(config: Config) -> float:
    """Area of the hole bottom the bit cuts, m^2."""
    return math.pi / 4.0 * config.geometry.borehole_diameter**2


class SlidingMetrics:
    """The metrics of the samples of the last ``window`` s, fed at ``rate`` samples/s."""

    def __init__(self, window: float, rate: float, area: float) -> None:
        if not (window > 0.0 and rate > 0.0 and area > 0.0):
            raise ValueError(f'window, rate and area must be positive: {window}, {rate}, {area}')
        self.area = float(area)
        self.capacity = max(1, int(round(window * rate)))
        self._buf = np.zeros((self.capacity, 5))
        self._n = 0
        self._next = 0
        self._times = np.zeros(self.capacity)

    @classmethod
    def from_config(cls, config: Config, rate: float, window: float | None = None):
        """Metrics for ``config``'s bit area; the window is :func:`default_window` if None."""
        return cls(default_window(config) if window is None else window, rate, bit_area(config))

    def __len__(self) -> int:
        return self._n

    def add(self, s: Sample) -> None:
        """Account for one sample (the oldest leaves once the window is full)."""
        self._buf[self._next] = (s.bit_speed, s.top_speed, s.rop, s.wob, s.top_torque)
        self._times[self._next] = s.time
        self._next = (self._next + 1) % self.capacity
        self._n = min(self._n + 1, self.capacity)

    def add_many(self, samples: list[Sample]) -> None:
        """Account for samples in order, as ``add`` for each (with one array write)."""
        kept = samples[-self.capacity :]
        rows = np.array(
            [(s.bit_speed, s.top_speed, s.rop, s.wob, s.top_torque, s.time) for s in kept]
        ).reshape(len(kept), 6)
        skipped = len(samples) - len(kept)
        where = (self._next + skipped + np.arange(len(kept))) % self.capacity
        self._buf[where] = rows[:, :5]
        self._times[where] = rows[:, 5]
        self._next = (self._next + len(samples)) % self.capacity
        self._n = min(self._n + len(samples), self.capacity)

    def result(self) -> StickSlipMetrics:
        """The figures over the samples in the window (NaN when empty)."""
        if self._n == 0:
            nan = math.nan
            return StickSlipMetrics(nan, 0.0, nan, nan, nan, nan, nan, nan)
        data = self._buf[: self._n] if self._n < self.capacity else self._buf
        times = self._times[: self._n] if self._n < self.capacity else self._times
        w = data[:, _BIT_SPEED]
        figure = severity(float(np.min(w)), float(np.max(w)), float(np.mean(w)))
        stall = float(np.mean(sticking(w, data[:, _TOP_SPEED])))
        rop = float(np.mean(data[:, _ROP]))
        wob = float(np.mean(data[:, _WOB]))
        torque = float(np.mean(data[:, _TOP_TORQUE]))
        power = float(np.mean(data[:, _TOP_SPEED] * data[:, _TOP_TORQUE]))
        mse = wob / self.area + power / (self.area * rop) if rop > 0.0 else math.inf
        last = float(times[(self._next - 1) % self.capacity])
        first = float(np.min(times))
        return StickSlipMetrics(last, last - first, figure, stall, rop, wob, torque, mse)


class PeriodicMetrics:
    """The sliding metrics of a stream of samples, reported every ``period`` s of simulated time
    after the first sample (a whole number of samples at ``rate`` samples/s, at least one), over
    ``window`` s (None: :func:`default_window`)."""

    def __init__(
        self, config: Config, rate: float, window: float | None = None, period: float = 1.0
    ) -> None:
        self.sliding = SlidingMetrics.from_config(config, rate, window)
        self.every = max(1, int(round(period * rate)))
        self._count = -1  # samples after the first

    def add(self, s: Sample) -> StickSlipMetrics | None:
        """Account for one sample; the figures when a report is due, else None."""
        reports = self.add_many([s])
        return reports[0] if reports else None

    def add_many(self, samples: list[Sample]) -> list[StickSlipMetrics]:
        """Account for samples in order; the figures of each report that fell due."""
        reports = []
        start = 0
        while start < len(samples):
            # samples up to the next report: the first is counted 0, the next due ones every
            due = self.every + 1 if self._count < 0 else self.every - self._count % self.every
            part = samples[start : start + due]
            self.sliding.add_many(part)
            self._count += len(part)
            start += len(part)
            if len(part) == due:
                reports.append(self.sliding.result())
        return reports
