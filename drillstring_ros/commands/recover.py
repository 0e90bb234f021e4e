"""Make a complete MCAP file of a recording whose writer was killed (SIGKILL, power loss).

Such a file has its data up to the last flush (at most 0.5 s of wall time before the kill)
but no summary or footer, which mcap's seeking reader needs. The records readable in order,
up to the first cut-off one, are written into OUT (default FILE.recovered.mcap next to it)
with indexes, statistics, summary and footer, so any MCAP tool reads it. An existing OUT is
refused unless --overwrite. Exit codes: 0 recovered (also when FILE was already complete),
2 bad input (no such file, not an MCAP file, refused output).
"""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``drillstring recover``."""
    parser.add_argument('mcap', metavar='FILE.mcap', type=Path, help='the recording to recover')
    parser.add_argument(
        '-o',
        '--output',
        metavar='OUT.mcap',
        type=Path,
        help='the complete file to write (default FILE.recovered.mcap)',
    )
    parser.add_argument(
        '--overwrite', action='store_true', help='replace an existing OUT (refused otherwise)'
    )


def run(args: argparse.Namespace) -> int:
    """Recover; prints what was kept."""
    from drillstring_ros.recorders.mcap.recover import recover

    out = args.output or args.mcap.with_suffix('.recovered.mcap')
    result = recover(args.mcap, out, overwrite=args.overwrite)
    state = 'had all its data' if result.complete else f'read up to {result.stopped}'
    print(
        f'{args.mcap} {state}: {result.messages} messages on {result.channels} channels, '
        f'up to log time {result.end_time * 1e-9:.3f} s, written to {out}'
    )
    return 0
