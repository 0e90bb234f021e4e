"""The summary figures of a run's published samples (SI units) and their text form."""

from __future__ import annotations

import math

import numpy as np

from drillstring_ros.analysis.metrics import severity
from drillstring_ros.analysis.stick_phase import sticking
from drillstring_ros.stream import Sample


class RunSummary:
    """Streaming summary of published samples (SI units)."""

    def __init__(self, transient: float = 0.0) -> None:
        self.transient = transient
        self.n = 0
        self._rop_sum = 0.0
        self._wob_sum = 0.0
        self._bit_speed_sum = 0.0
        self._bit_speed_min = math.inf
        self._bit_speed_max = -math.inf
        self._sticking = 0
        self._off_bottom = 0
        self._on_rock_stalled = 0
        self._in_contact = 0
        self.first_time = math.nan
        self.last_time = math.nan
        self.depth = 0.0

    def add(self, s: Sample) -> None:
        """Account for one sample (ignored while ``time <= transient``)."""
        self.depth = s.depth
        if s.time <= self.transient + 1e-9:
            return
        if self.n == 0:
            self.first_time = s.time
        self.last_time = s.time
        self.n += 1
        self._rop_sum += s.rop
        self._wob_sum += s.wob
        self._bit_speed_sum += s.bit_speed
        self._bit_speed_min = min(self._bit_speed_min, s.bit_speed)
        self._bit_speed_max = max(self._bit_speed_max, s.bit_speed)
        self._sticking += bool(sticking(s.bit_speed, s.top_speed))
        self._off_bottom += not s.on_bottom
        self._on_rock_stalled += s.stalled
        self._in_contact += np.count_nonzero(s.contact) > 0  # a third of the cost of .any()

    def result(
        self,
        wall_time: float | None = None,
        sim_time: float | None = None,
        cpu_time: float | None = None,
    ) -> dict:
        """Summary figures; the real-time factor when wall and simulated times are given, and
        simulated s per CPU s of the stepping thread when its CPU time is given."""
        n = max(self.n, 1)
        mean_bit_speed = self._bit_speed_sum / n
        out = {
            'samples': self.n,
            'mean_rop': self._rop_sum / n,
            'mean_wob': self._wob_sum / n,
            'mean_bit_speed': mean_bit_speed,
            'bit_speed_min': self._bit_speed_min if self.n else math.nan,
            'bit_speed_max': self._bit_speed_max if self.n else math.nan,
            'stick_slip_severity': severity(
                self._bit_speed_min, self._bit_speed_max, mean_bit_speed
            )
            if self.n
            else math.nan,
            'stall_fraction': self._sticking / n,
            'off_bottom_fraction': self._off_bottom / n,
            'bit_stalled_fraction': self._on_rock_stalled / n,
            'contact_fraction': self._in_contact / n,
            'depth': self.depth,
        }
        if wall_time and sim_time is not None:
            out['wall_time'] = wall_time
            out['real_time_factor'] = sim_time / wall_time
        if cpu_time and sim_time is not None:
            out['cpu_time'] = cpu_time
            out['sim_per_cpu_second'] = sim_time / cpu_time
        return out


def format_summary(summary: dict) -> str:
    """A short human summary of ``RunSummary.result()``."""
    lines = [
        f'mean ROP        {summary["mean_rop"] * 1e3:9.3f} mm/s'
        f'  ({summary["mean_rop"] * 3600:.2f} m/h)',
        f'mean WOB        {summary["mean_wob"] / 1e3:9.2f} kN',
        f'bit speed range {summary["bit_speed_min"]:9.3f} .. {summary["bit_speed_max"]:.3f}'
        f' rad/s  (stick-slip severity {summary["stick_slip_severity"]:.2f})',
        f'sticking {summary["stall_fraction"] * 100:.1f} %, off bottom '
        f'{summary["off_bottom_fraction"] * 100:.1f} %, held on the rock at ROP = 0 '
        f'{summary["bit_stalled_fraction"] * 100:.1f} %, wall contact '
        f'{summary["contact_fraction"] * 100:.1f} % of samples',
        f'depth drilled   {summary["depth"]:9.3f} m',
    ]
    if 'real_time_factor' in summary:
        lines.append(
            f'real-time factor {summary["real_time_factor"]:8.2f} '
            f'({summary["wall_time"]:.2f} s of wall time)'
        )
    return '\n'.join(lines)
