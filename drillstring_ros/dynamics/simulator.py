"""The stepping object used by the node, the CLI and the Monte Carlo runner (no ROS here)."""

from __future__ import annotations

import dataclasses
import math
import time as _time

import numpy as np

from drillstring_ros.config import Config, ConfigError
from drillstring_ros.dynamics.bit.germ import check_delta, germ_for
from drillstring_ros.dynamics.reduced import ReducedModel
from drillstring_ros.dynamics.reports import SolverError, SolverStats, record_sample
from drillstring_ros.dynamics.rig.commands import RigCommands
from drillstring_ros.dynamics.rig.formation import LayerLaws
from drillstring_ros.dynamics.rig.hoisting import line_force
from drillstring_ros.dynamics.step import state as slot
from drillstring_ros.dynamics.step.dispatch import Specialized
from drillstring_ros.dynamics.step.initial_state import initial_state
from drillstring_ros.dynamics.step.newmark import run_steps
from drillstring_ros.dynamics.step.periods import (
    N_RECORD,
    PeriodRecords,
    lateral_profile,
    record_state,
    run_periods,
)
from drillstring_ros.dynamics.step.records import StepModel, StepState, step_workspace
from drillstring_ros.model.modal import ModalBasis
from drillstring_ros.stream import Sample, wob_refusal

MAX_HALVINGS = 4
_NO_PROFILE = np.empty(0)
_NO_PROFILE.flags.writeable = False


class Simulator(RigCommands):
    """Reduced nonlinear drill-string model advanced in fixed steps of ``integrator.dt``: one
    realization (``germ``, ``law``) and its state on a ``ReducedModel`` (``reduced``, built from
    ``config`` on ``basis`` when not given; realizations of one configuration may share it)."""

    def __init__(
        self,
        config: Config,
        seed: int | None = None,
        realization: int = 0,
        basis: ModalBasis | None = None,
        reduced: ReducedModel | None = None,
    ) -> None:
        self.reduced = ReducedModel(config, basis) if reduced is None else reduced
        self.basis = self.reduced.basis
        self.forces = self.reduced.forces
        self.gap = self.forces.gap
        self.node_positions = self.reduced.node_positions
        self.buckling_wob = self.reduced.buckling_wob
        if reason := wob_refusal(
            config.operation.initial_wob, config.operation.max_wob, self.buckling_wob
        ):
            raise ConfigError(f'operation.initial_wob: {reason}')
        self._work = step_workspace(self.basis.phi.shape[1], self.forces.tables)
        self._run_steps = Specialized(run_steps)
        self._run_periods = Specialized(run_periods)
        op = config.operation
        self.dt = config.integrator.dt
        self.max_top_speed = op.max_top_speed
        self._operation = config.operation
        self.hoisting = config.hoisting
        self._block = config.hoisting.model == 'block'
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
        self._layers = LayerLaws(self.config, self.germ)
        self.law = self._layers.laws[0]

    def _initial_state(self) -> None:
        """The paper's initial state (``step.initial_state``), counters at zero."""
        op = self.config.operation
        clearance = op.off_bottom_clearance if op.start == 'off_bottom' else 0.0
        length = self.config.geometry.length  # the bit's measured depth at the start
        self._enter_layer(self._layers.index_at(length + clearance))
        self.state, self.hole0 = initial_state(self.config, self.reduced, self.law)
        # measured depth = axial displacement + the string's length less the bit's start
        self._depth_offset = length - float(self.state.slots[slot.BIT_U])
        self.counters = slot.new_counters()
        self._stiffness_wob = float(self.state.slots[slot.STATIC_WOB])
        self._retype()
        self._wall = 0.0

    def adopt(self, state: StepState, counters: np.ndarray) -> None:
        """Step ``state`` and ``counters`` in place from now on (a batch's row: views of its
        arrays), after copying the current state and counters into them."""
        for mine, theirs in zip(self.state, state, strict=True):
            theirs[...] = mine
        counters[...] = self.counters
        self.state, self.counters = state, counters
        self._retype()

    def _retype(self) -> None:
        """New records: the kernels' specializations are taken afresh at their next call."""
        self._run_steps.retype()
        self._run_periods.retype()

    def step_model(self, dt: float) -> StepModel:
        """The step's record of the reduced model at dt (s) and the current static WOB."""
        return self.reduced.step_model(dt, self._stiffness_wob)

    @property
    def time(self) -> float:
        """Simulation time, s."""
        return float(self.state.slots[slot.TIME])

    @property
    def stats(self) -> SolverStats:
        """Integrator counters since the last reset."""
        return SolverStats.of(self.counters, self._wall)

    def reset(
        self,
        seed: int | None = None,
        realization: int | None = None,
        delta: float | None = None,
    ) -> Sample:
        """Back to the initial state, with the germ of the new ``seed``, ``realization`` or
        dispersion ``delta`` when given (0 <= delta < sqrt(3/7), ValueError otherwise).

        Only the 2x2 germ and the bit law change: the reduced model (FE model, modal basis,
        step operators) is kept. The result is the sample of a Simulator built afresh on it.
        """
        if (seed, realization, delta) != (None, None, None):
            self.redraw_germ(
                self.seed if seed is None else seed,
                self.realization if realization is None else realization,
                self.config.uncertainty.delta if delta is None else delta,
            )
        self._initial_state()
        return self.sample()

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
        st = self.state.slots
        while n_steps > 0:
            chunk = n_steps
            if st[slot.STATIC_WOB] != st[slot.WOB_SETPOINT]:
                per_step = self._operation.wob_rate * self.dt
                chunk = min(n_steps, max(1, int(self._operation.wob_stiffness_step / per_step)))
            chunk = self._layer_steps(chunk, self.dt)
            self._run(chunk, self.dt, 0)
            self._update_layer()
            n_steps -= chunk
            self._stiffness_wob = float(st[slot.STATIC_WOB])

    def _run(self, n: int, dt: float, depth: int) -> None:
        remaining = n
        law, germ = self.law.params, self.law.germ
        while remaining:
            model = self.step_model(dt)
            args = (model, law, germ, self.state, self.counters, self._work)
            done = self._run_steps(remaining, dt, *args)
            remaining -= done
            if remaining:
                if depth >= MAX_HALVINGS:
                    raise SolverError(
                        f'step at t = {self.time:.6f} s did not converge with dt = {dt:.3g} s '
                        f'after {MAX_HALVINGS} halvings'
                    )
                self.counters[slot.HALVINGS] += 1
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
        st = self.state.slots
        if st[slot.STATIC_WOB] != st[slot.WOB_SETPOINT]:
            n = 1
        n = self._layer_steps(n, self.dt * period_steps)
        start = _time.perf_counter()
        flags = np.zeros(n, dtype=np.bool_) if lateral is None else np.array(lateral[:n], bool)
        rows = self.reduced.profile_rows
        out = PeriodRecords(
            np.empty((n, N_RECORD)),
            np.empty((n, self.state.touching.size), dtype=np.bool_),
            flags,
            np.empty((n, 1, rows.shape[1])),
            rows,
        )
        done, partial = 0, 0
        error = None
        try:
            if n > 1:
                law = self.law
                args = (self.state, self.counters, self._work, out)
                model = self.step_model(self.dt)
                done, partial = self._run_periods(
                    n, period_steps, self.dt, model, law.params, law.germ, *args
                )
            if done < n:
                self._advance(period_steps - partial)
        except SolverError as exc:
            error = exc
        finally:
            self._wall += _time.perf_counter() - start
        layer = self.layer
        self._update_layer()
        samples = [
            self._sample(row, out.touched[p], *_profile(out.profiles[p, 0], flags[p]), layer)
            for p, row in enumerate(out.record[:done].tolist())
        ]
        if done < n and error is None:
            samples.append(self.sample(bool(flags[done])))
        return samples, error

    def sample(self, lateral: bool = True) -> Sample:
        """The current state as a published sample; without ``lateral``, its lateral_y,
        lateral_z and radial profiles are empty (not computed), the contact flags are kept."""
        rows = self.reduced.profile_rows
        yz = np.empty((1, rows.shape[1]))
        if lateral:
            lateral_profile(self.state.q, rows, yz)
        row = np.zeros(N_RECORD)
        record_state(row, self.state, self.counters, self.reduced.bit_modes)
        touching = self.state.touching.copy()
        return self._sample(row.tolist(), touching, *_profile(yz[0], lateral))

    def _sample(self, row: list, contact: np.ndarray, y, z, radial, layer=None) -> Sample:
        """The sample of a record row (``periods.N_RECORD`` values) and its contact flags, in
        formation ``layer`` (None: the current one)."""
        hook_load = self.reduced.hook_load(row[slot.STATIC_WOB]) + line_force(row)  # 0: hook_load
        depths = (self.hole0, self._depth_offset)
        layer = self.layer if layer is None else layer
        return record_sample(row, contact, y, z, radial, depths, hook_load, layer)


def _profile(yz: np.ndarray, on: bool) -> tuple:
    """(lateral_y, lateral_z, radial) from ``yz`` (periods.lateral_profile), empty if not on."""
    if not on:
        return _NO_PROFILE, _NO_PROFILE, _NO_PROFILE
    half = yz.size // 2
    y, z = yz[:half].copy(), yz[half:].copy()
    return y, z, np.hypot(y, z)
