"""Soak test of the node: RSS of a drillstring-sim process tree recording for a wall duration.

    python scripts/soak_node.py [--duration S] [--every S] [--real-time-factor F]
                                [--no-rerun] [--nice N] [--out DIR]

starts the node (``drillstring-sim``) in its own ROS domain with ``mcap_path`` (and
``rerun:=save`` to ``rrd_path`` unless ``--no-rerun``) at ``real_time_factor`` F, samples the
summed VmRSS of the node and all its child processes from /proc every ``--every`` s, stops it
with SIGINT after ``--duration`` s of wall time and prints the RSS curve, the growth after the
first 2 minutes (MB and MB/min) and the recordings' sizes. ``--nice`` lowers the node's
priority (at real_time_factor 0 it then runs on idle CPU only; memory does not depend on its
speed). The environment is passed on (e.g. ``MALLOC_ARENA_MAX``).
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tests'))

from ros_domain import build_ros_env, held_domain  # noqa: E402
from rss import growth_line, tree_rss_mb  # noqa: E402

PREFIX = Path(sys.prefix)
STOP_TIMEOUT = 120.0  # s the node may take to close its recordings after SIGINT


def node_command(out: Path, factor: float, rerun: bool) -> list[str]:
    """The drillstring-sim command line of a soak recording into ``out``."""
    params = [
        f'real_time_factor:={factor!r}',
        f'mcap_path:={out / "soak.mcap"}',
        'overwrite:=true',
    ]
    if rerun:
        params += ['rerun:=save', f'rrd_path:={out / "soak.rrd"}']
    args = [str(PREFIX / 'bin' / 'drillstring-sim'), '--ros-args']
    for param in params:
        args += ['-p', param]
    return args


def soak(args: argparse.Namespace, out: Path, domain: int) -> int:
    """Run and sample the node; the node's exit code."""
    env = build_ros_env(domain, out, PREFIX)
    niceness = args.nice
    with open(out / 'node.log', 'w') as log:
        node = subprocess.Popen(
            node_command(out, args.real_time_factor, not args.no_rerun),
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            preexec_fn=(lambda: os.nice(niceness)) if niceness else None,
        )
        curve: list[tuple[float, float]] = []
        t0 = time.monotonic()
        elapsed = 0.0
        while elapsed < args.duration and node.poll() is None:
            mb, count = tree_rss_mb(node.pid)
            curve.append((elapsed, mb))
            print(f'{elapsed:8.1f} s  RSS {mb:8.1f} MB  ({count} processes)', flush=True)
            next_sample = (len(curve)) * args.every
            time.sleep(max(0.0, min(next_sample, args.duration) - (time.monotonic() - t0)))
            elapsed = time.monotonic() - t0
        if node.poll() is None:
            mb, count = tree_rss_mb(node.pid)
            curve.append((elapsed, mb))
            print(f'{elapsed:8.1f} s  RSS {mb:8.1f} MB  ({count} processes, end of run)')
            node.send_signal(signal.SIGINT)
        try:
            code = node.wait(STOP_TIMEOUT)
        except subprocess.TimeoutExpired:
            node.kill()
            code = node.wait()
            print(f'soak: the node did not stop within {STOP_TIMEOUT:.0f} s', file=sys.stderr)
    print(f'node exit code {code}')
    sizes = ', '.join(f'{p.name} {p.stat().st_size / 1e6:.1f} MB' for p in out.glob('soak.*'))
    print(f'recordings: {sizes}')
    print(growth_line(curve))
    return code


def main(argv: list[str] | None = None) -> int:
    """Run the soak; exit with the node's code (1 when no ROS domain is free)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=600.0, help='wall seconds')
    parser.add_argument('--every', type=float, default=30.0, help='seconds between RSS lines')
    parser.add_argument('--real-time-factor', type=float, default=1.0)
    parser.add_argument('--no-rerun', action='store_true', help='record MCAP only')
    parser.add_argument('--nice', type=int, default=0, help='niceness of the node')
    parser.add_argument('--out', type=Path, help='directory of the recordings (default: temp)')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp, held_domain() as domain:
        if domain is None:
            print('soak: every ROS domain of the tests is in use', file=sys.stderr)
            return 1
        out = args.out or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        print(
            f'node: real_time_factor {args.real_time_factor:g}, '
            f'{"MCAP" if args.no_rerun else "MCAP + rerun save"}, nice {args.nice}, '
            f'domain {domain}, recordings in {out}',
            flush=True,
        )
        return soak(args, out, domain)


if __name__ == '__main__':
    sys.exit(main())
