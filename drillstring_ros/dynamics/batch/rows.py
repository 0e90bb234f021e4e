"""R realizations of one model advanced together (``batch_steps.run_batch_steps``).

A Batch holds the state of R simulators of the same configuration (they differ in their germ:
seed, realization, delta) as rows of shared arrays; each simulator steps its own row in place,
so a row whose batched step fails is retried alone by its simulator (``Simulator.step``'s step
halving). A row that cannot be recovered is failed: it keeps its last good state and its
error, and the others go on. Batches run at a constant WOB setpoint.
"""

from __future__ import annotations

import numpy as np

from drillstring_ros.dynamics.batch.record import (
    FLAGS,
    SIGNALS,
    record_signals,
    run_batch_samples,
)
from drillstring_ros.dynamics.batch.steps import run_batch_steps
from drillstring_ros.dynamics.simulator import Simulator, SolverError
from drillstring_ros.dynamics.step import state as slot

_ROWS = ('_q', '_v', '_a', '_fields', '_st', '_counters', '_touching', '_drive')


class Batch:
    """Simulators of one configuration stepped together; ``errors[r]`` is the SolverError
    message of a failed row (None while it runs), ``failed_at[r]`` its time (s)."""

    def __init__(self, sims: list[Simulator]) -> None:
        if not sims:
            raise ValueError('a batch needs at least one simulator')
        self.sims = list(sims)
        shapes = {name: getattr(sims[0], name) for name in _ROWS}
        self.rows = {
            name: np.empty((len(sims), *x.shape), dtype=x.dtype) for name, x in shapes.items()
        }
        self.failed = np.zeros(len(sims), dtype=bool)
        self.errors: list[str | None] = [None] * len(sims)
        self.failed_at = np.full(len(sims), np.nan)
        self._args: tuple | None = None  # of the kernel, built at the first advance
        for r in range(len(sims)):
            self._bind(r)

    def _bind(self, r: int) -> None:
        """Copy simulator r's state into row r and make the simulator step that row."""
        sim = self.sims[r]
        for name, rows in self.rows.items():
            if rows.size:  # (the kinematic drive has no state: the simulator keeps its own)
                rows[r] = getattr(sim, name)
                setattr(sim, name, rows[r])

    def reset(self, germs: list[tuple[int, int, float]]) -> None:
        """Row r back to the initial state of (seed, realization, delta) ``germs[r]``; rows
        beyond len(germs) are failed (idle)."""
        self.failed[:] = True
        self._args = None
        self.errors = [None] * len(self.sims)
        self.failed_at[:] = np.nan
        for r, (seed, realization, delta) in enumerate(germs):
            self.sims[r].reset(seed=seed, realization=realization, delta=delta)
            self._bind(r)
            self.failed[r] = False

    @property
    def germs(self) -> np.ndarray:
        """(R, 3) entries (g11, g12, g22) of each row's germ."""
        return np.array([tuple(s.law.germ) for s in self.sims], dtype=float)

    def advance(self, n_steps: int) -> None:
        """Advance every running row by ``n_steps`` steps of dt."""
        self._check_constant_wob()
        while n_steps > 0:
            before = self.failed.copy()
            done = run_batch_steps(n_steps, *self._step_args())
            n_steps -= done
            self._recover_since(before)
            if done == 0:
                break

    def step_each(self, n_steps: int) -> None:
        """Advance every running row by ``n_steps`` steps of dt on its own simulator
        (``Simulator.step``: the WOB may ramp); a row that fails is failed."""
        for r in np.flatnonzero(~self.failed):
            sim = self.sims[r]
            try:
                sim.step(sim.time + n_steps * sim.dt, lateral=False)
            except SolverError as exc:
                self._fail(r, exc)
        self._args = None  # the stiffness of the first simulator's static state may be new

    def _step_args(self) -> tuple:
        """The arguments of ``run_batch_steps`` after n_steps: dt, the rows, the failed flags
        and the model's (built at the first call)."""
        if self._args is None:
            self._args = self._kernel_args()
        rows = self.rows
        return (
            self.sims[0].dt,
            rows['_q'],
            rows['_v'],
            rows['_a'],
            rows['_fields'],
            rows['_st'],
            rows['_counters'],
            rows['_touching'],
            rows['_drive'],
            self.failed,
            *self._args,
        )

    def _check_constant_wob(self) -> None:
        """ValueError unless every running row is at its WOB setpoint (batches step at a
        constant WOB: the stiffness of the static state is the first simulator's)."""
        st = self.rows['_st']
        running = ~self.failed
        if np.any(st[running, slot.STATIC_WOB] != st[running, slot.WOB_SETPOINT]):
            raise ValueError('a batch steps at a constant WOB setpoint')

    def _kernel_args(self) -> tuple:
        """The arguments of ``run_batch_steps`` after the rows: the model's (the first
        simulator's, the same for all) and the germs."""
        sim = self.sims[0]
        ig = sim.config.integrator
        return (
            sim._Mr_b,
            sim._Cr_b,
            sim._idx,
            sim._bit_modes,
            sim._top_modes,
            *sim._operators(sim.dt).args(),
            sim.max_top_accel,
            sim._drive_params,
            sim._operation.wob_rate,
            sim.law.params,
            self.germs,
            ig.tolerance,
            ig.max_iterations,
            sim.forces.args(),
        )

    def _recover_since(self, before: np.ndarray) -> None:
        """Recover (``_recover``) each row failed now that was not in ``before`` (flags)."""
        for r in np.flatnonzero(self.failed & ~before):
            self._recover(r)

    def _recover(self, r: int) -> None:
        """Retry row r's failed step on its own simulator; fail the row if that fails too."""
        sim = self.sims[r]
        try:
            sim._run(1, sim.dt, 0)
        except SolverError as exc:
            self._fail(r, exc)
            return
        self.failed[r] = False

    def _fail(self, r: int, exc: SolverError) -> None:
        """Row r failed with ``exc``: it keeps its last good state."""
        self.errors[r] = f'SolverError: {exc}'
        self.failed_at[r] = self.sims[r].time
        self.failed[r] = True

    def signals(self, node: int) -> dict[str, np.ndarray]:
        """The recorded signals of every row now (R,): bit speed (rad/s), ROP (m/s), WOB (N),
        TOB (N m), depth (m), radial displacement of ``node`` (m), on bottom, stalled."""
        return {name: values[:, 0] for name, values in self.record(1, 0, node).items()}

    def record(self, n_samples: int, sample_steps: int, node: int) -> dict[str, np.ndarray]:
        """The signals (``signals``) of every row now and after each of n_samples - 1 periods
        of ``sample_steps`` steps of dt, as (R, n_samples) arrays, in compiled calls
        (``batch_record.run_batch_samples``); a failed row's record repeats its last good
        state."""
        self._check_constant_wob()
        sim = self.sims[0]
        rows = self.rows
        out = np.empty((len(SIGNALS), len(self.sims), n_samples))
        signal_args = (
            rows['_q'],
            rows['_v'],
            rows['_st'],
            sim._bit_modes,
            np.array([s._hole0 for s in self.sims]),
            np.ascontiguousarray(sim.forces.node_v[node]),
            np.ascontiguousarray(sim.forces.node_w[node]),
        )
        k = 0
        while k < n_samples:
            if k:
                before = self.failed.copy()
                args = (out, self.failed, signal_args, self._step_args())
                k, done = run_batch_samples(k, sample_steps, *args)
                if k == n_samples:
                    break
                self._recover_since(before)  # the rows that failed in sample k's steps
                self.advance(sample_steps - done)
            record_signals(out, k, *signal_args)
            k += 1
        return {
            name: values.astype(bool) if name in FLAGS else values
            for name, values in zip(SIGNALS, out, strict=True)
        }
