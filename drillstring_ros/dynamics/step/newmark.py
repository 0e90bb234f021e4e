"""Implicit Newmark steps with a predictor and a fixed point, on the reduced model (compiled).

Per step: S q_{n+1} = h_n + f_NL(q, v, a) + B F_bit + b lambda with b^T q_{n+1} = theta_top
(imposed top rotation; the Lagrange multiplier lambda is the top torque), where
S = K_r + M_r/(beta dt^2) + gamma C_r/(beta dt) is constant and inverted once per dt. B (n, 2)
holds the modes at the bit's axial and rotation DOFs, b (n,) the modes at the top rotation.
The constrained solution is q = P r + c theta.

The stiff bit-rock forces act on two physical DOFs (bit u and theta_x). Their effect on the bit
velocities is the constant 2x2 compliance W = gamma/(beta dt) B^T P B, so at every fixed-point
iteration the bit law is solved exactly for the current other forces (bitrock.bit_on_rock:
drilling, a Newton in (w, WOB), or stalled on the rock at rop = 0, a Newton in w). The fixed
point then iterates only on the weak forces (finite strain, gyroscopic, contact), whose
contraction factor is small at the step sizes used, instead of on the 1/(a2 Z^2) damper that
makes a plain fixed point diverge when the bit stalls.

Each step that iterates twice or more measures the contraction factor theta of the fixed point
(the ratio of two successive changes). The next iteration would change the iterate by about
theta times the last change, so a step whose first change, times the theta of a recent step,
is already below the tolerance stops after one iteration (the stopping rule of simplified
Newton iterations in Hairer & Wanner, Solving ODEs II, section IV.8). The estimate is measured
again at least every ``REMEASURE_STEPS`` steps, and whenever the set of nodes in contact at
the predictor or the bit's on-bottom state differs from the last step's.

The nonlinear forces take the nodal fields of the iterate (displacement, velocity and
acceleration), linear in the coordinates: the loop keeps the nodal fields of q, v and a beside
them (part of the state: ``fields``) and advances them by the same Newmark formulas, so that
the predictor's fields cost no product and an iteration projects only its new displacement.
That recursion has no feedback (the modal one has the equations of motion), so its rounding
grows with the steps (a0 times the rounding of the large nodal twists, at every step): the
fields are projected afresh after every step whose count is a multiple of ``REPROJECT_STEPS``
(8: the nodal accelerations stay within about 1e-8 of a fresh projection, relative to their
largest). A run is the same, bit for bit, however it is split into calls.

The kernel's arguments are the named records of ``records``; the state slots and the counters
are indexed by the names of ``state``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from drillstring_ros.dynamics.forces.projection import (
    FamilyBlocks,
    block_rows_into,
    nodal_fields,
    nodal_forces_rows_into,
    nodal_rows_into,
    paired_blocks,
)
from drillstring_ros.dynamics.rig.hoisting import add_line_response, commit_block, line_step
from drillstring_ros.dynamics.step.records import NewmarkCoefficients, StepOperators, StepOutcome
from drillstring_ros.dynamics.step.stages import (
    AXIAL,
    REPROJECT_STEPS,
    ROTATION,
    accepted,
    all_finite,
    begin_step,
    bit_forces,
    commit_step,
    newmark_commit,
    newmark_predictor,
    newmark_rates,
    same_flags,
    step_history,
    top_multiplier,
)
from drillstring_ros.dynamics.step.state import (
    BIT_CONTACT,
    BIT_SPEED_GUESS,
    CONTRACTION,
    HOLE,
    LAST_RAW_WOB,
    MEAN_WOB_GUESS,
    STEPS,
    UNMEASURED_STEPS,
)


def family_blocks(matrix: np.ndarray, modes) -> FamilyBlocks:
    """Diagonal blocks of a reduced matrix for the coordinate groups of the
    ``forces.ModalFamilies`` ``modes`` (axial, torsional, lateral y, lateral z), as
    ``projection.paired_blocks``. The straight-string linear operators couple no two families,
    so these are its only non-zero entries; ValueError if that is not so."""
    groups = (modes.axial, modes.torsional, modes.lateral_y, modes.lateral_z)
    mask = np.zeros(matrix.shape, dtype=bool)
    for ix in groups:
        mask[np.ix_(ix, ix)] = True
    if np.any(matrix[~mask] != 0.0):
        raise ValueError('reduced matrix couples two mode families: block products do not apply')
    return paired_blocks(*(np.ascontiguousarray(matrix[np.ix_(ix, ix)]) for ix in groups))


def step_operators(
    Mr, Cr, Kr, bit_modes, top_modes, top_axial, dt: float, beta: float, gamma: float, modes
) -> StepOperators:
    """Precompute the constant operators of a step of ``dt`` (s) for the reduced mass, damping
    and stiffness ``Mr``, ``Cr``, ``Kr`` (``bit_modes`` B (n, 2), ``top_modes`` b (n,),
    ``top_axial`` phi_t (n,) where the drill line pulls, ``modes`` the
    ``forces.ModalFamilies``)."""
    a0 = 1.0 / (beta * dt * dt)
    a1 = gamma / (beta * dt)
    S = Kr + a0 * Mr + a1 * Cr
    Si = np.linalg.inv(S)
    s = Si @ top_modes
    bs = float(top_modes @ s)
    r_top = (top_modes @ Si) / bs
    P = np.ascontiguousarray(Si - np.outer(s, r_top))
    PB = np.ascontiguousarray(P @ bit_modes)
    Wb = np.ascontiguousarray(a1 * (bit_modes.T @ PB))
    return StepOperators(
        float(dt),
        NewmarkCoefficients(float(a0), float(a1), float(beta), float(gamma), float(1.0 / bs)),
        family_blocks(Mr, modes),
        family_blocks(Cr, modes),
        family_blocks(P, modes),
        np.ascontiguousarray(s / bs),
        PB,
        Wb,
        np.ascontiguousarray(r_top),
        np.ascontiguousarray(P @ top_axial),
    )


@njit(cache=True, nogil=True)  # releases the GIL: the node's executor threads run meanwhile
def run_steps(n_steps, dt, model, law, germ, state, counters, work):
    """Advance the ``records.StepState`` ``state`` by up to ``n_steps`` steps of size dt in
    place with the ``records.StepModel`` ``model`` (its operators those of dt) and the bit law
    ``law``, ``germ`` (``LawParams``, ``GermEntries``); returns the number of good steps.
    ``state.fields`` are the nodal fields of q, v, a, advanced with them; ``work`` is a
    ``records.StepWorkspace``, overwritten.

    A step whose fixed point does not converge in ``model.solver.max_iterations`` iterations
    (or whose bit solve fails) is not applied: the state stays at the last good step and the
    count is returned.

    With an empty ``state.drive`` the top speed is the kinematic drive's (the setpoint
    approached at ``model.rig.max_top_accel`` rad/s^2); otherwise it is the PI drive's state
    (rig.top_drive), advanced against the top torque of the last step. The static WOB (the
    compensation force at the bit) approaches the WOB setpoint at ``model.rig.wob_rate`` N/s.
    """
    ops = model.operators
    newmark = ops.coefficients
    a1 = newmark.a1
    tables, rig = model.forces, model.rig  # (fields read once: not in the loops)
    modes = tables.modes
    bit_rows, bit_modes = model.bit_rows, model.bit_modes
    tol, max_iter = model.solver.tolerance, model.solver.max_iterations
    q, v, a, fields, slots = state.q, state.v, state.a, state.fields, state.slots
    touching, drive = state.touching, state.drive
    new_touching, bit_force, rhs, qk = work.touching, work.bit_force, work.rhs, work.iterate
    terms, history = work.history_terms, work.history
    damping, forces = work.damping_history, work.forces
    q_free, bit_terms = work.free, work.bit_history
    bit_disp_free, bit_speed_free = work.bit_disp_free, work.bit_speed_free
    nd_k, nd_vk, nd_ak = work.nodal_iterate, work.nodal_velocity, work.nodal_acceleration
    nd_vh, rows_work = work.nodal_velocity_history, work.rows
    top_response, bit_response = ops.top_response, ops.bit_response
    mass, damping_blocks, solution = ops.mass, ops.damping, ops.solution
    compliance, top_row = ops.bit_compliance, ops.top_row
    line_response, top_axial = ops.line_response, model.top_axial
    touching_rows = new_touching.reshape(1, -1)
    new_drive = drive.copy()
    nq = q.size
    nd_q, nd_v, nd_a = fields[0], fields[1], fields[2]  # the nodal fields (module docstring)
    vel_history = terms[0]
    bit_vel_history, bit_disp_start = bit_terms[0], bit_terms[1]
    for n in range(n_steps):
        new_speed, wob0, theta = begin_step(slots, drive, new_drive, rig, dt)
        line_speed, line_position, line_load = line_step(slots, dt)
        step_history(q, v, a, newmark, dt, bit_rows, terms, qk, bit_terms)
        block_rows_into(mass, modes, terms[1:2], history, rows_work)
        block_rows_into(damping_blocks, modes, terms[2:3], damping, rows_work)
        for i in range(nq):
            history[0, i] += damping[0, i]
        newmark_predictor(nd_q, nd_v, nd_a, newmark, dt, nd_k[0], nd_vh)
        mode = slots[BIT_CONTACT]
        w_guess = slots[BIT_SPEED_GUESS]
        wob_guess = slots[MEAN_WOB_GUESS]
        wob = 0.0
        tob = 0.0
        wob_raw = 0.0
        converged = False
        iters = 0
        last_change = 0.0
        contraction = slots[CONTRACTION]
        unmeasured = counters[UNMEASURED_STEPS]
        for it in range(max_iter):
            iters = it + 1
            newmark_rates(nd_k[0], nd_q, nd_v, nd_a, nd_vh, newmark, dt, nd_vk[0], nd_ak[0])
            nodal_forces_rows_into(nd_k, nd_vk, nd_ak, tables, touching_rows, forces, rows_work)
            for i in range(nq):
                rhs[i] = history[0, i] + forces[0, i]
            block_rows_into(solution, modes, rhs.reshape(1, -1), q_free, rows_work)
            if line_load != 0.0:
                add_line_response(q_free[0], line_response, line_load)
            d0 = d1 = 0.0
            for i in range(nq):
                x = q_free[0, i] + top_response[i] * theta
                q_free[0, i] = x
                d0 += bit_rows[0, i] * x
                d1 += bit_rows[1, i] * x
            bit_disp_free[0], bit_disp_free[1] = d0, d1
            for j in range(2):
                bit_speed_free[j] = (
                    a1 * (bit_disp_free[j] - bit_disp_start[j]) + bit_vel_history[j]
                )
            ok, force_u, torque, wob, tob, now_mode, w_next, wob_next, wob_raw = bit_forces(
                bit_speed_free,
                bit_disp_free,
                compliance,
                a1,
                slots[BIT_CONTACT],
                slots[HOLE],
                wob0,
                law,
                germ,
                w_guess,
                wob_guess,
                slots[LAST_RAW_WOB],
            )
            if not ok:
                break
            mode = now_mode
            w_guess = w_next
            wob_guess = wob_next
            bit_force[AXIAL] = force_u
            bit_force[ROTATION] = torque
            change = scale = 0.0
            for i in range(nq):
                x = (
                    q_free[0, i]
                    + bit_response[i, AXIAL] * force_u
                    + bit_response[i, ROTATION] * torque
                )
                change += (x - qk[i]) ** 2
                scale += (x - q[i]) ** 2
                qk[i] = x
            change = np.sqrt(change)
            scale = np.sqrt(scale) + 1e-300
            converged, contraction, unmeasured = accepted(
                it,
                change,
                scale,
                last_change,
                contraction,
                unmeasured,
                tol,
                mode == slots[BIT_CONTACT] and same_flags(new_touching, touching),
            )
            if converged:
                break
            last_change = change
            nodal_rows_into(qk.reshape(1, -1), modes, nd_k, rows_work)
        if not converged or not all_finite(qk):
            return n
        top_torque = top_multiplier(
            theta,
            newmark.top_stiffness,
            rhs,
            bit_modes,
            bit_force[AXIAL],
            bit_force[ROTATION],
            top_row,
        )
        outcome = StepOutcome(
            theta,
            new_speed,
            wob0,
            mode,
            w_guess,
            contraction,
            wob_guess,
            wob,
            wob_raw,
            tob,
            top_torque,
            iters,
            unmeasured,
        )
        commit_step(
            state,
            counters,
            qk,
            newmark,
            dt,
            vel_history,
            new_touching,
            new_drive,
            bit_rows,
            outcome,
        )
        commit_block(slots, top_axial, q, v, modes.axial, line_speed, line_position)
        if counters[STEPS] % REPROJECT_STEPS == 0:
            fields[:] = nodal_fields(q, v, a, modes)
        else:
            nodal_rows_into(qk.reshape(1, -1), modes, nd_k, rows_work)
            newmark_commit(nd_q, nd_v, nd_a, nd_k[0], nd_vh, newmark, dt)
    return n_steps


def bordered_solve(a: np.ndarray, b: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, float]:
    """Solve a x + b mu = rhs with b . x = 0 (the held top rotation); returns (x, mu)."""
    n = len(rhs)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a
    aug[:n, n] = b
    aug[n, :n] = b
    sol = np.linalg.solve(aug, np.append(rhs, 0.0))
    return sol[:n], float(sol[n])
