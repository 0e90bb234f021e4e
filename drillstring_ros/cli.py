"""The ``drillstring`` command line: offline tools that need no ROS graph."""

from __future__ import annotations

import argparse
import importlib
import sys

from drillstring_ros.config import ConfigError
from drillstring_ros.version import __version__

# Subcommand name -> module in drillstring_ros.commands with add_arguments(parser) and run(args).
COMMANDS = {
    'modes': 'natural frequencies of the reduced basis by family',
    'simulate': 'one deterministic or stochastic run, as fast as possible',
    'montecarlo': 'Monte Carlo statistics and figures of the stochastic model',
    'replay': 'an MCAP recording into rerun with the live-run layout',
    'recover': 'a complete MCAP file from the recording of a killed process',
    'stickslip': 'stick-slip map over initial WOB and top-drive speed',
}


EXIT_CODES = (
    'Exit codes: 0 done, 2 bad input or options (one line on stderr), 130 interrupted; '
    'simulate: 3 the solver failed, 4 a recording failed mid-run; replay: 4 its recorder '
    'failed; modes: 141 when the reader of its output went away. COMMAND --help for each.'
)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser; only ``command``'s module is imported (all when None)."""
    parser = argparse.ArgumentParser(
        prog='drillstring',
        description='Stochastic nonlinear drill-string simulator (offline).',
        epilog=EXIT_CODES,
    )
    parser.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for name, summary in COMMANDS.items():
        if command not in (None, name):
            sub.add_parser(name, help=summary)
            continue
        module = importlib.import_module(f'drillstring_ros.commands.{name}')
        p = sub.add_parser(name, help=summary, description=module.__doc__)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    argv = sys.argv[1:] if argv is None else argv
    command = next((a for a in argv if a in COMMANDS), '')
    args = build_parser(command).parse_args(argv)
    try:
        return int(args.run(args) or 0)
    except ConfigError as exc:
        print(f'drillstring {args.command}: configuration error: {exc}', file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:
        print(f'drillstring {args.command}: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'drillstring {args.command}: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
