"""R realizations of one model advanced together (``steps.run_batch_steps``).

A Batch holds the state of R simulators of the same configuration on one ``ReducedModel`` (they
differ in their germ: seed, realization, delta) as rows of shared arrays; each simulator steps
its own row in place (``Simulator.adopt``), so a row whose batched step fails is retried alone
by its simulator (``Simulator.step``'s step halving). A row that cannot be recovered is failed:
it keeps its last good state and its error, and the others go on. Each row has its own
top-drive speed setpoint (``set_setpoints``); batches run at a constant WOB setpoint.
"""

from __future__ import annotations

import numpy as np

from drillstring_ros.dynamics.batch.record import (
    FLAGS,
    SIGNALS,
    RecordedNode,
    record_signals,
    run_batch_samples,
)
from drillstring_ros.dynamics.batch.steps import run_batch_steps
from drillstring_ros.dynamics.simulator import Simulator, SolverError
from drillstring_ros.dynamics.step import state as slot
from drillstring_ros.dynamics.step.records import StepState


class Batch:
    """Simulators of one configuration and one reduced model stepped together; ``errors[r]``
    is the SolverError message of a failed row (None while it runs), ``failed_at[r]`` its time
    (s)."""

    def __init__(self, sims: list[Simulator]) -> None:
        if not sims:
            raise ValueError('a batch needs at least one simulator')
        if any(s.reduced is not sims[0].reduced for s in sims):
            raise ValueError('the simulators of a batch share one reduced model (reduced=)')
        rig = sims[0].config
        if rig.hoisting.model != 'hook_load' or rig.formation.layers:
            raise ValueError(
                'a batch runs hoisting.model hook_load without formation.layers: run a '
                'travelling block or formation layers one Simulator at a time'
            )
        self.sims = list(sims)
        self.reduced = sims[0].reduced
        rows = len(sims)
        first = sims[0]
        self.rows = StepState(*(np.empty((rows, *x.shape), dtype=x.dtype) for x in first.state))
        self.counters = np.empty((rows, *first.counters.shape), dtype=first.counters.dtype)
        self.failed = np.zeros(rows, dtype=bool)
        self.errors: list[str | None] = [None] * rows
        self.failed_at = np.full(rows, np.nan)
        self._germs: np.ndarray | None = None  # (R, 3), taken at the first advance
        for r in range(rows):
            self._bind(r)

    def _bind(self, r: int) -> None:
        """Copy simulator r's state into row r and make the simulator step that row."""
        self.sims[r].adopt(StepState(*(x[r] for x in self.rows)), self.counters[r])

    def reset(self, germs: list[tuple[int, int, float]]) -> None:
        """Row r back to the initial state of (seed, realization, delta) ``germs[r]``; rows
        beyond len(germs) are failed (idle)."""
        self.failed[:] = True
        self._germs = None
        self.errors = [None] * len(self.sims)
        self.failed_at[:] = np.nan
        for r, germ in enumerate(germs):
            self.reset_row(r, germ)

    def reset_row(self, r: int, germ: tuple[int, int, float]) -> None:
        """Row r back to the initial state of (seed, realization, delta) ``germ``, running;
        the other rows keep their state."""
        seed, realization, delta = germ
        self.sims[r].reset(seed=seed, realization=realization, delta=delta)
        self._bind(r)
        self.failed[r] = False
        self.errors[r] = None
        self.failed_at[r] = np.nan
        self._germs = None  # its germ changed

    def set_setpoints(self, speeds: np.ndarray) -> None:
        """Top-drive speed setpoint of each row, rad/s (R,): ``Simulator.set_setpoint``'s
        checks, a ValueError naming the first bad row and no setpoint changed."""
        speeds = np.asarray(speeds, dtype=float)
        if speeds.shape != (len(self.sims),):
            raise ValueError(f'setpoints: expected shape ({len(self.sims)},), got {speeds.shape}')
        before = self.rows.slots[:, slot.SETPOINT].copy()
        for r, speed in enumerate(speeds.tolist()):
            try:
                self.sims[r].set_setpoint(speed)
            except ValueError as exc:
                self.rows.slots[:, slot.SETPOINT] = before
                raise ValueError(f'row {r}: {exc}') from None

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
        """The arguments of ``run_batch_steps`` after n_steps: dt, the step's record of the
        reduced model, the law and the rows' germs, the rows, their counters and failed flags."""
        if self._germs is None:
            self._germs = self.germs
        sim = self.sims[0]
        model = sim.step_model(sim.dt)
        return (sim.dt, model, sim.law.params, self._germs, self.rows, self.counters, self.failed)

    def _check_constant_wob(self) -> None:
        """ValueError unless every running row is at its WOB setpoint (batches step at a
        constant WOB: the stiffness of the static state is the first simulator's)."""
        st = self.rows.slots
        running = ~self.failed
        if np.any(st[running, slot.STATIC_WOB] != st[running, slot.WOB_SETPOINT]):
            raise ValueError('a batch steps at a constant WOB setpoint')

    def _recover_since(self, before: np.ndarray) -> None:
        """Recover (``_recover``) each row failed now that was not in ``before`` (flags)."""
        for r in np.flatnonzero(self.failed & ~before):
            self._recover(r)

    def _recover(self, r: int) -> None:
        """Retry row r's failed step on its own simulator; fail the row if that fails too."""
        sim = self.sims[r]
        try:
            sim.step(sim.time + sim.dt, lateral=False)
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
        (``record.run_batch_samples``); a failed row's record repeats its last good
        state."""
        self._check_constant_wob()
        out = np.empty((len(SIGNALS), len(self.sims), n_samples))
        forces = self.reduced.forces
        recorded = RecordedNode(
            np.array([s.hole0 for s in self.sims]),
            np.ascontiguousarray(forces.node_v[node]),
            np.ascontiguousarray(forces.node_w[node]),
        )
        bit_modes = self.reduced.bit_modes
        k = 0
        while k < n_samples:
            if k:
                before = self.failed.copy()
                args = (*self._step_args(), out, recorded)
                k, done = run_batch_samples(k, sample_steps, *args)
                if k == n_samples:
                    break
                self._recover_since(before)  # the rows that failed in sample k's steps
                self.advance(sample_steps - done)
            record_signals(out, k, self.rows, bit_modes, recorded)
            k += 1
        return {
            name: values.astype(bool) if name in FLAGS else values
            for name, values in zip(SIGNALS, out, strict=True)
        }
