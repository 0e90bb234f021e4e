"""The stepping object used by the node, the CLI and the Monte Carlo runner (no ROS here)."""

from __future__ import annotations

import dataclasses
import math
import time as _time
from dataclasses import dataclass

import numpy as np

from drillstring_ros.bitrock import BitLaw, forward_rop, mean_tob
from drillstring_ros.config import Config
from drillstring_ros.forces import TX, U, NonlinearForces
from drillstring_ros.integrator import BitState, Newmark
from drillstring_ros.modal import modal_analysis
from drillstring_ros.sample import Sample

MAX_HALVINGS = 4


class SolverError(RuntimeError):
    """A step did not converge even with step halving; the simulator kept its last good state."""


@dataclass
class SolverStats:
    """Counters of the integrator since the last reset."""

    steps: int = 0
    iterations: int = 0
    last_iterations: int = 0
    max_iterations: int = 0
    halvings: int = 0
    wall_time: float = 0.0  # s spent in step()

    @property
    def mean_iterations(self) -> float:
        """Mean fixed-point iterations per step."""
        return self.iterations / self.steps if self.steps else 0.0


@dataclass
class _State:
    time: float
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    theta_top: float
    top_speed: float
    setpoint: float
    bit: BitState
    wob: float
    tob: float
    top_torque: float
    contact: np.ndarray
    iterations: int


class Simulator:
    """Reduced nonlinear drill-string model advanced in fixed steps of ``integrator.dt``."""

    def __init__(self, config: Config, seed: int | None = None, realization: int = 0,
                 basis=None) -> None:
        self.config = config
        self.seed = config.uncertainty.seed if seed is None else int(seed)
        self.realization = int(realization)
        self.basis = modal_analysis(config) if basis is None else basis
        model = self.basis.model
        phi = self.basis.phi
        n_nodes = len(model.x)
        bit = n_nodes - 1
        self.node_positions = np.asarray(model.x, dtype=float)
        self.hook_load = float(model.hook_load)
        self.forces = NonlinearForces(config, self.basis)
        self.gap = np.asarray(self.forces.gap, dtype=float)
        self._B = np.ascontiguousarray(phi[[6 * bit + U, 6 * bit + TX]].T)
        self._b = np.ascontiguousarray(phi[TX])
        self._M = model.M
        op = config.operation
        self.dt = config.integrator.dt
        self.max_top_speed = op.max_top_speed
        self.max_top_accel = op.max_top_accel
        self.germ = self._draw_germ(self.seed)
        self._newmark = self._make_newmark()
        self.stats = SolverStats()
        self._state = self._initial_state()

    def _draw_germ(self, seed: int) -> np.ndarray:
        delta = self.config.uncertainty.delta
        if delta == 0.0:
            return np.eye(2)
        from drillstring_ros.germ import germ_for

        return germ_for(delta, seed, self.realization)

    def _make_newmark(self) -> Newmark:
        cfg = self.config
        ig = cfg.integrator
        b = self.basis
        return Newmark(
            b.Mr, b.Cr, b.Kr, self._B, self._b, self.forces,
            BitLaw.from_config(cfg.bit_rock, self.germ), cfg.operation.initial_wob,
            ig.newmark_beta, ig.newmark_gamma, ig.tolerance, ig.max_iterations,
        )

    def _initial_state(self) -> _State:
        """The paper's initial state: uniform axial speed (initial ROP) and rotation, bent column."""
        cfg = self.config
        op = cfg.operation
        basis = self.basis
        phi = basis.phi
        law = self._newmark.law
        omega0 = op.top_speed
        rop0 = float(forward_rop(op.initial_wob, omega0, law.params))
        n_dof = phi.shape[0]
        vel = np.zeros(n_dof)
        vel[U::6] = rop0
        vel[TX::6] = omega0
        v = phi.T @ (self._M @ vel)
        q = np.zeros(phi.shape[1])
        lateral_y = np.flatnonzero((basis.family == 'lateral') & (basis.plane == 'y'))
        if len(lateral_y) and op.initial_lateral_deflection > 0.0:
            k = lateral_y[np.argmin(basis.omega[lateral_y])]
            shape = phi[1::6, k]
            q[k] = op.initial_lateral_deflection / np.max(np.abs(shape))
        tob0 = float(mean_tob(rop0, omega0, law.params))
        f, contact = self._newmark.nonlinear(q, v, np.zeros_like(q))
        rhs = f + self._B @ np.array([0.0, -tob0]) - basis.Cr @ v - basis.Kr @ q
        n = len(q)
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n] = basis.Mr
        aug[:n, n] = self._b
        aug[n, :n] = self._b
        sol = np.linalg.solve(aug, np.append(rhs, 0.0))
        bq = self._B.T @ q
        bit = BitState(on_bottom=True, hole=float(bq[0]), w=omega0, wob_m=op.initial_wob)
        self._hole0 = float(bq[0])
        return _State(0.0, q, v, sol[:n], float(self._b @ q), omega0, omega0, bit,
                      op.initial_wob, tob0, float(sol[n]), contact, 0)

    @property
    def time(self) -> float:
        """Simulation time, s."""
        return self._state.time

    def reset(self, seed: int | None = None) -> Sample:
        """Back to the initial state; a new germ is drawn from ``seed`` when delta > 0."""
        if seed is not None:
            self.seed = int(seed)
            new = self._draw_germ(self.seed)
            if not np.array_equal(new, self.germ):
                self.germ = new
                self._newmark = self._make_newmark()
        self.stats = SolverStats()
        self._state = self._initial_state()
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
        self._state.setpoint = speed

    def step(self, until_time: float, top_speed_setpoint: float | None = None) -> Sample:
        """Advance on the dt grid to the grid time nearest ``until_time`` (s); return the sample."""
        if not math.isfinite(until_time):
            raise ValueError(f'until_time must be finite, got {until_time}')
        if top_speed_setpoint is not None:
            self.set_setpoint(top_speed_setpoint)
        start = _time.perf_counter()
        try:
            n_steps = int(round((until_time - self._state.time) / self.dt))
            for _ in range(max(n_steps, 0)):
                self._state = self._advance(self._state, self.dt, 0)
        finally:
            self.stats.wall_time += _time.perf_counter() - start
        return self.sample()

    def _advance(self, st: _State, dt: float, depth: int) -> _State:
        """One step of size dt, halved recursively on failure; returns the new state."""
        amax = self.max_top_accel * dt
        speed = st.top_speed + min(max(st.setpoint - st.top_speed, -amax), amax)
        theta = st.theta_top + 0.5 * dt * (st.top_speed + speed)
        bit = dataclasses.replace(st.bit)
        res = self._newmark.step(st.q, st.v, st.a, theta, bit, dt)
        if res.converged and np.all(np.isfinite(res.q)):
            self.stats.steps += 1
            self.stats.iterations += res.iterations
            self.stats.last_iterations = res.iterations
            self.stats.max_iterations = max(self.stats.max_iterations, res.iterations)
            return _State(st.time + dt, res.q, res.v, res.a, theta, speed, st.setpoint, bit,
                          res.wob, res.tob, res.top_torque, res.contact, res.iterations)
        if depth >= MAX_HALVINGS:
            raise SolverError(
                f'step at t = {st.time:.6f} s did not converge with dt = {dt:.3g} s '
                f'after {MAX_HALVINGS} halvings'
            )
        self.stats.halvings += 1
        half = self._advance(st, 0.5 * dt, depth + 1)
        return self._advance(half, 0.5 * dt, depth + 1)

    def sample(self) -> Sample:
        """The current state as a published sample."""
        st = self._state
        f = self.forces
        y = f.node_v @ st.q
        z = f.node_w @ st.q
        bv = self._B.T @ st.v
        return Sample(
            time=st.time,
            bit_speed=float(bv[1]),
            rop=float(bv[0]),
            wob=float(st.wob),
            torque=float(st.tob),
            depth=float(st.bit.hole - self._hole0),
            on_bottom=bool(st.bit.on_bottom),
            top_speed=float(st.top_speed),
            top_setpoint=float(st.setpoint),
            top_torque=float(st.top_torque),
            hook_load=self.hook_load,
            lateral_y=y,
            lateral_z=z,
            radial=np.hypot(y, z),
            contact=np.asarray(st.contact, dtype=bool),
            iterations=int(st.iterations),
        )
