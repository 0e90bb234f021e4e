"""Replay an MCAP recording into rerun with the same layout as a live run.

The recording is decoded (mcap_ros2) into the published stream and fed through the same rerun
recorder the node uses: same entities, same blueprint. Without --rrd or --spawn the output
is FILE.rrd next to the recording; an existing .rrd is refused unless --overwrite.
Exit codes: 0 replayed, 2 bad input (unreadable recording, refused output, rerun-sdk missing),
4 the rerun recorder failed (viewer or disk).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``drillstring replay``."""
    parser.add_argument('mcap', metavar='FILE.mcap', type=Path, help='the recording to replay')
    out = parser.add_mutually_exclusive_group()
    out.add_argument('--rrd', metavar='OUT.rrd', type=Path, help='write a rerun recording')
    out.add_argument('--spawn', action='store_true', help='stream into a new rerun viewer')
    parser.add_argument(
        '--overwrite', action='store_true', help='replace an existing OUT.rrd (refused otherwise)'
    )


def run(args: argparse.Namespace) -> int:
    """Replay; prints what was replayed. Exit EXIT_RECORDING when the recorder failed."""
    try:
        from drillstring_ros.recorders.mcap.source import McapSource
        from drillstring_ros.recorders.output import EXIT_RECORDING
        from drillstring_ros.recorders.rerun.sink import RerunSink
        from drillstring_ros.stream import play
    except ImportError as exc:
        raise ValueError(f'replay needs mcap, mcap-ros2-support and rerun-sdk: {exc}') from None
    source = McapSource(args.mcap)
    if args.spawn:
        sink = RerunSink('spawn')
        target = 'a new rerun viewer'
    else:
        out = args.rrd or args.mcap.with_suffix('.rrd')
        sink = RerunSink('save', out, overwrite=args.overwrite)
        target = str(out)
    try:
        sink.start(source.info)
    except ImportError as exc:
        raise ValueError(f'replay needs rerun-sdk (pip install rerun-sdk): {exc}') from None
    samples = play([sink], source.events())
    sink.close()
    if source.truncated:
        print(
            f'{args.mcap}: no summary (recorder killed?): replayed up to the last complete record',
            file=sys.stderr,
        )
    if sink.error:
        print(f'drillstring replay: {sink.error}', file=sys.stderr)
        return EXIT_RECORDING
    print(f'replayed {samples} samples from {args.mcap} into {target}')
    return 0
