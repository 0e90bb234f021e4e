"""One run of the drill-string model as fast as possible, optionally recorded (MCAP, rerun).
Exit codes: 0 done, 2 bad input (one line on stderr), 3 the solver failed, 4 a recording
failed mid-run (a full disk: the MCAP stays complete and readable up to shortly before it).
"""

from __future__ import annotations

import argparse
import json
import sys

from drillstring_ros.config import load_config
from drillstring_ros.runtime.options import add_option, check_rates


def _index(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be a non-negative integer, got {text}')
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``drillstring simulate``; those the node also has are checked as it checks
    its parameters (:mod:`drillstring_ros.runtime.options`)."""
    parser.add_argument('--config', metavar='FILE', help='YAML configuration (over the defaults)')
    add_option(parser, '--duration', 'duration', 'simulated time, s', default=20.0, positive=True)
    add_option(parser, '--delta', 'delta', 'dispersion of the random bit-rock germ')
    add_option(parser, '--seed', 'seed', 'seed of the germ (default: config)')
    parser.add_argument('--realization', type=_index, default=0, help='realization index')
    add_option(parser, '--dt', 'dt', 'time step, s (default: config)')
    parser.add_argument(
        '--transient', type=float, default=0.0, help='seconds left out of the summary figures'
    )
    add_option(parser, '--rate', 'publish_rate', 'sample (publish) rate, Hz', default=100.0)
    add_option(parser, '--lateral-rate', 'lateral_rate', 'lateral profile rate, Hz', default=10.0)
    parser.add_argument('--mcap', metavar='PATH', help='write an MCAP recording')
    parser.add_argument('--rrd', metavar='PATH', help='write a rerun recording')
    parser.add_argument(
        '--overwrite', action='store_true', help='replace existing recording files'
    )
    parser.add_argument('--json', action='store_true', help='print the summary as JSON')


def run(args: argparse.Namespace) -> int:
    """Run and print the summary; exit code 0, 2 on bad input, 3 on a solver failure, 4
    (``EXIT_RECORDING``) when a recording failed mid-run."""
    from drillstring_ros.analysis.summary import format_summary
    from drillstring_ros.dynamics.evolve import run_info, run_offline, single_thread_blas
    from drillstring_ros.dynamics.simulator import Simulator, SolverError
    from drillstring_ros.recorders.output import exit_code
    from drillstring_ros.recorders.sinks import SinkError, open_sinks

    single_thread_blas()

    overrides: dict = {}
    if args.delta is not None:
        overrides.setdefault('uncertainty', {})['delta'] = args.delta
    if args.seed is not None:
        overrides.setdefault('uncertainty', {})['seed'] = args.seed
    if args.dt is not None:
        overrides['integrator'] = {'dt': args.dt}
    cfg = load_config(args.config, overrides)
    check_rates(args.rate, args.lateral_rate, cfg.integrator.dt)
    sim = Simulator(cfg, realization=args.realization)
    info = run_info(sim, args.rate, args.lateral_rate)
    try:
        opened = open_sinks(
            info,
            args.mcap or '',
            'save' if args.rrd else 'off',
            args.rrd or '',
            overwrite=args.overwrite,
            footer=True,
        )
    except SinkError as exc:
        print(f'drillstring simulate: {exc}', file=sys.stderr)
        return 2
    sinks = [o.sink for o in opened]
    try:
        summary = run_offline(
            sim, args.duration, sinks, args.rate, args.lateral_rate, args.transient
        )
    except SolverError as exc:
        print(f'drillstring simulate: solver failure: {exc}')
        return 3
    summary.update(
        seed=sim.seed,
        delta=cfg.uncertainty.delta,
        duration=args.duration,
        dt=cfg.integrator.dt,
        mean_iterations=sim.stats.mean_iterations,
        halvings=sim.stats.halvings,
    )
    errors = {o.kind: o.sink.error for o in opened if o.sink.error}
    if errors:
        summary['recorder_errors'] = errors
    if args.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
    else:
        print(format_summary(summary))
        for path in (args.mcap, args.rrd):
            if path:
                print(f'recording: {path}')
        for name, err in errors.items():
            print(f'{name} failed: {err}')
    return exit_code(sinks)
