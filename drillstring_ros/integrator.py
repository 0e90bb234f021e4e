"""Implicit Newmark step with a predictor and a fixed point, on the reduced model.

Per step: S q_{n+1} = h_n + f_NL(q, v, a) + B F_bit + b lambda, with b^T q_{n+1} = theta_top
(imposed top rotation, Lagrange multiplier lambda = top torque), S = K_r + M_r/(beta dt^2)
+ gamma C_r/(beta dt) constant and inverted once per dt. The constrained solution operator is
q = P r + c theta. The stiff bit-rock forces act on two physical DOFs (bit u and theta_x): their
effect on the bit velocities is the 2x2 compliance W = gamma/(beta dt) B^T P B, so at every
fixed-point iteration the bit law is solved exactly (bitrock.solve_on_bottom) for the current
other forces; the fixed point then only iterates on the weak nonlinear forces (finite strain,
gyroscopic, contact), whose contraction factor is small at the step sizes used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillstring_ros import bitrock


@dataclass(frozen=True)
class StepOperators:
    """Constant matrices of a Newmark step of size ``dt`` (s)."""

    dt: float
    a0: float  # 1/(beta dt^2)
    a1: float  # gamma/(beta dt)
    P: np.ndarray  # (n, n) constrained solution operator
    c: np.ndarray  # (n,) response to the imposed top rotation
    PB: np.ndarray  # (n, 2) response to unit bit forces
    Wb: np.ndarray  # (2, 2) bit velocity compliance
    r_top: np.ndarray  # (n,) row giving the multiplier: lambda = theta/bs - r_top . rhs
    inv_bs: float


def step_operators(Mr, Cr, Kr, B, b, dt: float, beta: float, gamma: float) -> StepOperators:
    """Precompute the constant operators of a step (B (n, 2) bit rows, b (n,) top row)."""
    a0 = 1.0 / (beta * dt * dt)
    a1 = gamma / (beta * dt)
    S = Kr + a0 * Mr + a1 * Cr
    Si = np.linalg.inv(S)
    s = Si @ b
    bs = float(b @ s)
    r_top = (b @ Si) / bs
    P = Si - np.outer(s, r_top)
    c = s / bs
    PB = P @ B
    Wb = a1 * (B.T @ PB)
    return StepOperators(dt, a0, a1, P, c, PB, Wb, r_top, 1.0 / bs)


@dataclass
class BitState:
    """Bit contact state carried across steps."""

    on_bottom: bool
    hole: float  # m, deepest bit displacement reached (hole bottom)
    w: float  # rad/s, last bit speed (Newton guess)
    wob_m: float  # N, last mean-law WOB (Newton guess)


@dataclass
class StepResult:
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    wob: float
    tob: float
    top_torque: float
    contact: np.ndarray
    iterations: int
    converged: bool


class Newmark:
    """The fixed-point Newmark step of the reduced model."""

    def __init__(self, Mr, Cr, Kr, B, b, forces, law, wob0: float, beta: float, gamma: float,
                 tolerance: float, max_iterations: int) -> None:
        self.Mr, self.Cr, self.Kr = Mr, Cr, Kr
        self.B, self.b = B, b
        self.forces = forces
        self.law = law
        self.wob0 = wob0
        self.beta, self.gamma = beta, gamma
        self.tol = tolerance
        self.max_iter = max_iterations
        self._ops: dict[float, StepOperators] = {}

    def operators(self, dt: float) -> StepOperators:
        """Operators for step ``dt``, built on first use."""
        ops = self._ops.get(dt)
        if ops is None:
            ops = step_operators(self.Mr, self.Cr, self.Kr, self.B, self.b, dt, self.beta,
                                 self.gamma)
            self._ops[dt] = ops
        return ops

    def nonlinear(self, q, v, a):
        """Reduced weak nonlinear forces and contact flags."""
        f = self.forces.beam(q, v, a)
        fc, touching = self.forces.contact(q, v)
        return f + fc, touching

    def step(self, q, v, a, theta_next: float, bit: BitState, dt: float) -> StepResult:
        """One step of size dt from (q, v, a); ``bit`` is updated in place only on success."""
        ops = self.operators(dt)
        beta, gamma = self.beta, self.gamma
        hist_v = (1.0 - gamma / beta) * v + dt * (1.0 - gamma / (2.0 * beta)) * a
        hist = self.Mr @ (ops.a0 * q + v / (beta * dt) + (0.5 / beta - 1.0) * a)
        hist += self.Cr @ (ops.a1 * q - hist_v)
        x_hist = self.B.T @ hist_v
        bq_n = self.B.T @ q
        qk = q + dt * v + 0.5 * dt * dt * a
        law = self.law
        on_bottom = bit.on_bottom
        w_guess, wob_guess = bit.w, bit.wob_m
        converged = False
        fb = np.zeros(2)
        wob = tob = 0.0
        for it in range(1, self.max_iter + 1):
            vk = ops.a1 * (qk - q) + hist_v
            ak = ops.a0 * (qk - q - dt * v) - (0.5 / beta - 1.0) * a
            f_nl, touching = self.nonlinear(qk, vk, ak)
            rhs = hist + f_nl
            q0 = ops.P @ rhs + ops.c * theta_next
            x0 = ops.a1 * (self.B.T @ q0 - bq_n) + x_hist
            fb, wob, tob, on_bottom, w_guess, wob_guess, ok = self._bit(
                x0, self.B.T @ q0, ops, bit, w_guess, wob_guess
            )
            if not ok:
                break
            q_new = q0 + ops.PB @ fb
            change = np.linalg.norm(q_new - qk)
            scale = np.linalg.norm(q_new - q) + 1e-300
            qk = q_new
            if change <= self.tol * scale:
                converged = True
                break
        vk = ops.a1 * (qk - q) + hist_v
        ak = ops.a0 * (qk - q - dt * v) - (0.5 / beta - 1.0) * a
        top_torque = theta_next * ops.inv_bs - ops.r_top @ (rhs + self.B @ fb)
        if converged:
            bq = self.B.T @ qk
            if on_bottom:
                bit.hole = max(bit.hole, bq[0])
            bit.on_bottom = on_bottom
            bit.w, bit.wob_m = w_guess, wob_guess
        return StepResult(qk, vk, ak, wob, tob, float(top_torque), touching, it, converged)

    def _bit(self, x0, bq0, ops, bit: BitState, w_guess, wob_guess):
        """Bit forces (F_u, F_theta) for given bit velocity offsets x0; handles lift-off.

        Off bottom the bit flies free (only the static compensation WOB0 acts) until its
        displacement at the end of the step reaches the hole bottom again.
        """
        law = self.law
        free = np.array([self.wob0, 0.0])
        if not bit.on_bottom:
            u_next = bq0[0] + ops.Wb[0] @ free / ops.a1
            if u_next < bit.hole:
                x = x0 + ops.Wb @ free
                return free, 0.0, 0.0, False, x[1], wob_guess, True
        ok, rop, w, wob_r, tob_r, wob_m, _ = bitrock.solve_on_bottom(
            x0[0], x0[1], ops.Wb, self.wob0, law.params, law.germ, w_guess, wob_guess, 1e-9, 50
        )
        if not ok:
            return free, 0.0, 0.0, True, w_guess, wob_guess, False
        if wob_r <= 0.0:
            x = x0 + ops.Wb @ free
            return free, 0.0, 0.0, False, x[1], wob_guess, True
        return np.array([self.wob0 - wob_r, -tob_r]), wob_r, tob_r, True, w, wob_m, True
