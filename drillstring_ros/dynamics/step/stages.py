"""The parts of one implicit step shared by the single and the batched step loops (compiled):
the top drive and WOB ramp before it, the bit forces of a fixed-point iteration, the stopping
rule of the fixed point and the update of the state after a converged step
(``integrator`` module docstring: the scheme)."""

from __future__ import annotations

import numpy as np
from numba import njit

from drillstring_ros.dynamics.bit.law import DRILLING, OFF_BOTTOM, STALLED, bit_on_rock
from drillstring_ros.dynamics.forces.projection import scratch
from drillstring_ros.dynamics.rig.top_drive import drive_step
from drillstring_ros.dynamics.step.state import (
    BIT_CONTACT,
    BIT_SPEED_GUESS,
    BIT_U,
    CONTRACTION,
    HOLE,
    ITERATIONS,
    LAST_ITERATIONS,
    LAST_MULTIPLIER,
    LAST_RAW_WOB,
    MAX_ITERATIONS,
    MEAN_WOB_GUESS,
    SETPOINT,
    STATIC_WOB,
    STEPS,
    TIME,
    TOB,
    TOP_ANGLE,
    TOP_SPEED,
    TOP_TORQUE,
    UNMEASURED_STEPS,
    WOB,
    WOB_SETPOINT,
)

BIT_TOL = 1.0e-9
BIT_MAX_ITER = 60
AXIAL, ROTATION = 0, 1  # columns of B: the bit's axial and rotation DOFs
REMEASURE_STEPS = 8  # most steps accepted on one measurement of the contraction factor
REPROJECT_STEPS = 8  # steps between fresh projections of the nodal fields (integrator docstring)


@njit(cache=True)
def _bit_forces(
    free_speed,
    free_disp,
    Wb,
    a1,
    mode,
    hole,
    wob0,
    law_p,
    law_g,
    w_guess,
    wob_guess,
    wob_prev,
):
    """Bit forces (F_u, F_theta) for the bit velocities without bit forces ``free_speed``
    (rop m/s, w rad/s) and displacements ``free_disp`` (u m, theta rad), from the contact
    ``mode`` of the last step (bitrock.OFF_BOTTOM, DRILLING, STALLED); handles lift-off and
    landing.

    Off bottom the bit flies free (only the static compensation WOB0 acts) until its
    displacement at the end of the step reaches the hole bottom again. Stalled, the reaction
    that holds rop = 0 is a multiplier of a velocity constraint: the trapezoidal rule leaves a
    period-2 oscillation in it, so its WOB (published, and tensile or not) is the mean of this
    and the last step's raw reaction ``wob_prev`` (N). Returns
    (ok, F_u, F_theta, WOB, TOB, mode, w_guess, wob_guess, raw WOB).
    """
    flying_speed = free_speed[ROTATION] + Wb[ROTATION, AXIAL] * wob0
    if mode == OFF_BOTTOM:
        u_next = free_disp[AXIAL] + Wb[AXIAL, AXIAL] * wob0 / a1
        if u_next < hole:
            return True, wob0, 0.0, 0.0, 0.0, OFF_BOTTOM, flying_speed, wob_guess, 0.0
        mode = DRILLING
    ok, mode, w, wob, tob, wob_m = bit_on_rock(
        free_speed[AXIAL],
        free_speed[ROTATION],
        Wb,
        wob0,
        law_p,
        law_g,
        mode,
        w_guess,
        wob_guess,
        BIT_TOL,
        BIT_MAX_ITER,
    )
    if not ok:
        return False, wob0, 0.0, 0.0, 0.0, mode, w_guess, wob_guess, 0.0
    published = 0.5 * (wob + wob_prev) if mode == STALLED else wob
    if published <= 0.0:
        return True, wob0, 0.0, 0.0, 0.0, OFF_BOTTOM, flying_speed, wob_guess, 0.0
    return True, wob0 - wob, -tob, published, tob, mode, w, wob_m, wob


@njit(cache=True)
def begin_step(state, drive, new_drive, drive_params, max_accel, wob_rate, dt):
    """Top speed (rad/s), static WOB (N) and top angle (rad) at the end of the next step;
    ``new_drive`` receives the PI drive's state after it (``drive`` empty: kinematic drive)."""
    speed = state[TOP_SPEED]
    if drive.size > 0:
        new_drive[:] = drive
        new_speed = drive_step(new_drive, drive_params, state[SETPOINT], state[TOP_TORQUE], dt)
    else:
        amax = max_accel * dt
        new_speed = speed + min(max(state[SETPOINT] - speed, -amax), amax)
    static_wob = state[STATIC_WOB]
    ramp = wob_rate * dt
    wob0 = static_wob + min(max(state[WOB_SETPOINT] - static_wob, -ramp), ramp)
    theta = state[TOP_ANGLE] + 0.5 * dt * (speed + new_speed)
    return new_speed, wob0, theta


@njit(cache=True)
def accepted(it, change, scale, last_change, contraction, unmeasured, tol, same_contacts):
    """Whether iteration ``it`` (0-based) of a step ends its fixed point, with the contraction
    factor and the unmeasured-step count after it (``integrator`` docstring: the stopping rule)."""
    if it > 0:
        contraction = change / last_change
        unmeasured = 0
    if change <= tol * scale:
        return True, contraction, unmeasured
    if (
        it == 0
        and contraction * change <= tol * scale
        and unmeasured < REMEASURE_STEPS
        and same_contacts
    ):
        return True, contraction, unmeasured + 1
    return False, contraction, unmeasured


@njit(cache=True)
def step_history(q, v, a, coef, dt, bit_rows, terms, qk, bit_terms):
    """One pass over q, v, a (n,) of a step: ``terms`` (3, n) the velocity history, the mass
    history a0 q + v / (beta dt) + (1/(2 beta) - 1) a and the damping history a1 q - velocity
    history, ``qk`` the predicted displacement, ``bit_terms`` (2, 2) the bit rows of the velocity
    history and of q (all overwritten; as ``newmark_predictor``)."""
    a0, a1, beta, gamma, _ = coef
    h0 = h1 = b0 = b1 = 0.0
    for i in range(q.size):
        vh = (1.0 - gamma / beta) * v[i] + dt * (1.0 - gamma / (2.0 * beta)) * a[i]
        terms[0, i] = vh
        terms[1, i] = a0 * q[i] + v[i] / (beta * dt) + (0.5 / beta - 1.0) * a[i]
        terms[2, i] = a1 * q[i] - vh
        qk[i] = q[i] + dt * v[i] + 0.5 * dt * dt * a[i]
        h0 += bit_rows[0, i] * vh
        h1 += bit_rows[1, i] * vh
        b0 += bit_rows[0, i] * q[i]
        b1 += bit_rows[1, i] * q[i]
    bit_terms[0, 0], bit_terms[0, 1], bit_terms[1, 0], bit_terms[1, 1] = h0, h1, b0, b1


@njit(cache=True)
def top_multiplier(theta, top_stiffness, rhs, bit_modes, force_u, torque, r_top):
    """The top-torque multiplier (N m) of a converged step: theta top_stiffness - r_top . (rhs
    + B (force_u, torque)), ``rhs`` the step's right-hand side without the bit forces."""
    mult = theta * top_stiffness
    for i in range(rhs.size):
        x = rhs[i] + bit_modes[i, AXIAL] * force_u
        mult -= r_top[i] * (x + bit_modes[i, ROTATION] * torque)
    return mult


@njit(cache=True)
def newmark_predictor(q, v, a, coef, dt, qk, vel_history):
    """qk, vel_history (overwritten): the predicted displacement q + dt v + dt^2/2 a and the
    velocity history (1 - gamma/beta) v + dt (1 - gamma/(2 beta)) a of a step from q, v, a."""
    _, _, beta, gamma, _ = coef
    for i in range(q.size):
        vel_history[i] = (1.0 - gamma / beta) * v[i] + dt * (1.0 - gamma / (2.0 * beta)) * a[i]
        qk[i] = q[i] + dt * v[i] + 0.5 * dt * dt * a[i]


@njit(cache=True)
def newmark_rates(qk, q, v, a, vel_history, coef, dt, vk, ak):
    """vk, ak (overwritten): the Newmark velocity and acceleration at displacement qk of the
    step from q, v, a (``vel_history`` of ``newmark_predictor``)."""
    a0, a1, beta, _, _ = coef
    for i in range(q.size):
        dq = qk[i] - q[i]
        vk[i] = a1 * dq + vel_history[i]
        ak[i] = a0 * (dq - dt * v[i]) - (0.5 / beta - 1.0) * a[i]


@njit(cache=True)
def newmark_commit(q, v, a, qk, vel_history, coef, dt):
    """q, v, a (in place) advanced to the step's displacement qk, with its Newmark velocity and
    acceleration (those of ``newmark_rates``)."""
    a0, a1, beta, _, _ = coef
    for i in range(q.size):
        dq = qk[i] - q[i]
        ak = a0 * (dq - dt * v[i]) - (0.5 / beta - 1.0) * a[i]
        v[i] = a1 * dq + vel_history[i]
        a[i] = ak
        q[i] = qk[i]


@njit(cache=True)
def commit_step(
    q,
    v,
    a,
    qk,
    coef,
    dt,
    vel_history,
    touching,
    new_touching,
    state,
    counters,
    drive,
    new_drive,
    bit_rows,
    values,
    iters,
    unmeasured,
):
    """Apply a converged step in place: the coordinates from its displacement ``qk``, the
    contact flags, the drive and the state slots from ``values`` = (theta, top speed, static
    WOB, bit mode, bit speed guess, contraction, mean WOB guess, WOB, raw WOB, TOB,
    top multiplier), and the counters."""
    theta, new_speed, wob0, mode, w_guess, contraction, wob_guess, wob, wob_raw, tob, mult = values
    newmark_commit(q, v, a, qk, vel_history, coef, dt)
    bit_u = 0.0
    for i in range(q.size):
        bit_u += bit_rows[AXIAL, i] * q[i]
    touching[:] = new_touching
    state[BIT_U] = bit_u
    state[TIME] += dt
    state[TOP_ANGLE] = theta
    state[TOP_SPEED] = new_speed
    drive[:] = new_drive
    state[STATIC_WOB] = wob0
    state[BIT_CONTACT] = mode
    if mode != OFF_BOTTOM:
        state[HOLE] = max(state[HOLE], bit_u)
    state[BIT_SPEED_GUESS] = w_guess
    state[CONTRACTION] = contraction
    state[MEAN_WOB_GUESS] = wob_guess
    state[WOB] = wob
    state[LAST_RAW_WOB] = wob_raw
    state[TOB] = tob
    # The trapezoidal rule leaves a period-2 oscillation in the multiplier of an imposed
    # rotation (index-3 constraint); the mean of consecutive multipliers is the torque.
    state[TOP_TORQUE] = 0.5 * (state[LAST_MULTIPLIER] + mult)
    state[LAST_MULTIPLIER] = mult
    counters[LAST_ITERATIONS] = iters
    counters[ITERATIONS] += iters
    counters[MAX_ITERATIONS] = max(counters[MAX_ITERATIONS], iters)
    counters[STEPS] += 1
    counters[UNMEASURED_STEPS] = unmeasured


def step_workspace(point_modes: np.ndarray, fam: tuple) -> tuple:
    """The arrays ``run_steps`` fills at every step, allocated once per simulator (none is read
    before it is written in a step): the point modes as rows (3, n: the bit's axial and rotation
    DOFs, the top's axial DOF), then for ``point_modes`` (n, 3) and the
    ``forces.ModalFamilies`` ``fam`` the contact flags of the iterate, the bit forces,
    the right-hand side, the iterate (n each), the history terms (3, n: ``step_history``), the
    mass and damping histories' products, the nonlinear forces and the constrained solution
    (1, n each), the bit rows of the history terms (2, 2: ``step_history``), the bit's free
    displacements and free velocity (2 each), the nodal fields of the iterate (displacement,
    velocity, acceleration) and of the velocity history (6 n_nodes each), and the
    ``projection.scratch`` of one row."""
    nq = point_modes.shape[0]
    n_nodes = fam[4].shape[0]
    return (
        np.ascontiguousarray(point_modes.T),
        np.zeros(n_nodes, dtype=np.bool_),
        np.zeros(2),
        *(np.zeros(nq) for _ in range(2)),
        np.zeros((3, nq)),
        *(np.zeros((1, nq)) for _ in range(4)),
        np.zeros((2, 2)),
        *(np.zeros(2) for _ in range(2)),
        *(np.zeros((1, 6 * n_nodes)) for _ in range(3)),
        np.zeros(6 * n_nodes),
        scratch(1, fam[2].size, n_nodes),
    )


@njit(cache=True)
def same_flags(a, b):
    """Whether the boolean arrays a and b (same size) are equal."""
    for i in range(a.size):
        if a[i] != b[i]:
            return False
    return True


@njit(cache=True)
def all_finite(x):
    """Whether every entry of the 1-D array x is finite."""
    for i in range(x.size):
        if not np.isfinite(x[i]):
            return False
    return True
