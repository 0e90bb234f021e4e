"""Forecasts in worker processes (or in this one), away from the real-time loop's GIL.

The workers fork from the Monte Carlo's fork server (``workers``), keep the modal basis of the
simulator they forecast (sent once, when the pool starts: the snapshots travel without it),
run with ordinary scheduling at a lower priority (``NICE``) than the node and with one BLAS
thread. A scenario's N realizations are cut into as many consecutive shares as there are
workers per scenario, each stepped in one Batch; the shares' rows are joined in realization
order, so the figures do not depend on the number of workers (0: all in this process).
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.model.modal import ModalBasis
from drillstring_ros.studies.forecast import Band, Request, Rows, reduce
from drillstring_ros.studies.forecast_rows import Cancelled, Plan, dumps, loads, run_rows
from drillstring_ros.studies.workers import start_server

NICE = 10  # added to the workers' niceness: the node's stepping thread goes first
OWNER_POLL = 1.0  # s between a worker's looks at the process that started it
_WORKER: dict = {}  # this worker's basis and cancel flag


def shares(n: int, parts: int) -> list[tuple[int, int]]:
    """(first, count) of ``parts`` consecutive shares of n realizations (sizes differ by one
    at most; no empty share)."""
    parts = max(1, min(parts, n))
    bounds = [n * k // parts for k in range(parts + 1)]
    return [(a, b - a) for a, b in zip(bounds, bounds[1:], strict=False)]


def _init_worker(basis: ModalBasis, cancelled, owner: int) -> None:
    from drillstring_ros.studies.montecarlo import BLAS

    # ordinary scheduling whatever the starting thread had (a node's threads run SCHED_FIFO
    # while it paces: real-time workers would take the cores from its stepping thread)
    os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    os.nice(NICE)
    BLAS.limit(limits=1)
    _WORKER.update(basis=basis, cancelled=cancelled)
    threading.Thread(target=_end_with, args=(owner,), daemon=True).start()


def _end_with(owner: int) -> None:
    """End this worker once process ``owner`` has ended (killed: it never shut the pool)."""
    while True:
        time.sleep(OWNER_POLL)
        try:
            os.kill(owner, 0)
        except ProcessLookupError:
            os._exit(0)


def _worker_rows(snapshot: bytes, request: Request, k: int, share: tuple[int, int, int]) -> Rows:
    return run_rows(
        loads(snapshot, _WORKER['basis']),
        request,
        request.scenarios[k],
        share,
        _WORKER['cancelled'],
    )


class Forecaster:
    """Runs forecasts of snapshots of simulators on ``basis``, one at a time, in ``workers``
    processes (0: in the calling thread)."""

    def __init__(self, basis: ModalBasis, workers: int) -> None:
        self.basis = basis
        self.workers = workers
        self._pool: ProcessPoolExecutor | None = None
        if workers > 0:
            ctx = start_server()
            self._cancel = ctx.Event()
            self._pool = ProcessPoolExecutor(
                workers,
                mp_context=ctx,
                initializer=_init_worker,
                initargs=(basis, self._cancel, os.getpid()),
            )
        else:
            self._cancel = threading.Event()

    def cancel(self) -> None:
        """Stop the forecast that runs (its ``run`` raises Cancelled)."""
        self._cancel.set()

    def run(
        self,
        snapshot: Simulator,
        request: Request,
        period_steps: int,
        progress: Callable[[int, int], None] = lambda done, total: None,
    ) -> list[Band]:
        """The bands of each scenario of ``request`` from ``snapshot`` (``forecast_rows``),
        in control periods of ``period_steps`` steps; ``progress(done, total)`` after each
        share (realizations over all scenarios). Raises Cancelled after ``cancel``."""
        self._cancel.clear()
        start = time.perf_counter()
        n, scenarios = request.realizations, request.scenarios
        per = math.ceil(max(self.workers, 1) / len(scenarios))
        tasks = [
            (k, (first, count, period_steps))
            for k in range(len(scenarios))
            for first, count in shares(n, per)
        ]
        total = n * len(scenarios)
        parts: dict[int, list[tuple[int, Rows]]] = {k: [] for k in range(len(scenarios))}
        walls = {}
        done = 0
        for (k, share), rows in self._results(snapshot, request, tasks):
            parts[k].append((share[0], rows))
            done += share[1]
            if len(parts[k]) == len(tasks) // len(scenarios):
                walls[k] = time.perf_counter() - start
            progress(done, total)
        times = Plan.of(request.horizon, snapshot.dt, period_steps).times
        return [
            reduce(
                s.name,
                Rows.join([r for _, r in sorted(parts[k], key=_first)]),
                times,
                request,
                walls[k],
            )
            for k, s in enumerate(scenarios)
        ]

    def _results(self, snapshot: Simulator, request: Request, tasks: list):
        """(task, Rows) of each task as they complete."""
        if self._pool is None:
            for k, share in tasks:
                rows = run_rows(snapshot, request, request.scenarios[k], share, self._cancel)
                yield (k, share), rows
            return
        data = dumps(snapshot)
        futures: dict[Future, tuple] = {
            self._pool.submit(_worker_rows, data, request, k, share): (k, share)
            for k, share in tasks
        }
        try:
            pending = set(futures)
            while pending:
                finished, pending = wait(pending, timeout=0.05, return_when=FIRST_COMPLETED)
                if self._cancel.is_set():
                    raise Cancelled
                for f in finished:
                    yield futures[f], f.result()
        finally:
            for f in futures:
                f.cancel()

    def close(self) -> None:
        """Stop the worker processes."""
        if self._pool is not None:
            self._cancel.set()
            self._pool.shutdown(wait=True, cancel_futures=True)


def _first(item: tuple[int, Rows]) -> int:
    return item[0]
