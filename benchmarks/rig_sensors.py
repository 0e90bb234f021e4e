"""Cost of the rig's sensors per published sample, against the real-time budget.

The node and each recorder read every sample through :class:`~drillstring_ros.messages.sensors.
RigTopics` (rig/surface, drawworks/state, rig/mwd as CDR). Prints its CPU time per sample
without noise (the default) and with noise on every channel, as a fraction of the 10 ms budget
of a sample at 100 Hz and real-time factor 1, and of the time per sample of an offline run at
the speed given (``--offline-rtf``, the README's figure), i.e. what the sensors would cost a
recorded offline run at that speed. The offline run without recorders does not read them.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tests'))

import synthetic as syn  # noqa: E402

from drillstring_ros.messages.sensors import RigTopics  # noqa: E402
from drillstring_ros.stream import Published  # noqa: E402

PUBLISH_RATE = 100.0
DURATION = 600.0  # s of synthetic stream
REPEATS = 3  # the best of, against the load of a shared machine
NOISE = {
    'hook_load': 2.0e3,
    'surface_torque': 100.0,
    'top_drive_speed': 0.01,
    'block_position': 1.0e-3,
    'bit_depth': 1.0e-3,
    'hole_depth': 1.0e-3,
}


def cost_per_sample(noise: bool) -> float:
    """CPU time (s) per sample of RigTopics.messages over the synthetic stream."""
    info = syn.run_info(publish_rate=PUBLISH_RATE)
    if noise:
        info.config['sensors'] = info.config['sensors'] | {'noise': NOISE}
    samples = [e.sample for e in syn.stream(info, DURATION) if isinstance(e, Published)]
    best = float('inf')
    for _ in range(REPEATS):
        topics = RigTopics.of_run(info)
        start = time.process_time()
        for s in samples:
            topics.messages(round(s.time * 1e9), s)
        best = min(best, (time.process_time() - start) / len(samples))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--offline-rtf', type=float, default=100.0)
    args = parser.parse_args()
    budget = 1.0 / PUBLISH_RATE
    offline = budget / args.offline_rtf
    for noise in (False, True):
        cost = cost_per_sample(noise)
        print(
            f'rig sensors {"with" if noise else "without"} noise: {1e6 * cost:.1f} us per sample, '
            f'{100 * cost / budget:.2f} % of the real-time budget, '
            f'{100 * cost / offline:.1f} % of an offline sample at {args.offline_rtf:g}x'
        )


if __name__ == '__main__':
    main()
