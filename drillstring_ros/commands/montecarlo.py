"""Monte Carlo analysis of the stochastic bit-rock model: N realizations of dispersion delta
plus the mean model; writes the statistics (mean model, mean of the stochastic model, 95 %
envelope by quantiles) as PNG figures, JSON and CSV into --out."""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import os
import sys
import threading
from pathlib import Path

from drillstring_ros.config import load_config
from drillstring_ros.studies.ensemble import RecordSpec
from drillstring_ros.studies.montecarlo import MAX_REALIZATIONS
from drillstring_ros.studies.workers import start_server


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``drillstring montecarlo``."""
    parser.add_argument(
        '--delta',
        type=float,
        required=True,
        help='dispersion of the random germ, 0 <= delta < sqrt(3/7)',
    )
    parser.add_argument(
        '--realizations',
        type=int,
        required=True,
        metavar='N',
        help=f'number of realizations, 1 to {MAX_REALIZATIONS}',
    )
    parser.add_argument(
        '--duration',
        type=float,
        default=20.0,
        metavar='S',
        help='simulated seconds per realization (default 20)',
    )
    parser.add_argument(
        '--seed',
        type=int,
        default=None,
        help='seed of the run (default: uncertainty.seed of the configuration)',
    )
    parser.add_argument(
        '--workers',
        type=int,
        default=None,
        metavar='K',
        help='local worker processes, also drawing the figures (default: all cores; 1 = no '
        'subprocess)',
    )
    parser.add_argument(
        '--batch',
        type=int,
        default=None,
        metavar='B',
        help='realizations advanced together per worker call (default 8); the results '
        'do not depend on it',
    )
    parser.add_argument(
        '--scheduler',
        default=None,
        metavar='ADDR',
        help='Dask scheduler address, e.g. tcp://127.0.0.1:8786 (instead of local workers)',
    )
    parser.add_argument(
        '--out',
        type=Path,
        default=Path('out/montecarlo'),
        metavar='DIR',
        help='output directory (default out/montecarlo)',
    )
    parser.add_argument(
        '--config',
        type=Path,
        default=None,
        metavar='FILE',
        help='YAML configuration merged over the defaults',
    )
    parser.add_argument(
        '--sample-dt',
        type=float,
        default=0.01,
        metavar='S',
        help='recording interval, s, a multiple of integrator.dt (default 0.01)',
    )
    parser.add_argument(
        '--histories',
        action='store_true',
        help='also write the full record of every realization to DIR/histories/*.npz',
    )
    parser.add_argument(
        '--progress',
        action=argparse.BooleanOptionalAction,
        default=None,
        help='progress bar (default: only on a terminal, not in CI)',
    )


def run(args: argparse.Namespace) -> int:
    """Run the analysis, write the files, print a short summary; returns the exit code.

    The arguments are checked by ``studies.montecarlo.run`` and ``RecordSpec`` (ValueError)."""
    if args.scheduler is None and (args.workers or os.cpu_count() or 1) > 1:
        start_server()  # the workers' imports run while this process starts up
    from drillstring_ros.studies import montecarlo, outputs  # the simulator stack only now

    # matplotlib is imported while the workers run, not after them
    figures = threading.Thread(
        target=importlib.import_module, args=('drillstring_ros.studies.figures',), daemon=True
    )
    figures.start()
    config = load_config(args.config)
    spec = RecordSpec.for_duration(args.duration, args.sample_dt)
    on_result = None
    if args.histories:
        spec = dataclasses.replace(spec, keep_history=True)
        on_result = outputs.history_writer(args.out / 'histories')
    result = montecarlo.run(
        config,
        args.delta,
        args.realizations,
        seed=args.seed,
        spec=spec,
        workers=args.workers,
        batch=montecarlo.BATCH if args.batch is None else args.batch,
        scheduler=args.scheduler,
        progress=args.progress,
        on_result=on_result,
    )
    figures.join()
    cores = os.cpu_count() or 1
    paths = outputs.write_outputs(
        result,
        args.out,
        outputs.run_record(result, args.config),
        processes=min(cores, args.workers or cores),  # the figures: local processes too
    )
    if result.mean_model.failed:
        print(
            f'warning: the mean model failed at t = {result.mean_model.failed_at:.3f} s: '
            f'{result.mean_model.error}',
            file=sys.stderr,
        )
    print(outputs.report(result))
    print(f'wrote {len(paths)} files into {args.out}')
    return 0
