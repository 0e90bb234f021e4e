#!/usr/bin/env python3
"""The paper's case under hoisting.model block against hook_load: stick-slip severity, mean ROP
and mean WOB of the full model over a late window (the drill-off time constant of the line and
string, about 26 s, is let pass first), the block lowered at hook_load's mean ROP.

Usage: scripts/block_paper_case.py [--duration 180] [--window 120]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from drillstring_ros.analysis.metrics import severity
from drillstring_ros.config import load_config, replace
from drillstring_ros.dynamics.evolve import single_thread_blas
from drillstring_ros.dynamics.simulator import Simulator

PERIOD_STEPS = 4  # 10 ms control periods at the default dt


def statistics(sim: Simulator, duration: float, window: float) -> dict[str, float]:
    """Severity, mean ROP (m/s) and mean WOB (N) of ``sim`` run to ``duration`` (s), over the
    samples after ``window`` (s), and the wall time (s)."""
    start = time.perf_counter()
    rows = []
    while sim.time < duration - 1e-9:
        samples, error = sim.periods(100, PERIOD_STEPS)
        if error is not None:
            raise error
        rows += [(s.time, s.bit_speed, s.rop, s.wob) for s in samples]
    wall = time.perf_counter() - start
    a = np.array(rows)
    late = a[a[:, 0] > window]
    speed = late[:, 1]
    return {
        'severity': severity(speed.min(), speed.max(), speed.mean()),
        'mean_rop': float(late[:, 2].mean()),
        'mean_wob': float(late[:, 3].mean()),
        'wall': wall,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=180.0, help='s simulated')
    parser.add_argument('--window', type=float, default=120.0, help='s, start of the window')
    args = parser.parse_args()
    single_thread_blas()
    cfg = load_config()
    hook = statistics(Simulator(cfg), args.duration, args.window)
    sim = Simulator(replace(cfg, hoisting={'model': 'block'}))
    sim.set_block_velocity(hook['mean_rop'])
    block = statistics(sim, args.duration, args.window)
    lowered = hook['mean_rop']
    print(f'window {args.window:g}-{args.duration:g} s, block lowered at {lowered:.6g} m/s')
    print('| model | severity | mean ROP (mm/s) | mean WOB (kN) | wall (s) |')
    print('| --- | --- | --- | --- | --- |')
    for name, r in (('hook_load', hook), ('block', block)):
        print(
            f'| {name} | {r["severity"]:.4f} | {1e3 * r["mean_rop"]:.4f} | '
            f'{1e-3 * r["mean_wob"]:.3f} | {r["wall"]:.1f} |'
        )
    for key in ('severity', 'mean_rop', 'mean_wob'):
        print(f'block / hook_load - 1, {key}: {block[key] / hook[key] - 1.0:+.3%}')


if __name__ == '__main__':
    main()
