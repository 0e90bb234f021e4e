"""The stepping object used by the node, the CLI and the Monte Carlo runner (no ROS here)."""

from __future__ import annotations

import dataclasses
import math
import time as _time

import numpy as np

from drillstring_ros.config import Config
from drillstring_ros.dynamics.bit import law
from drillstring_ros.dynamics.bit.germ import check_delta, germ_for
from drillstring_ros.dynamics.forces.nonlinear import NonlinearForces
from drillstring_ros.dynamics.forces.projection import nodal_fields
from drillstring_ros.dynamics.reports import SolverError, SolverStats, record_sample
from drillstring_ros.dynamics.rig.drawworks import checked_wob_setpoint, helical_buckling_load
from drillstring_ros.dynamics.rig.top_drive import drive_params, drive_state
from drillstring_ros.dynamics.step import state as slot
from drillstring_ros.dynamics.step.initial_state import lateral_coordinates, static_twist
from drillstring_ros.dynamics.step.newmark import (
    AXIAL,
    StepOperators,
    bordered_solve,
    family_blocks,
    run_steps,
    step_operators,
)
from drillstring_ros.dynamics.step.periods import (
    N_RECORD,
    lateral_profile,
    record_state,
    run_periods,
)
from drillstring_ros.dynamics.step.stages import step_workspace
from drillstring_ros.model.assembly import unit_geometric_stiffness
from drillstring_ros.model.dofs import TX, U, dof, field
from drillstring_ros.model.modal import modal_analysis
from drillstring_ros.stream import Sample

MAX_HALVINGS = 4
_NO_PROFILE = np.empty(0)
_NO_PROFILE.flags.writeable = False
_NO_DRIVE = np.empty(0)  # the kinematic drive has no state of its own


class Simulator:
    """Reduced nonlinear drill-string model advanced in fixed steps of ``integrator.dt``."""

    def __init__(
        self, config: Config, seed: int | None = None, realization: int = 0, basis=None
    ) -> None:
        self.basis = modal_analysis(config) if basis is None else basis
        model = self.basis.model
        phi = self.basis.phi
        bit = len(model.x) - 1
        self.node_positions = np.asarray(model.x, dtype=float)
        self._hook_load0 = float(model.hook_load)
        self.forces = NonlinearForces(config, self.basis)
        self.gap = self.forces.gap
        # Modes at the bit's axial and rotation DOFs (n, 2), and at the top rotation (n,).
        self._bit_modes = np.ascontiguousarray(phi[[dof(bit, U), dof(bit, TX)]].T)
        self._work = step_workspace(self._bit_modes, tuple(self.forces.fam))
        self._profile_rows = np.ascontiguousarray(
            np.vstack((self.forces.node_v, self.forces.node_w)).T
        )
        self._top_modes = np.ascontiguousarray(phi[dof(0, TX)])
        self._M = model.M
        b = self.basis
        self._Mr = np.ascontiguousarray(b.Mr)
        self._Cr = np.ascontiguousarray(b.Cr)
        fam = self.forces.fam
        self._idx = (fam.axial, fam.torsional, fam.lateral_y, fam.lateral_z)
        self._Mr_b = family_blocks(self._Mr, self._idx)
        self._Cr_b = family_blocks(self._Cr, self._idx)
        self._Kr0 = np.ascontiguousarray(b.Kr)
        self._Cr0 = self._Cr
        self._Kr = self._Kr0
        # Reduced geometric stiffness of a unit tension: a WOB change dW shifts N_eff by -dW.
        self._Kg1 = phi.T @ unit_geometric_stiffness(model) @ phi
        op = config.operation
        self.dt = config.integrator.dt
        self.max_top_speed = op.max_top_speed
        self.max_top_accel = op.max_top_accel
        self.buckling_wob = helical_buckling_load(model)
        self._ops: dict[float, StepOperators] = {}
        self._operation = config.operation
        self._stiffness_wob = op.initial_wob
        self.config = config
        seed = config.uncertainty.seed if seed is None else seed
        self.redraw_germ(seed, realization, config.uncertainty.delta)
        self._initial_state()

    def redraw_germ(self, seed: int, realization: int, delta: float) -> None:
        """The germ of (``seed``, ``realization``, ``delta``) and the bit law it gives, the state
        kept: a fork of the run (ValueError unless 0 <= delta < sqrt(3/7))."""
        if delta != self.config.uncertainty.delta:
            u = dataclasses.replace(self.config.uncertainty, delta=check_delta(delta))
            self.config = dataclasses.replace(self.config, uncertainty=u)
        self.seed, self.realization = int(seed), int(realization)
        self.germ = np.eye(2) if delta == 0.0 else germ_for(delta, self.seed, self.realization)
        self.law = law.BitLaw.from_config(self.config.bit_rock, self.germ)

    def _set_stiffness(self, wob: float) -> None:
        """Reduced stiffness and damping of the static state at ``wob`` (N): the tension is
        that of the initial state shifted by the WOB change, on the initial modal basis."""
        if wob == self._stiffness_wob:
            return
        change = wob - self.config.operation.initial_wob
        if change == 0.0:
            self._Kr, self._Cr = self._Kr0, self._Cr0
        else:
            self._Kr = np.ascontiguousarray(self._Kr0 - change * self._Kg1)
            damping = self.config.damping.beta * change * self._Kg1
            self._Cr = np.ascontiguousarray(self._Cr0 - damping)
        self._Cr_b = family_blocks(self._Cr, self._idx)
        self._stiffness_wob = wob
        self._ops = {}

    def _operators(self, dt: float) -> StepOperators:
        ops = self._ops.get(dt)
        if ops is None:
            ig = self.config.integrator
            ops = step_operators(
                self._Mr,
                self._Cr,
                self._Kr,
                self._bit_modes,
                self._top_modes,
                dt,
                ig.newmark_beta,
                ig.newmark_gamma,
                self._idx,
            )
            self._ops[dt] = ops
        return ops

    def _initial_state(self) -> None:
        """Paper's initial state: uniform axial speed (initial ROP) and rotation, bent string
        (initial_state.py)."""
        op = self.config.operation
        self._set_stiffness(op.initial_wob)
        basis = self.basis
        phi = basis.phi
        p = self.law.params
        omega0 = op.top_speed
        rop0 = law.consistent_rop(self.law, op.initial_wob, omega0)
        vel = np.zeros(phi.shape[0])
        vel[field(U)] = rop0
        vel[field(TX)] = omega0
        v = np.linalg.solve(self._Mr, phi.T @ (self._M @ vel))  # M-projection on the basis
        q = lateral_coordinates(self.config, basis, self.gap)
        on_rock = self.config.physics.bit_rock
        wob_m0 = law.mean_wob(rop0, omega0, p) if omega0 != 0.0 else op.initial_wob
        tob0 = 0.0
        if on_rock:
            _, tob_r = law.random_forces(wob_m0, rop0, omega0, p, self.law.germ)
            tob0 = float(tob_r)
        if op.initial_twist:
            q += static_twist(self.basis, self._Kr, self._Cr @ v, self._bit_modes, tob0)
        f, touching = self.forces.evaluate(q, v, np.zeros_like(q))
        # Bit force at t = 0: on bottom the law balances the static reaction (F_u = 0); with
        # the bit-rock law off, only the static compensation f_c acts (as in every step).
        f_u = 0.0 if on_rock else op.initial_wob
        rhs = f + self._bit_modes @ np.array([f_u, -tob0]) - self._Cr @ v - self._Kr @ q
        acc, mu = bordered_solve(self._Mr, self._top_modes, rhs)
        self._q, self._v, self._a = q, v, np.ascontiguousarray(acc)
        self._fields = nodal_fields(self._q, self._v, self._a, tuple(self.forces.fam))
        self._touching = touching
        hole = float((self._bit_modes.T @ q)[AXIAL])
        self._hole0 = hole
        st = slot.new_state()
        st[slot.TOP_ANGLE] = float(self._top_modes @ q)
        st[slot.TOP_SPEED] = st[slot.SETPOINT] = omega0
        if on_rock:
            st[slot.BIT_CONTACT] = law.DRILLING
            st[slot.HOLE] = hole
        else:
            st[slot.HOLE] = math.inf  # off bottom for ever: the bit never reaches the rock
        st[slot.BIT_SPEED_GUESS] = omega0
        st[slot.MEAN_WOB_GUESS] = wob_m0
        st[slot.WOB] = st[slot.LAST_RAW_WOB] = op.initial_wob
        st[slot.TOB] = tob0
        # M a + b mu = rhs: the top torque is -mu
        st[slot.TOP_TORQUE] = st[slot.LAST_MULTIPLIER] = -mu
        st[slot.STATIC_WOB] = st[slot.WOB_SETPOINT] = op.initial_wob
        self._st = st
        pi = self.config.top_drive.model == 'pi'
        self._drive = drive_state(omega0, -mu) if pi else _NO_DRIVE
        self._drive_params = drive_params(self.config.top_drive) if pi else _NO_DRIVE
        self._counters = slot.new_counters()
        self._wall = 0.0

    @property
    def time(self) -> float:
        """Simulation time, s."""
        return float(self._st[slot.TIME])

    @property
    def stats(self) -> SolverStats:
        """Integrator counters since the last reset."""
        return SolverStats.of(self._counters, self._wall)

    def reset(
        self,
        seed: int | None = None,
        realization: int | None = None,
        delta: float | None = None,
    ) -> Sample:
        """Back to the initial state, with the germ of the new ``seed``, ``realization`` or
        dispersion ``delta`` when given (0 <= delta < sqrt(3/7), ValueError otherwise).

        Only the 2x2 germ and the bit law change: the FE model, the modal basis and the step
        operators are kept. The result is the sample of a Simulator built afresh with them.
        """
        if (seed, realization, delta) != (None, None, None):
            self.redraw_germ(
                self.seed if seed is None else seed,
                self.realization if realization is None else realization,
                self.config.uncertainty.delta if delta is None else delta,
            )
        self._initial_state()
        return self.sample()

    def set_setpoint(self, speed: float) -> None:
        """Top-drive speed setpoint (rad/s); ValueError if not finite or above the limit."""
        speed = float(speed)
        if not math.isfinite(speed):
            raise ValueError(f'top-drive setpoint must be finite, got {speed}')
        if abs(speed) > self.max_top_speed:
            raise ValueError(
                f'top-drive setpoint {speed} rad/s exceeds max_top_speed {self.max_top_speed}'
            )
        self._st[slot.SETPOINT] = speed

    def set_wob_setpoint(self, wob: float) -> None:
        """WOB setpoint (N): the hook load then follows buoyed weight - drag - ``wob`` at the
        drawworks rate limit. ValueError if not finite, negative, above ``operation.max_wob``
        or at or above the helical buckling load of the bottom section (``buckling_wob``)."""
        wob = checked_wob_setpoint(wob, self._operation.max_wob, self.buckling_wob)
        self._st[slot.WOB_SETPOINT] = wob

    @property
    def wob_setpoint(self) -> float:
        """WOB setpoint, N."""
        return float(self._st[slot.WOB_SETPOINT])

    @property
    def hook_load(self) -> float:
        """Hook load of the current static state, N: buoyed weight - drag - static WOB."""
        return self._hook_load_at(float(self._st[slot.STATIC_WOB]))

    def _hook_load_at(self, static_wob: float) -> float:
        """Hook load (N) of the static state at ``static_wob`` (N)."""
        return self._hook_load0 - (static_wob - self.config.operation.initial_wob)

    def step(
        self, until_time: float, top_speed_setpoint: float | None = None, lateral: bool = True
    ) -> Sample:
        """Advance on the dt grid to the grid time nearest ``until_time`` (s); return the sample
        (with its lateral profile when ``lateral``, see ``sample``).

        Raises SolverError (state left at the last good step) if a step cannot converge even
        after MAX_HALVINGS halvings.
        """
        if not math.isfinite(until_time):
            raise ValueError(f'until_time must be finite, got {until_time}')
        if top_speed_setpoint is not None:
            self.set_setpoint(top_speed_setpoint)
        start = _time.perf_counter()
        try:
            self._advance(int(round((until_time - self.time) / self.dt)))
        finally:
            self._wall += _time.perf_counter() - start
        return self.sample(lateral)

    def _advance(self, n_steps: int) -> None:
        """Take ``n_steps`` steps of dt. While the static WOB ramps, in chunks over which it
        changes by at most ``operation.wob_stiffness_step``, the stiffness rebuilt after each."""
        st = self._st
        while n_steps > 0:
            chunk = n_steps
            if st[slot.STATIC_WOB] != st[slot.WOB_SETPOINT]:
                per_step = self._operation.wob_rate * self.dt
                chunk = min(n_steps, max(1, int(self._operation.wob_stiffness_step / per_step)))
            self._run(chunk, self.dt, 0)
            n_steps -= chunk
            if st[slot.STATIC_WOB] != self._stiffness_wob:
                self._set_stiffness(float(st[slot.STATIC_WOB]))

    def _kernel_args(self, dt: float) -> tuple:
        """The arguments of ``run_steps`` after (n_steps, dt)."""
        ig = self.config.integrator
        return (
            self._q,
            self._v,
            self._a,
            self._fields,
            self._st,
            self._counters,
            self._touching,
            self._Mr_b,
            self._Cr_b,
            self._idx,
            self._bit_modes,
            self._top_modes,
            *self._operators(dt).args(),
            self.max_top_accel,
            self._drive,
            self._drive_params,
            self._operation.wob_rate,
            self.law.params,
            self.law.germ,
            ig.tolerance,
            ig.max_iterations,
            self.forces.args(),
            self._work,
        )

    def _run(self, n: int, dt: float, depth: int) -> None:
        remaining = n
        while remaining:
            done = run_steps(remaining, dt, *self._kernel_args(dt))
            remaining -= done
            if remaining:
                if depth >= MAX_HALVINGS:
                    raise SolverError(
                        f'step at t = {self.time:.6f} s did not converge with dt = {dt:.3g} s '
                        f'after {MAX_HALVINGS} halvings'
                    )
                self._counters[slot.HALVINGS] += 1
                self._run(2, 0.5 * dt, depth + 1)
                remaining -= 1

    def periods(
        self, n: int, period_steps: int, lateral: list[bool] | None = None
    ) -> tuple[list[Sample], SolverError | None]:
        """Advance up to ``n`` control periods of ``period_steps`` steps of dt in one compiled
        call; return the sample of each period advanced, with its lateral profile when its flag
        in ``lateral`` is set (n flags; None: none), and the SolverError that stopped the run
        (None). The samples and the state are those of as many ``step`` calls; while the static
        WOB ramps, one period is advanced by ``step``'s path."""
        st = self._st
        if st[slot.STATIC_WOB] != st[slot.WOB_SETPOINT]:
            n = 1
        start = _time.perf_counter()
        flags = np.zeros(n, dtype=np.bool_) if lateral is None else np.array(lateral[:n], bool)
        record = np.empty((n, N_RECORD))
        touched = np.empty((n, self._touching.size), dtype=np.bool_)
        profiles = np.empty((n, 1, self._profile_rows.shape[1]))
        done, partial = 0, 0
        error = None
        try:
            if n > 1:
                step_args = (self.dt, *self._kernel_args(self.dt))
                args = (record, touched, self._touching, self._record_args(), step_args, flags)
                profile_args = (profiles, self._q, self._profile_rows)
                done, partial = run_periods(n, period_steps, *args, profile_args)
            if done < n:
                self._advance(period_steps - partial)
        except SolverError as exc:
            error = exc
        finally:
            self._wall += _time.perf_counter() - start
        samples = [
            self._sample(row, touched[p], *_profile(profiles[p, 0], flags[p]))
            for p, row in enumerate(record[:done].tolist())
        ]
        if done < n and error is None:
            samples.append(self.sample(bool(flags[done])))
        return samples, error

    def sample(self, lateral: bool = True) -> Sample:
        """The current state as a published sample; without ``lateral``, its lateral_y,
        lateral_z and radial profiles are empty (not computed), the contact flags are kept."""
        yz = np.empty((1, self._profile_rows.shape[1]))
        if lateral:
            lateral_profile(self._q, self._profile_rows, yz)
        row = np.zeros(N_RECORD)
        record_state(row, *self._record_args())
        return self._sample(row.tolist(), self._touching.copy(), *_profile(yz[0], lateral))

    def _record_args(self) -> tuple:
        """The arguments of ``periods.record_state`` after the row."""
        return (self._st, self._counters, self._bit_modes, self._v, self._drive)

    def _sample(self, row: list, contact: np.ndarray, y, z, radial) -> Sample:
        """The sample of a record row (``periods.N_RECORD`` values) and its contact flags."""
        hook_load = self._hook_load_at(row[slot.STATIC_WOB])
        return record_sample(row, contact, y, z, radial, self._hole0, hook_load)


def _profile(yz: np.ndarray, on: bool) -> tuple:
    """(lateral_y, lateral_z, radial) from ``yz`` (periods.lateral_profile), empty if not on."""
    if not on:
        return _NO_PROFILE, _NO_PROFILE, _NO_PROFILE
    half = yz.size // 2
    y, z = yz[:half].copy(), yz[half:].copy()
    return y, z, np.hypot(y, z)
