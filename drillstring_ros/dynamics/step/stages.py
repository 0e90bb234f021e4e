"""The parts of one implicit step shared by the single and the batched step loops (compiled):
the top drive and WOB ramp before it, the bit forces of a fixed-point iteration, the stopping
rule of the fixed point and the update of the state after a converged step
(``integrator`` module docstring: the scheme)."""

from __future__ import annotations

import numpy as np
from numba import njit

from drillstring_ros.dynamics.bit.law import DRILLING, OFF_BOTTOM, STALLED, bit_on_rock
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
def bit_forces(
    free_speed,
    free_disp,
    compliance,
    a1,
    mode,
    hole,
    wob0,
    law,
    germ,
    w_guess,
    wob_guess,
    wob_prev,
):
    """Bit forces (F_u, F_theta) for the bit velocities without bit forces ``free_speed``
    (rop m/s, w rad/s) and displacements ``free_disp`` (u m, theta rad), from the contact
    ``mode`` of the last step (bitrock.OFF_BOTTOM, DRILLING, STALLED), ``compliance`` the bit
    velocity compliance W (2, 2), ``law`` and ``germ`` the ``LawParams`` and ``GermEntries``;
    handles lift-off and landing.

    Off bottom the bit flies free (only the static compensation WOB0 acts) until its
    displacement at the end of the step reaches the hole bottom again. Stalled, the reaction
    that holds rop = 0 is a multiplier of a velocity constraint: the trapezoidal rule leaves a
    period-2 oscillation in it, so its WOB (published, and tensile or not) is the mean of this
    and the last step's raw reaction ``wob_prev`` (N). Returns
    (ok, F_u, F_theta, WOB, TOB, mode, w_guess, wob_guess, raw WOB).
    """
    flying_speed = free_speed[ROTATION] + compliance[ROTATION, AXIAL] * wob0
    if mode == OFF_BOTTOM:
        u_next = free_disp[AXIAL] + compliance[AXIAL, AXIAL] * wob0 / a1
        if u_next < hole:
            return True, wob0, 0.0, 0.0, 0.0, OFF_BOTTOM, flying_speed, wob_guess, 0.0
        mode = DRILLING
    ok, mode, w, wob, tob, wob_m = bit_on_rock(
        free_speed[AXIAL],
        free_speed[ROTATION],
        compliance,
        wob0,
        law,
        germ,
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
def begin_step(state, drive, new_drive, rig, dt):
    """Top speed (rad/s), static WOB (N) and top angle (rad) at the end of the next step from
    the state slots ``state`` and the ``records.RigLimits`` ``rig``; ``new_drive`` receives the
    PI drive's state after it (``drive`` empty: kinematic drive)."""
    speed = state[TOP_SPEED]
    if drive.size > 0:
        new_drive[:] = drive
        setpoint, torque = state[SETPOINT], state[TOP_TORQUE]
        new_speed = drive_step(new_drive, rig.drive_params, setpoint, torque, dt)
    else:
        amax = rig.max_top_accel * dt
        new_speed = speed + min(max(state[SETPOINT] - speed, -amax), amax)
    static_wob = state[STATIC_WOB]
    ramp = rig.wob_rate * dt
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
def step_history(q, v, a, newmark, dt, bit_rows, terms, qk, bit_terms):
    """One pass over q, v, a (n,) of a step: ``terms`` (3, n) the velocity history, the mass
    history a0 q + v / (beta dt) + (1/(2 beta) - 1) a and the damping history a1 q - velocity
    history, ``qk`` the predicted displacement, ``bit_terms`` (2, 2) the bit rows of the velocity
    history and of q (all overwritten; as ``newmark_predictor``)."""
    a0, a1, beta, gamma = newmark.a0, newmark.a1, newmark.beta, newmark.gamma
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
def top_multiplier(theta, top_stiffness, rhs, bit_modes, force_u, torque, top_row):
    """The top-torque multiplier (N m) of a converged step: theta top_stiffness - top_row . (rhs
    + B (force_u, torque)), ``rhs`` the step's right-hand side without the bit forces."""
    mult = theta * top_stiffness
    for i in range(rhs.size):
        x = rhs[i] + bit_modes[i, AXIAL] * force_u
        mult -= top_row[i] * (x + bit_modes[i, ROTATION] * torque)
    return mult


@njit(cache=True)
def newmark_predictor(q, v, a, newmark, dt, qk, vel_history):
    """qk, vel_history (overwritten): the predicted displacement q + dt v + dt^2/2 a and the
    velocity history (1 - gamma/beta) v + dt (1 - gamma/(2 beta)) a of a step from q, v, a."""
    beta, gamma = newmark.beta, newmark.gamma
    for i in range(q.size):
        vel_history[i] = (1.0 - gamma / beta) * v[i] + dt * (1.0 - gamma / (2.0 * beta)) * a[i]
        qk[i] = q[i] + dt * v[i] + 0.5 * dt * dt * a[i]


@njit(cache=True)
def newmark_rates(qk, q, v, a, vel_history, newmark, dt, vk, ak):
    """vk, ak (overwritten): the Newmark velocity and acceleration at displacement qk of the
    step from q, v, a (``vel_history`` of ``newmark_predictor``)."""
    a0, a1, beta = newmark.a0, newmark.a1, newmark.beta
    for i in range(q.size):
        dq = qk[i] - q[i]
        vk[i] = a1 * dq + vel_history[i]
        ak[i] = a0 * (dq - dt * v[i]) - (0.5 / beta - 1.0) * a[i]


@njit(cache=True)
def newmark_commit(q, v, a, qk, vel_history, newmark, dt):
    """q, v, a (in place) advanced to the step's displacement qk, with its Newmark velocity and
    acceleration (those of ``newmark_rates``)."""
    a0, a1, beta = newmark.a0, newmark.a1, newmark.beta
    for i in range(q.size):
        dq = qk[i] - q[i]
        ak = a0 * (dq - dt * v[i]) - (0.5 / beta - 1.0) * a[i]
        v[i] = a1 * dq + vel_history[i]
        a[i] = ak
        q[i] = qk[i]


@njit(cache=True)
def commit_step(
    state, counters, iterate, newmark, dt, vel_history, new_touching, new_drive, bit_rows, outcome
):
    """Apply a converged step in place to the ``records.StepState`` ``state``: the coordinates
    from its displacement ``iterate``, the contact flags, the drive and the state slots from
    the ``records.StepOutcome`` ``outcome``, and the ``counters``."""
    q, slots = state.q, state.slots
    newmark_commit(q, state.v, state.a, iterate, vel_history, newmark, dt)
    bit_u = 0.0
    for i in range(q.size):
        bit_u += bit_rows[AXIAL, i] * q[i]
    state.touching[:] = new_touching
    slots[BIT_U] = bit_u
    slots[TIME] += dt
    slots[TOP_ANGLE] = outcome.top_angle
    slots[TOP_SPEED] = outcome.top_speed
    state.drive[:] = new_drive
    slots[STATIC_WOB] = outcome.static_wob
    mode = outcome.bit_contact
    slots[BIT_CONTACT] = mode
    if mode != OFF_BOTTOM:
        slots[HOLE] = max(slots[HOLE], bit_u)
    slots[BIT_SPEED_GUESS] = outcome.bit_speed_guess
    slots[CONTRACTION] = outcome.contraction
    slots[MEAN_WOB_GUESS] = outcome.mean_wob_guess
    slots[WOB] = outcome.wob
    slots[LAST_RAW_WOB] = outcome.raw_wob
    slots[TOB] = outcome.tob
    # The trapezoidal rule leaves a period-2 oscillation in the multiplier of an imposed
    # rotation (index-3 constraint); the mean of consecutive multipliers is the torque.
    mult = outcome.top_multiplier
    slots[TOP_TORQUE] = 0.5 * (slots[LAST_MULTIPLIER] + mult)
    slots[LAST_MULTIPLIER] = mult
    iters = outcome.iterations
    counters[LAST_ITERATIONS] = iters
    counters[ITERATIONS] += iters
    counters[MAX_ITERATIONS] = max(counters[MAX_ITERATIONS], iters)
    counters[STEPS] += 1
    counters[UNMEASURED_STEPS] = outcome.unmeasured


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
