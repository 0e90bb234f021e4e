"""Soak test of the recorders: RSS of a process recording MCAP + rerun at real time.

    python scripts/soak.py [--duration S] [--every S] [--rate HZ] [--no-rerun]
                           [--rerun-interval S] [--out DIR]

drives an McapSink and a RerunSink ('save', without footer as the node's) with the synthetic
stream (tests/synthetic.py), paced at real time (one simulated second per wall second), and
prints the resident set size (MB) every ``--every`` s, then the growth after the first 2
minutes (MB and MB/min). The recordings go to a temporary directory unless ``--out`` is given.
The node itself: scripts/soak_node.py.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / 'tests')]

import synthetic as syn  # noqa: E402
from rss import growth_line, status_kb  # noqa: E402

from drillstring_ros.recorders.mcap.sink import McapSink  # noqa: E402
from drillstring_ros.stream import Event, Published, play  # noqa: E402


def rss_mb() -> float:
    """Resident set size of this process (MB)."""
    return status_kb('self', 'VmRSS') / 1024.0


def paced(events: Iterable[Event], every: float, curve: list[tuple[float, float]]) -> Iterator:
    """The events at real time (simulated s = wall s); appends (t, RSS) every ``every`` s."""
    t0 = time.monotonic()
    next_report = 0.0
    for event in events:
        if isinstance(event, Published):
            delay = event.sample.time - (time.monotonic() - t0)
            if delay > 0:
                time.sleep(delay)
            elapsed = time.monotonic() - t0
            if elapsed >= next_report:
                curve.append((elapsed, rss_mb()))
                print(f'{elapsed:8.1f} s  RSS {curve[-1][1]:8.1f} MB', flush=True)
                next_report += every
        yield event


def main(argv: list[str] | None = None) -> int:
    """Run the soak; exit 1 when a recorder failed."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=600.0, help='wall seconds')
    parser.add_argument('--every', type=float, default=30.0, help='seconds between RSS lines')
    parser.add_argument('--rate', type=float, default=100.0, help='publish rate (Hz)')
    parser.add_argument('--no-rerun', action='store_true', help='record MCAP only')
    parser.add_argument(
        '--rerun-interval', type=float, help='flush interval of the rerun recorder (s)'
    )
    parser.add_argument('--out', type=Path, help='directory of the recordings (default: temp)')
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        info = syn.run_info(publish_rate=args.rate)
        sinks = [McapSink(out / 'soak.mcap', overwrite=True)]
        if not args.no_rerun:
            from drillstring_ros.recorders.rerun.sink import RerunSink

            rrd = out / 'soak.rrd'
            sinks.append(
                RerunSink(
                    'save', rrd, overwrite=True, footer=False, flush_interval=args.rerun_interval
                )
            )
        for sink in sinks:
            sink.start(info)
        curve: list[tuple[float, float]] = []
        play(sinks, paced(syn.stream(info, args.duration), args.every, curve))
        curve.append((args.duration, rss_mb()))
        print(f'{args.duration:8.1f} s  RSS {curve[-1][1]:8.1f} MB (end of run)')
        for sink in sinks:
            sink.close()
        print(f'{args.duration:8.1f} s  RSS {rss_mb():8.1f} MB (recorders closed)')
        sizes = ', '.join(f'{p.name} {p.stat().st_size / 1e6:.1f} MB' for p in out.glob('soak.*'))
        print(f'recordings: {sizes}')
    print(growth_line(curve))
    errors = [s.error for s in sinks if s.error]
    for error in errors:
        print(f'soak: {error}', file=sys.stderr)
    return 1 if errors else 0


if __name__ == '__main__':
    sys.exit(main())
