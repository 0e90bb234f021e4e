"""Monte Carlo runner of the stochastic bit-rock model: N realizations plus the mean model.

Realization i of a run seeded ``seed`` is ``Simulator(config with delta, seed, realization=i)``
and depends on (seed, i) alone; the mean model is the same configuration with delta = 0.
Each realization is recorded at ``spec.sample_dt`` and reduced where it runs
(``ensemble.summarize``), so only small summaries travel back. The tasks (mean model first) are
cut into ceil(N / ``batch``) consecutive batches whose sizes differ by one at most (no short
batch left to run alone at the end), each advanced together in one vectorized state
(``dynamics.batch``), on local processes (``workers``, forked from one server that has
imported the simulator stack, and given the modal basis computed once by the parent) or on a
Dask cluster (``scheduler='tcp://host:port'``). Each process builds its batch (on one modal
basis, as many rows as the largest batch) once and redraws the germs with ``Simulator.reset``.
A realization's results are its single run's bit for bit (``dynamics.batch_steps``), whatever
the batch size and the number of workers, and they are aggregated in realization order. A
realization whose simulation fails is recorded as failed; the others of its batch go on.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import os
import sys
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg  # noqa: F401  (loads scipy's BLAS before BLAS below finds it)
from threadpoolctl import ThreadpoolController

from drillstring_ros.config import Config
from drillstring_ros.dynamics.bit.germ import check_delta
from drillstring_ros.dynamics.evolve import control_steps
from drillstring_ros.model.modal import ModalBasis, modal_analysis
from drillstring_ros.studies.ensemble import (
    Ensemble,
    EnsembleStats,
    RecordSpec,
    Summary,
    failed_summary,
    summarize,
)
from drillstring_ros.studies.workers import start_server

if TYPE_CHECKING:
    from drillstring_ros.dynamics.batch.rows import Batch

# numpy's and scipy's BLAS, found once at import (both are loaded by then): finding them walks
# the loaded libraries (dl_iterate_phdr) with a Python callback, which deadlocks with a thread
# that loads an extension module meanwhile (the command imports matplotlib in one).
BLAS = ThreadpoolController()

MEAN_MODEL = -1  # realization index of the mean model (delta = 0)
BATCH = 8  # realizations advanced together (the mean model is one of the first batch)
# The largest run: its tasks are listed up front and its statistics kept (about 37 kB per
# realization of 20 s, so 3.7 GB at this size; docs/montecarlo.md).
MAX_REALIZATIONS = 100_000


@dataclass(frozen=True)
class Task:
    """One simulation to run: realization ``realization`` (MEAN_MODEL for the mean model)."""

    config: Config  # with the run's delta (the mean model uses delta = 0)
    spec: RecordSpec
    seed: int
    realization: int


def with_delta(config: Config, delta: float, seed: int | None = None) -> Config:
    """``config`` with the dispersion ``delta`` (and the seed, when given)."""
    u = config.uncertainty
    u = dataclasses.replace(u, delta=check_delta(delta), seed=u.seed if seed is None else seed)
    return dataclasses.replace(config, uncertainty=u)


def record(batch: Batch, spec: RecordSpec) -> dict[str, np.ndarray]:
    """Step the running rows of ``batch`` from the start for spec.duration s, sampled every
    spec.sample_dt s. Returns (R, spec.n_samples) arrays of what summarize() needs; ``radial``
    is taken at the node nearest spec.x_radial. A failed row's record ends at its failure."""
    sim = batch.sims[0]
    node = int(np.argmin(np.abs(sim.node_positions - spec.x_radial)))
    return batch.record(spec.n_samples, sample_steps(sim.dt, spec), node)


_WORKER_BATCH: list[Batch] = []  # this process's batch, kept from call to call
_WORKER_BASIS: list[tuple[Config, ModalBasis]] = []  # (model, its basis) sent by the parent


def model_basis(model: Config) -> ModalBasis:
    """The modal basis of ``model`` (a configuration with delta 0), computed with one BLAS
    thread as in :func:`run_batch`, so that a basis made anywhere has the same bits."""
    with BLAS.limit(limits=1):
        return modal_analysis(model)


def _init_worker(model: Config, basis: ModalBasis) -> None:
    """A local worker process: keep the parent's basis of ``model`` for its batches."""
    _WORKER_BASIS[:] = [(model, basis)]


def _batch_for(tasks: list[Task], rows: int) -> Batch:
    """A Batch of ``rows`` rows for the tasks' model: this process's last one when it has
    them, else one built on a single modal basis (the parent's when it sent one)."""
    from drillstring_ros.dynamics.batch.rows import Batch  # numba: workers only
    from drillstring_ros.dynamics.simulator import Simulator

    model = with_delta(tasks[0].config, 0.0, 0)
    if _WORKER_BATCH:
        batch = _WORKER_BATCH[0]
        if len(batch.sims) == rows and with_delta(batch.sims[0].config, 0.0, 0) == model:
            return batch
    basis = next((b for m, b in _WORKER_BASIS if m == model), None)
    first = Simulator(model, basis=basis)
    sims = [first] + [Simulator(model, reduced=first.reduced) for _ in range(rows - 1)]
    _WORKER_BATCH[:] = [Batch(sims)]
    return _WORKER_BATCH[0]


def run_batch(tasks: list[Task], rows: int | None = None) -> list[Summary]:
    """Simulate tasks of one model together (a worker's unit) and reduce each to its Summary,
    in order. A realization whose simulation fails is recorded as failed, the others go on.
    They run in a Batch of ``rows`` >= len(tasks) rows (default len(tasks)), the last rows
    idle: a run gives every batch the same rows, whichever process takes it."""
    start = time.perf_counter()
    spec = tasks[0].spec
    with BLAS.limit(limits=1):  # the same arithmetic whatever the process layout
        batch = _batch_for(tasks, max(rows or 0, len(tasks)))
        batch.reset([(t.seed, max(t.realization, 0), t.config.uncertainty.delta) for t in tasks])
        hist = record(batch, spec)
    wall = (time.perf_counter() - start) / len(tasks)
    out = []
    for r, task in enumerate(tasks):
        delta = task.config.uncertainty.delta
        germ = batch.sims[r].germ
        if batch.errors[r] is not None:
            out.append(
                failed_summary(
                    task.realization, delta, germ, batch.errors[r], batch.failed_at[r], wall
                )
            )
            continue
        row = {name: values[r] for name, values in hist.items()}
        summary = summarize(row, spec, task.realization, delta, germ, wall)
        if spec.keep_history:
            row['time'] = np.arange(spec.n_samples) * spec.sample_dt
            summary = dataclasses.replace(summary, history=row)
        out.append(summary)
    return out


def run_task(task: Task) -> Summary:
    """Simulate one realization and reduce it to its Summary."""
    return run_batch([task])[0]


def _batches(tasks: list[Task], size: int) -> list[tuple[int, list[Task]]]:
    """ceil((len(tasks) - 1) / size) consecutive batches (``size`` realizations each, the mean
    model one more task) with the index of their first task, sizes shared out evenly, the
    larger first; they depend on len(tasks) and ``size`` only, never on the workers."""
    count = max(1, math.ceil((len(tasks) - 1) / size))
    small, larger = divmod(len(tasks), count)
    out, first = [], 0
    for b in range(count):
        n = small + (b < larger)
        out.append((first, tasks[first : first + n]))
        first += n
    return out


@dataclass(frozen=True)
class MonteCarloResult:
    """A finished run: statistics, the mean model and per-realization scalars."""

    stats: EnsembleStats
    mean_model: Summary
    table: list[dict]  # one row per realization (failed ones included), in order
    seed: int
    wall_time: float  # s for the whole run
    workers: int  # local processes, or the Dask workers when scheduler is set
    scheduler: str

    @property
    def simulated_time(self) -> float:
        """Simulated seconds over all realizations and the mean model."""
        return (len(self.table) + 1) * self.stats.spec.duration

    def throughput(self) -> float:
        """Simulated seconds per wall second, aggregate."""
        return self.simulated_time / self.wall_time


def _table_row(s: Summary) -> dict:
    """Scalars of one realization; the response fields are None when it failed."""
    germ = s.germ
    row = {
        'realization': s.realization,
        'failed': s.failed,
        'error': s.error,
        'failed_at': s.failed_at if s.failed else None,
        'g11': float(germ[0, 0]),
        'g12': float(germ[0, 1]),
        'g22': float(germ[1, 1]),
    }
    response = {
        'mean_rop': s.mean_rop,
        'lost_contact': s.lost_contact,
        'lifted_off': s.lifted_off,
        'stalled': s.stalled,
        'off_bottom_fraction': s.off_bottom_fraction,
        'bit_speed_min': s.bit_speed_range[0],
        'bit_speed_max': s.bit_speed_range[1],
    }
    row.update({k: None if s.failed else v for k, v in response.items()})
    row['wall_time'] = s.wall_time
    return row


def _on_local_processes(
    batches: list[tuple[int, list[Task]]], workers: int
) -> Iterator[tuple[int, Summary]]:
    """(task index, Summary) as the batches finish on ``workers`` processes (1: here).

    The workers fork from a server process that has imported the simulator stack once, and
    get the modal basis computed once here (while that server starts) instead of each
    computing its own."""
    rows = len(batches[0][1])  # the largest batch
    if workers == 1:
        for first, batch in batches:
            yield from enumerate(run_batch(batch, rows), start=first)
        return
    ctx = start_server()  # (at once when the command started it) imports while the basis is made
    model = with_delta(batches[0][1][0].config, 0.0, 0)
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=ctx,
        initializer=_init_worker,
        initargs=(model, model_basis(model)),
    )
    try:
        futures = {pool.submit(run_batch, b, rows): i for i, b in batches}
        for fut in as_completed(futures):
            yield from enumerate(fut.result(), start=futures[fut])
    finally:  # on an error or an interrupt, drop what has not started
        pool.shutdown(wait=True, cancel_futures=True)


def _on_dask(
    batches: list[tuple[int, list[Task]]], scheduler: str, info: dict
) -> Iterator[tuple[int, Summary]]:
    """(task index, Summary) as the batches finish on a Dask cluster; sets info['workers']."""
    from distributed import Client
    from distributed import as_completed as dask_completed

    with Client(scheduler, set_as_default=False) as client:
        info['workers'] = len(client.scheduler_info()['workers'])
        futures = client.map(
            run_batch, [b for _, b in batches], rows=len(batches[0][1]), pure=False
        )
        index = {f.key: i for f, (i, _) in zip(futures, batches, strict=True)}
        for fut in dask_completed(futures, loop=client.loop):
            yield from enumerate(fut.result(), start=index[fut.key])


def _progress(total: int, enabled: bool | None):
    from tqdm import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty() and not os.environ.get('CI')
    return tqdm(total=total, disable=not enabled, unit='run', desc='montecarlo', smoothing=0.1)


def _integer(name: str, value, minimum: int, maximum: int | None = None) -> int:
    """``value`` as an int; ValueError naming ``name`` unless it is an integer >= minimum
    (and <= maximum)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f'{name} must be an integer >= {minimum}, got {value!r}')
    if maximum is not None and value > maximum:
        raise ValueError(f'{name} must be at most {maximum}, got {value!r}')
    return int(value)


def sample_steps(dt: float, spec: RecordSpec) -> int:
    """Integrator steps of ``dt`` (s) per spec.sample_dt (s); ValueError unless a multiple."""
    try:
        return control_steps(dt, 1.0 / spec.sample_dt)
    except ValueError:
        raise ValueError(
            f'sample_dt must be a multiple of integrator.dt = {dt:g} s, got {spec.sample_dt:g}'
        ) from None


def run(
    config: Config,
    delta: float,
    realizations: int,
    *,
    seed: int | None = None,
    spec: RecordSpec | None = None,
    workers: int | None = None,
    batch: int = BATCH,
    scheduler: str | None = None,
    progress: bool | None = None,
    on_result: Callable[[Summary], None] | None = None,
) -> MonteCarloResult:
    """Run the mean model and ``realizations`` realizations of dispersion ``delta``.

    ``seed`` None takes the configuration's uncertainty.seed. ``batch`` realizations are
    advanced together (the results do not depend on it). ``workers`` local processes
    (default: all cores; 1 = in this process) unless ``scheduler`` names a Dask scheduler
    (``tcp://host:port``). ``progress`` None shows a bar only on a terminal outside CI.
    ``on_result`` is called with each Summary in realization order (with its full record in
    ``history`` when spec.keep_history; the run itself keeps only the reduced parts).
    Every argument is checked here: ValueError naming the argument.
    """
    delta = check_delta(delta)
    realizations = _integer('realizations', realizations, 1, MAX_REALIZATIONS)
    seed = _integer('seed', config.uncertainty.seed if seed is None else seed, 0)
    workers = _integer('workers', (os.cpu_count() or 1) if workers is None else workers, 1)
    batch = _integer('batch', batch, 1)
    if scheduler is not None and '://' not in scheduler:
        raise ValueError(f'scheduler must be an address like tcp://HOST:PORT, got {scheduler!r}')
    if scheduler is not None and importlib.util.find_spec('distributed') is None:
        raise ValueError(
            'scheduler needs the dask distributed package: pip install "dask[distributed]"'
        )
    spec = spec or RecordSpec()
    sample_steps(config.integrator.dt, spec)
    tasks = [Task(with_delta(config, 0.0, seed), spec, seed, MEAN_MODEL)]
    realization_config = with_delta(config, delta, seed)
    tasks += [Task(realization_config, spec, seed, i) for i in range(realizations)]
    start = time.perf_counter()
    info = {'workers': workers}
    batches = _batches(tasks, batch)
    if scheduler:
        stream = _on_dask(batches, scheduler, info)
    else:
        stream = _on_local_processes(batches, workers)
    arrived: dict[int, Summary] = {}
    ensemble: Ensemble | None = None
    table: list[dict] = []
    next_task = 0
    with _progress(len(tasks), progress) as bar:
        for i, summary in stream:
            arrived[i] = summary
            bar.update(1)
            while next_task in arrived:  # aggregate strictly in realization order
                s = arrived.pop(next_task)
                if on_result is not None:
                    on_result(s)
                if s.history is not None:  # handed to on_result, not kept
                    s = dataclasses.replace(s, history=None)
                if next_task == 0:
                    ensemble = Ensemble(spec, delta, mean_model=s)
                else:
                    ensemble.add(s)
                    table.append(_table_row(s))
                next_task += 1
            if ensemble is not None and ensemble.failed:
                bar.set_postfix(failed=len(ensemble.failed), refresh=False)
    return MonteCarloResult(
        stats=ensemble.stats(),
        mean_model=ensemble.mean_model,
        table=table,
        seed=seed,
        wall_time=time.perf_counter() - start,
        workers=info['workers'],
        scheduler=scheduler or '',
    )
