"""The step loop of ``newmark.run_steps`` on a batch of realizations (compiled).

The rows of Q, V, A (R, n) are R realizations of one model that differ only in their bit-rock
germ. Per step, the linear products of all rows (history, modal <-> nodal projections, the
constrained solve) are matrix-matrix products; the element kernel, the bit law (with its stall
Newton) and the fixed-point bookkeeping run per row, each row with its own iteration count: a
row whose fixed point has stopped is frozen and leaves the products. Every other part of a row
is written as in ``run_steps`` and the products are the C loop's
(``projection.rows_product_into``: a row's sums do not depend on the other rows), so a row is
its single run bit for bit, whatever the batch size. The step allocates its
arrays once per call. The rows' nodal fields are advanced with them, as in ``run_steps``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from drillstring_ros.dynamics.bit.law import GermEntries
from drillstring_ros.dynamics.forces.projection import (
    block_rows_into,
    nodal_forces_rows_into,
    nodal_rows,
    nodal_rows_into,
    scratch,
    scratch_rows,
)
from drillstring_ros.dynamics.rig.hoisting import commit_block, line_step
from drillstring_ros.dynamics.step.records import StepOutcome, StepState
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

# Columns of a row's fixed-point values within a step: the bit's contact mode, its speed
# guess (rad/s), mean WOB guess, WOB, raw WOB (N), TOB (N m), the contraction factor and the
# last change of the iterate.
FP_MODE, FP_SPEED_GUESS, FP_WOB_GUESS, FP_WOB, FP_TOB, FP_RAW_WOB = range(6)
FP_CONTRACTION, FP_LAST_CHANGE, N_FP = 6, 7, 8


@njit(cache=True, nogil=True)
def run_batch_steps(n_steps, dt, model, law, germs, state, counters, failed):
    """Advance the rows r with ``failed[r]`` False by up to ``n_steps`` steps of dt, in place.

    Arguments as ``newmark.run_steps``, one row per realization: ``state`` a
    ``records.StepState`` of (R, ...) arrays (q, v, a (R, n), fields (R, 3, 6 n_nodes), slots
    (R, N_STATE), touching (R, n_nodes), drive (R, k)), counters (R, N_COUNTERS); ``germs``
    (R, 3) the germ entries (g11, g12, g22). A row whose step fails (no convergence, bit solve
    failure) gets ``failed[r]`` True and stays at its last good step; the call then returns
    after that step. Returns the number of steps taken by the rows that did not fail.
    """
    ops = model.operators
    newmark = ops.coefficients
    a1, top_stiffness = newmark.a1, newmark.top_stiffness
    top_response, bit_response = ops.top_response, ops.bit_response
    compliance, top_row = ops.bit_compliance, ops.top_row
    bit_modes, bit_rows = model.bit_modes, model.bit_rows
    tol, max_iter = model.solver.tolerance, model.solver.max_iterations
    Q, V, A, fields, slots = state.q, state.v, state.a, state.fields, state.slots
    touching, drive = state.touching, state.drive
    tables, rig = model.forces, model.rig  # (fields read once: not in the loops)
    modes = tables.modes
    mass, damping_blocks, solution = ops.mass, ops.damping, ops.solution
    R, nq = Q.shape
    nn = touching.shape[1]
    new_touching = np.zeros(touching.shape, dtype=np.bool_)
    new_drive = drive.copy()
    nf = fields.shape[2]
    # The arrays of a step, allocated once per call; the first m (or act.size) rows are used.
    terms = np.empty((R, 3, nq))  # per row: velocity, mass and damping histories
    history = np.empty((R, nq))
    damping = np.empty((R, nq))
    qk = np.empty((R, nq))
    rhs = np.empty((R, nq))
    forces = np.empty((R, nq))
    qf = np.empty((R, nq))
    gathered = np.empty((R, nq))
    theta = np.empty(R)
    new_speed = np.empty(R)  # top speed at the end of the step, rad/s
    static_wob = np.empty(R)  # static WOB at the end of the step, N
    bit_terms = np.empty((R, 2, 2))  # per row: the bit rows of its velocity history and of q
    bit_disp_free = np.empty((R, 2))
    bit_speed_free = np.empty(2)
    bit_force = np.empty((R, 2))
    fp = np.empty((R, N_FP))  # per row: the fixed point's values (FP_MODE ...)
    unmeasured = np.empty(R, dtype=np.int64)
    iters = np.empty(R, dtype=np.int64)
    going = np.empty(R, dtype=np.bool_)
    done = np.empty(R, dtype=np.bool_)
    solved = np.empty(R, dtype=np.bool_)
    nt = np.empty((R, nn), dtype=np.bool_)
    nd_k = np.empty((R, nf))  # of the iterates, and of vel_history
    nd_vh = np.empty((R, nf))
    dk = np.empty((R, nf))  # of the active rows' iterate, velocity and acceleration
    dvk = np.empty((R, nf))
    dak = np.empty((R, nf))
    shifted = np.empty((R, nf))
    work = scratch(R, modes.lateral_y.size, modes.phi_axial.shape[0])
    for n in range(n_steps):
        live = np.flatnonzero(~failed)
        m = live.size
        if m == 0:
            return n
        wk = scratch_rows(work, m)
        for j in range(m):
            r = live[j]
            new_speed[j], static_wob[j], theta[j] = begin_step(
                slots[r], drive[r], new_drive[r], rig, dt
            )
            step_history(Q[r], V[r], A[r], newmark, dt, bit_rows, terms[j], qk[j], bit_terms[j])
            row = fields[r]  # its q, v, a fields
            newmark_predictor(row[0], row[1], row[2], newmark, dt, nd_k[j], nd_vh[j])
            st = slots[r]
            fp[j, FP_MODE] = st[BIT_CONTACT]
            fp[j, FP_SPEED_GUESS] = st[BIT_SPEED_GUESS]
            fp[j, FP_WOB_GUESS] = st[MEAN_WOB_GUESS]
            fp[j, FP_CONTRACTION] = st[CONTRACTION]
            fp[j, FP_LAST_CHANGE] = 0.0
            unmeasured[j] = counters[r, UNMEASURED_STEPS]
            iters[j] = 0
            going[j] = True
            done[j] = False
        block_rows_into(mass, modes, terms[:m, 1], history[:m], wk)
        block_rows_into(damping_blocks, modes, terms[:m, 2], damping[:m], wk)
        for j in range(m):
            for i in range(nq):
                history[j, i] += damping[j, i]
                rhs[j, i] = history[j, i]
        for it in range(max_iter):
            act = np.flatnonzero(going[:m])
            na = act.size
            if na == 0:
                break
            for i in range(na):
                j = act[i]
                row = fields[live[j]]
                dk[i] = nd_k[j]
                newmark_rates(
                    nd_k[j], row[0], row[1], row[2], nd_vh[j], newmark, dt, dvk[i], dak[i]
                )
            wa = scratch_rows(work, na)
            nodal_forces_rows_into(dk[:na], dvk[:na], dak[:na], tables, nt[:na], forces[:na], wa)
            for i in range(na):
                for k in range(nq):
                    forces[i, k] += history[act[i], k]
            block_rows_into(solution, modes, forces[:na], qf[:na], wa)  # then + theta c
            for i in range(na):
                th = theta[act[i]]
                d0 = d1 = 0.0
                for k in range(nq):
                    x = qf[i, k] + th * top_response[k]
                    qf[i, k] = x
                    d0 += bit_modes[k, 0] * x
                    d1 += bit_modes[k, 1] * x
                bit_disp_free[i, 0], bit_disp_free[i, 1] = d0, d1
            for i in range(na):
                j = act[i]
                r = live[j]
                st = slots[r]
                for k in range(2):
                    free = a1 * (bit_disp_free[i, k] - bit_terms[j, 1, k])
                    bit_speed_free[k] = free + bit_terms[j, 0, k]
                ok, force_u, torque, wob, tob, now_mode, w_next, wob_next, wob_raw = bit_forces(
                    bit_speed_free,
                    bit_disp_free[i],
                    compliance,
                    a1,
                    st[BIT_CONTACT],
                    st[HOLE],
                    static_wob[j],
                    law,
                    GermEntries(germs[r, 0], germs[r, 1], germs[r, 2]),
                    fp[j, FP_SPEED_GUESS],
                    fp[j, FP_WOB_GUESS],
                    st[LAST_RAW_WOB],
                )
                iters[j] = it + 1
                going[j] = ok
                solved[i] = ok
                if ok:
                    fp[j, FP_MODE], fp[j, FP_SPEED_GUESS], fp[j, FP_WOB_GUESS] = (
                        now_mode,
                        w_next,
                        wob_next,
                    )
                    fp[j, FP_WOB], fp[j, FP_TOB], fp[j, FP_RAW_WOB] = wob, tob, wob_raw
                    bit_force[j, AXIAL] = force_u
                    bit_force[j, ROTATION] = torque
            for i in range(na):
                if not solved[i]:
                    continue
                j = act[i]
                r = live[j]
                f_u, f_t = bit_force[j, AXIAL], bit_force[j, ROTATION]
                change = 0.0
                scale = 0.0
                for k in range(nq):
                    x = qf[i, k] + bit_response[k, AXIAL] * f_u + bit_response[k, ROTATION] * f_t
                    change += (x - qk[j, k]) ** 2
                    scale += (x - Q[r, k]) ** 2
                    qk[j, k] = x
                change = np.sqrt(change)
                scale = np.sqrt(scale) + 1e-300
                rhs[j] = forces[i]
                new_touching[r] = nt[i]
                converged, fp[j, FP_CONTRACTION], unmeasured[j] = accepted(
                    it,
                    change,
                    scale,
                    fp[j, FP_LAST_CHANGE],
                    fp[j, FP_CONTRACTION],
                    unmeasured[j],
                    tol,
                    fp[j, FP_MODE] == slots[r, BIT_CONTACT] and same_flags(nt[i], touching[r]),
                )
                if converged:
                    going[j] = False
                    done[j] = True
                fp[j, FP_LAST_CHANGE] = change
            again = np.flatnonzero(going[:m])  # the next iteration's nodal fields
            if again.size:
                project_rows(qk, again, modes, gathered, shifted, work)
                for i in range(again.size):
                    nd_k[again[i]] = shifted[i]
        stop = False
        for j in range(m):
            r = live[j]
            if not done[j] or not all_finite(qk[j]):
                failed[r] = True
                stop = True
                continue
            f_u, f_t = bit_force[j, AXIAL], bit_force[j, ROTATION]
            mult = top_multiplier(theta[j], top_stiffness, rhs[j], bit_modes, f_u, f_t, top_row)
            outcome = StepOutcome(
                theta[j],
                new_speed[j],
                static_wob[j],
                fp[j, FP_MODE],
                fp[j, FP_SPEED_GUESS],
                fp[j, FP_CONTRACTION],
                fp[j, FP_WOB_GUESS],
                fp[j, FP_WOB],
                fp[j, FP_RAW_WOB],
                fp[j, FP_TOB],
                mult,
                iters[j],
                unmeasured[j],
            )
            row = StepState(Q[r], V[r], A[r], fields[r], slots[r], touching[r], drive[r])
            vel_history = terms[j, 0]
            commit_step(
                row,
                counters[r],
                qk[j],
                newmark,
                dt,
                vel_history,
                new_touching[r],
                new_drive[r],
                bit_rows,
                outcome,
            )
            # the block's position as the single run writes it (a Batch has no drill line)
            line_speed, line_position, _ = line_step(slots[r], dt)
            commit_block(
                slots[r], model.top_axial, Q[r], V[r], modes.axial, line_speed, line_position
            )
        # The nodal fields of the rows that took the step (the integrator module docstring):
        # advanced, or projected afresh after every REPROJECT_STEPS-th step, each in one product.
        fresh = np.zeros(m, dtype=np.bool_)
        advanced = np.zeros(m, dtype=np.bool_)
        for j in range(m):
            r = live[j]
            fresh[j] = not failed[r] and counters[r, STEPS] % REPROJECT_STEPS == 0
            advanced[j] = not failed[r] and not fresh[j]
        moved = np.flatnonzero(advanced)
        if moved.size:
            project_rows(qk, moved, modes, gathered, shifted, work)
        for i in range(moved.size):
            j = moved[i]
            row = fields[live[j]]
            newmark_commit(row[0], row[1], row[2], shifted[i], nd_vh[j], newmark, dt)
        rows = live[fresh]
        if rows.size:
            projected = nodal_rows(np.vstack((Q[rows], V[rows], A[rows])), modes)
            for j in range(rows.size):
                for k in range(3):
                    fields[rows[j], k] = projected[k * rows.size + j]
        if stop:
            return n + 1
    return n_steps


@njit(cache=True)
def project_rows(x, rows, modes, gathered, nodal, work):
    """nodal[i] = the nodal fields of x[rows[i]] (``projection.nodal_rows_into``), by way of the
    scratch ``gathered`` (as many rows as x) and ``work`` (``projection.scratch`` as large)."""
    k = rows.size
    for i in range(k):
        gathered[i] = x[rows[i]]
    nodal_rows_into(gathered[:k], modes, nodal[:k], scratch_rows(work, k))
