"""The files of a finished Monte Carlo run: statistics.json, CSV tables, PNG figures and, on
request, the full record of every realization (SI units throughout)."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from drillstring_ros.studies.ensemble import SIGNALS, UNITS, EnsembleStats, Summary
from drillstring_ros.studies.montecarlo import MonteCarloResult
from drillstring_ros.version import __version__


def run_record(result: MonteCarloResult, config_file: Path | None) -> dict:
    """The ``run`` section of statistics.json: how the run was made and how long it took."""
    stats = result.stats
    return {
        'version': __version__,
        'config_file': str(config_file) if config_file else None,
        'delta': stats.delta,
        'realizations': len(result.table),
        'seed': result.seed,
        'duration': stats.spec.duration,
        'workers': result.workers,
        'scheduler': result.scheduler,
        'wall_time': result.wall_time,
        'throughput': result.throughput(),
        'mean_model_error': result.mean_model.error or None,
    }


def write_outputs(
    result: MonteCarloResult, out: Path, run: dict, processes: int = 1
) -> list[Path]:
    """statistics.json (with ``run`` as its run section), the CSV tables and the PNG figures
    (drawn by ``processes`` processes) of a finished run into directory ``out``; returns the
    paths."""
    from drillstring_ros.studies import figures  # matplotlib only when figures are made

    out.mkdir(parents=True, exist_ok=True)
    stats = result.stats
    document = {'run': run, **stats.to_json()}
    paths = [out / 'statistics.json']
    paths[0].write_text(json.dumps(json_ready(document), indent=1, allow_nan=False))
    header = list(result.table[0])
    paths.append(
        _write_csv(
            out / 'realizations.csv', header, [[r[k] for r in result.table] for k in header]
        )
    )
    paths.append(
        _write_csv(out / 'spectra.csv', *_band_columns(stats, 'spectrum', 'frequency (Hz)'))
    )
    paths.append(_write_csv(out / 'time.csv', *_band_columns(stats, 'time', 'time (s)')))
    c = stats.convergence
    paths.append(_write_csv(out / 'convergence.csv', list(c), list(c.values())))
    paths += figures.write_all(stats, out, processes)
    return paths


def history_writer(directory: Path) -> Callable[[Summary], None]:
    """A callback writing each realization's full record as ``directory``/NAME.npz."""
    directory.mkdir(parents=True, exist_ok=True)

    def write(s: Summary) -> None:
        if s.history is None:  # failed: no record
            return
        name = 'mean_model' if s.realization < 0 else f'realization_{s.realization:05d}'
        np.savez_compressed(directory / f'{name}.npz', germ=s.germ, **s.history)

    return write


def report(result: MonteCarloResult) -> str:
    """A few lines for the terminal: outcome, mean ROP and throughput of a finished run."""
    stats = result.stats
    rop = stats.mean_rop * 1e3
    lo, hi = np.quantile(rop, [0.025, 0.975])
    return '\n'.join(
        [
            f'delta = {stats.delta:g}: {len(stats.realizations)} realizations ok, '
            f'{len(stats.failed)} failed, {int(stats.lost_contact.sum())} lost contact with '
            f'the rock ({int(stats.stalled.sum())} stalled on it, '
            f'{int(stats.lifted_off.sum())} lifted off)',
            f'mean ROP: mean model {stats.mean_rop_mean_model * 1e3:.4g} mm/s, stochastic mean '
            f'{rop.mean():.4g} mm/s, 2.5-97.5 % quantiles [{lo:.4g}, {hi:.4g}] mm/s',
            f'{result.simulated_time:.0f} simulated s in {result.wall_time:.1f} s wall '
            f'({result.throughput():.2f} simulated s per wall s)',
        ]
    )


def json_ready(x):
    """JSON-ready copy: numpy scalars as Python numbers, non-finite floats as null."""
    if isinstance(x, dict):
        return {k: json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_ready(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _write_csv(path: Path, header: list[str], columns: list) -> Path:
    with path.open('w', newline='') as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows(zip(*columns, strict=True))
    return path


def _band_columns(stats: EnsembleStats, part: str, axis: str) -> tuple[list[str], list]:
    """Header and columns of one table: the axis, then per signal the mean model, the mean
    and the 2.5 % and 97.5 % quantiles (``part``: 'time' or 'spectrum')."""
    bands = getattr(stats, part)
    header, columns = [axis], [bands[SIGNALS[0]].axis]
    for signal in SIGNALS:
        band = bands[signal]
        for name, values in (
            ('mean_model', band.mean_model),
            ('mean', band.mean),
            ('q025', band.lower),
            ('q975', band.upper),
        ):
            if values is not None:
                header.append(f'{signal}_{name} ({UNITS[signal]})')
                columns.append(values)
    return header, columns
