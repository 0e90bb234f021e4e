"""Whole runs: the published stream of a simulator into sinks, and the run summary.

Used by ``drillstring simulate``, the node and the sample recordings, so that all of them
produce the same stream (samples at ``publish_rate``, lateral profiles every
``publish_rate / lateral_rate`` samples) and the same summary figures.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable

import numpy as np

from drillstring_ros import __version__
from drillstring_ros.config import config_to_dict
from drillstring_ros.recorders import RunInfo
from drillstring_ros.sample import Sample
from drillstring_ros.simulator import Simulator


def single_thread_blas() -> None:
    """One BLAS thread for this process: the model's products (at most 167 x 167) gain nothing
    from threads, and idle BLAS threads competing with the node's executor threads cost up to a
    third of the speed on a 2-core machine (measured: real-time factor 14.5 -> 21)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api='blas')


def run_info(sim: Simulator, publish_rate: float, lateral_rate: float) -> RunInfo:
    """What the recorders need to know about a simulator's run."""
    cfg = sim.config
    return RunInfo(
        config=config_to_dict(cfg),
        seed=sim.seed,
        delta=cfg.uncertainty.delta,
        realization=sim.realization,
        version=__version__,
        node_x=sim.node_positions.copy(),
        gap=np.asarray(sim.gap, dtype=float).copy(),
        borehole_radius=cfg.geometry.borehole_diameter / 2.0,
        publish_rate=float(publish_rate),
        lateral_rate=float(lateral_rate),
    )


class RunSummary:
    """Streaming summary of published samples (SI units)."""

    def __init__(self, transient: float = 0.0) -> None:
        self.transient = transient
        self.n = 0
        self._rop = 0.0
        self._wob = 0.0
        self._w = 0.0
        self._w_min = math.inf
        self._w_max = -math.inf
        self._stall = 0
        self._off = 0
        self._contact = 0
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
        self._rop += s.rop
        self._wob += s.wob
        self._w += s.bit_speed
        self._w_min = min(self._w_min, s.bit_speed)
        self._w_max = max(self._w_max, s.bit_speed)
        self._stall += s.bit_speed < 0.1 * s.top_speed
        self._off += not s.on_bottom
        self._contact += bool(np.any(s.contact))

    def result(
        self,
        wall_time: float | None = None,
        sim_time: float | None = None,
        cpu_time: float | None = None,
    ) -> dict:
        """Summary figures; the real-time factor when wall and simulated times are given, and
        simulated s per CPU s of the stepping thread when its CPU time is given."""
        n = max(self.n, 1)
        mean_w = self._w / n
        out = {
            'samples': self.n,
            'mean_rop': self._rop / n,
            'mean_wob': self._wob / n,
            'mean_bit_speed': mean_w,
            'bit_speed_min': self._w_min if self.n else math.nan,
            'bit_speed_max': self._w_max if self.n else math.nan,
            'stick_slip_severity': (self._w_max - self._w_min) / mean_w
            if self.n and mean_w != 0.0
            else math.nan,
            'stall_fraction': self._stall / n,
            'off_bottom_fraction': self._off / n,
            'contact_fraction': self._contact / n,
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
        f'stalled {summary["stall_fraction"] * 100:.1f} %, off bottom '
        f'{summary["off_bottom_fraction"] * 100:.1f} %, wall contact '
        f'{summary["contact_fraction"] * 100:.1f} % of samples',
        f'depth drilled   {summary["depth"]:9.3f} m',
    ]
    if 'real_time_factor' in summary:
        lines.append(
            f'real-time factor {summary["real_time_factor"]:8.2f} '
            f'({summary["wall_time"]:.2f} s of wall time)'
        )
    return '\n'.join(lines)


def run_offline(
    sim: Simulator,
    duration: float,
    sinks: Iterable = (),
    publish_rate: float = 100.0,
    lateral_rate: float = 10.0,
    transient: float = 0.0,
) -> dict:
    """Run ``duration`` s as fast as possible, streaming into ``sinks``; returns the summary."""
    sinks = list(sinks)
    every = max(1, round(publish_rate / lateral_rate))
    info = run_info(sim, publish_rate, lateral_rate)
    for sink in sinks:
        sink.start(info)
    summary = RunSummary(transient)
    period = 1.0 / publish_rate
    start_time = sim.time
    n = round(duration * publish_rate)
    wall = time.perf_counter()
    cpu = time.thread_time()
    try:
        for k in range(n + 1):
            s = sim.sample() if k == 0 else sim.step(start_time + k * period)
            summary.add(s)
            for sink in sinks:
                sink.write(s, k % every == 0)
    finally:
        wall = time.perf_counter() - wall
        cpu = time.thread_time() - cpu
        for sink in sinks:
            sink.close()
    return summary.result(wall, sim.time - start_time, cpu)
