"""Forecast throughput on this machine and how it scales with the number of realizations.

The paper's case run to ``--at`` s, then forecasts of two scenarios (hold; 8 rad/s from the
fork) at delta 0.1 in ``--workers`` worker processes (``studies.forecast_pool``, the code the
node's ``~/forecast`` runs), for each N of ``--realizations``: the wall time and the
simulated seconds per wall second, with the load average at the start of each.

Usage: python benchmarks/bench_forecast.py [--at 30] [--horizon 10] [--workers 2]
       [--realizations 4 16 64]
"""

from __future__ import annotations

import argparse
import os
import time

from drillstring_ros import load_config
from drillstring_ros.dynamics.evolve import control_steps
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.studies.forecast import Limits, Scenario, check_request
from drillstring_ros.studies.forecast_pool import Forecaster
from drillstring_ros.studies.forecast_rows import take_snapshot

RATE = 100.0  # Hz, the node's control rate
CASES = [Scenario('hold'), Scenario('8 rad/s', (0.0,), (8.0,))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--at', type=float, default=30.0, help='fork time, s')
    parser.add_argument('--horizon', type=float, default=10.0, help='s')
    parser.add_argument('--workers', type=int, default=2)
    parser.add_argument('--realizations', type=int, nargs='+', default=[4, 16, 64])
    args = parser.parse_args()
    sim = Simulator(load_config())
    steps = control_steps(sim.dt, RATE)
    sim.periods(round(args.at * RATE), steps)
    snapshot = take_snapshot(sim)
    limits = Limits.of(sim)
    forecaster = Forecaster(sim.basis, args.workers)
    try:
        warm = check_request(0.5, 2, 0.1, 1, CASES, [], 0.0, limits, 0.0)
        forecaster.run(snapshot, warm, steps)  # the workers started and compiled
        for n in args.realizations:
            request = check_request(args.horizon, n, 0.1, 1, CASES, [], 0.0, limits, 0.0)
            load = os.getloadavg()[0]
            start = time.perf_counter()
            forecaster.run(snapshot, request, steps)
            wall = time.perf_counter() - start
            simulated = len(CASES) * n * args.horizon
            print(
                f'N {n:4d} x {len(CASES)} scenarios x {args.horizon:g} s: wall {wall:6.1f} s, '
                f'{simulated / wall:6.1f} simulated s per wall s (load average {load:.1f})',
                flush=True,
            )
    finally:
        forecaster.close()


if __name__ == '__main__':
    main()
