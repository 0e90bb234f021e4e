"""Cost of the node's stick-slip metrics per published sample, against a control period.

The node feeds every published sample to a sliding window (dynamics/metrics.py) and reports
the figures once per simulated second. Prints, for the paper's case at 100 Hz with the
default window: the cost of feeding one sample, of one report, and of one control period of
the simulator, and the share of the stepping each reporting choice (every sample, 1 Hz) adds.
"""

from __future__ import annotations

import time

from drillstring_ros.analysis.metrics import SlidingMetrics
from drillstring_ros.config import load_config
from drillstring_ros.dynamics.simulator import Simulator

PUBLISH_RATE = 100.0  # Hz
PERIODS = 300  # control periods of the simulator timed
REPEATS = 3  # the best of, against the load of a shared machine


def best(action, n: int) -> float:
    """Best over REPEATS of the mean wall time of ``n`` calls of ``action``, s."""
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for _ in range(n):
            action()
        times.append((time.perf_counter() - t0) / n)
    return min(times)


def main() -> None:
    config = load_config()
    sim = Simulator(config)
    metrics = SlidingMetrics.from_config(config, PUBLISH_RATE)
    samples = [sim.step((k + 1) / PUBLISH_RATE) for k in range(metrics.capacity)]
    for s in samples:
        metrics.add(s)
    sample = samples[-1]
    add = best(lambda: metrics.add(sample), 20000)
    report = best(metrics.result, 2000)
    steps = iter(range(metrics.capacity + 1, 10**9))
    period = best(lambda: sim.step(next(steps) / PUBLISH_RATE), PERIODS)
    print(f'window {metrics.capacity} samples ({metrics.capacity / PUBLISH_RATE:.2f} s)')
    print(f'feed one sample   {add * 1e6:8.1f} us')
    print(f'one report        {report * 1e6:8.1f} us')
    print(f'control period    {period * 1e6:8.1f} us (simulator)')
    print(f'reported every sample: +{100 * (add + report) / period:.2f} % of the stepping')
    once = add + report / PUBLISH_RATE
    print(f'reported at 1 Hz:      +{100 * once / period:.2f} % of the stepping')


if __name__ == '__main__':
    main()
