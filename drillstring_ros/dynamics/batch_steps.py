"""The step loop of ``integrator.run_steps`` on a batch of realizations (compiled).

The rows of Q, V, A (R, n) are R realizations of one model that differ only in their bit-rock
germ. Per step, the linear products of all rows (history, modal <-> nodal projections, the
constrained solve) are matrix-matrix products; the element kernel, the bit law (with its stall
Newton) and the fixed-point bookkeeping run per row, each row with its own iteration count: a
row whose fixed point has stopped is frozen and leaves the products. A row therefore depends on
the others only through the round-off of a matrix-matrix product against a matrix-vector one.
The rows' nodal fields are advanced with them, as in ``run_steps``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from drillstring_ros.dynamics.bitrock import GermEntries
from drillstring_ros.dynamics.projection import block_rows, nodal_forces_rows, nodal_rows
from drillstring_ros.dynamics.state import (
    BIT_CONTACT,
    BIT_SPEED_GUESS,
    CONTRACTION,
    HOLE,
    LAST_RAW_WOB,
    MEAN_WOB_GUESS,
    STEPS,
    UNMEASURED_STEPS,
)
from drillstring_ros.dynamics.step_parts import (
    REPROJECT_STEPS,
    ROTATION,
    _bit_forces,
    accepted,
    all_finite,
    begin_step,
    commit_step,
    newmark_commit,
    newmark_predictor,
    newmark_rates,
    same_flags,
)


@njit(cache=True, nogil=True)
def run_batch_steps(
    n_steps,
    dt,
    Q,
    V,
    A,
    fields,
    state,
    counters,
    touching,
    drive,
    failed,
    Mr_b,
    Cr_b,
    idx,
    bit_modes,
    top_modes,
    coef,
    P_b,
    c,
    PB,
    Wb,
    r_top,
    max_accel,
    drive_params,
    wob_rate,
    law_p,
    germs,
    tol,
    max_iter,
    force_args,
):
    """Advance the rows r with ``failed[r]`` False by up to ``n_steps`` steps of dt, in place.

    Arguments as ``integrator.run_steps``, one row per realization: Q, V, A (R, n), state
    (R, N_STATE), counters (R, N_COUNTERS), touching (R, n_nodes), drive (R, k), fields
    (R, 3, 6 n_nodes) the nodal fields of each row's q, v, a; ``germs``
    (R, 3) the germ entries (g11, g12, g22). A row whose step fails (no convergence, bit solve
    failure) gets ``failed[r]`` True and stays at its last good step; the call then returns
    after that step. Returns the number of steps taken by the rows that did not fail.
    """
    a0, a1, beta, gamma, top_stiffness = coef  # NewmarkCoefficients
    bit_rows = np.ascontiguousarray(bit_modes.T)
    nq = Q.shape[1]
    new_touching = np.zeros(touching.shape, dtype=np.bool_)
    new_drive = drive.copy()
    fam = force_args[0]
    nf = fields.shape[2]
    for n in range(n_steps):
        live = np.flatnonzero(~failed)
        m = live.size
        if m == 0:
            return n
        q = Q[live]
        v = V[live]
        a = A[live]
        theta = np.empty(m)
        begun = np.empty((m, 2))  # top speed, static WOB
        for j in range(m):
            r = live[j]
            begun[j, 0], begun[j, 1], theta[j] = begin_step(
                state[r], drive[r], new_drive[r], drive_params, max_accel, wob_rate, dt
            )
        vel_history = (1.0 - gamma / beta) * v + dt * (1.0 - gamma / (2.0 * beta)) * a
        history = block_rows(Mr_b, idx, a0 * q + v / (beta * dt) + (0.5 / beta - 1.0) * a)
        history += block_rows(Cr_b, idx, a1 * q - vel_history)
        qk = q + dt * v + 0.5 * dt * dt * a
        nd_k = np.empty((m, nf))  # of the iterates, and of vel_history
        nd_vh = np.empty((m, nf))
        for j in range(m):
            row = fields[live[j]]  # its q, v, a fields
            newmark_predictor(row[0], row[1], row[2], coef, dt, nd_k[j], nd_vh[j])
        bit_disp_start = q @ bit_modes
        bit_vel_history = vel_history @ bit_modes
        rhs = history.copy()
        bit_force = np.zeros((m, 2))
        # Per row: mode, speed guess, WOB guess, WOB, TOB, raw WOB, contraction, last change.
        fp = np.zeros((m, 8))
        unmeasured = np.empty(m, dtype=np.int64)
        iters = np.zeros(m, dtype=np.int64)
        going = np.ones(m, dtype=np.bool_)
        done = np.zeros(m, dtype=np.bool_)
        for j in range(m):
            st = state[live[j]]
            fp[j, 0] = st[BIT_CONTACT]
            fp[j, 1] = st[BIT_SPEED_GUESS]
            fp[j, 2] = st[MEAN_WOB_GUESS]
            fp[j, 6] = st[CONTRACTION]
            unmeasured[j] = counters[live[j], UNMEASURED_STEPS]
        for it in range(max_iter):
            act = np.flatnonzero(going)
            if act.size == 0:
                break
            # the nodal fields of the active rows' iterate, velocity and acceleration
            dk = np.empty((act.size, nf))
            dvk = np.empty((act.size, nf))
            dak = np.empty((act.size, nf))
            for i in range(act.size):
                j = act[i]
                row = fields[live[j]]
                dk[i] = nd_k[j]
                newmark_rates(nd_k[j], row[0], row[1], row[2], nd_vh[j], coef, dt, dvk[i], dak[i])
            nt = np.zeros((act.size, touching.shape[1]), dtype=np.bool_)
            rhs_a = nodal_forces_rows(dk, dvk, dak, *force_args, nt)
            for i in range(act.size):
                for k in range(nq):
                    rhs_a[i, k] += history[act[i], k]
            qf = block_rows(P_b, idx, rhs_a)  # then + theta c: without the bit forces
            bit_disp_free = np.zeros((act.size, 2))
            for i in range(act.size):
                th = theta[act[i]]
                for k in range(nq):
                    x = qf[i, k] + th * c[k]
                    qf[i, k] = x
                    bit_disp_free[i, 0] += bit_modes[k, 0] * x
                    bit_disp_free[i, 1] += bit_modes[k, 1] * x
            solved = np.zeros(act.size, dtype=np.bool_)
            for i in range(act.size):
                j = act[i]
                r = live[j]
                st = state[r]
                bit_speed_free = a1 * (bit_disp_free[i] - bit_disp_start[j]) + bit_vel_history[j]
                ok, force_u, torque, wob, tob, now_mode, w_next, wob_next, wob_raw = _bit_forces(
                    bit_speed_free,
                    bit_disp_free[i],
                    Wb,
                    a1,
                    st[BIT_CONTACT],
                    st[HOLE],
                    begun[j, 1],
                    law_p,
                    GermEntries(germs[r, 0], germs[r, 1], germs[r, 2]),
                    fp[j, 1],
                    fp[j, 2],
                    st[LAST_RAW_WOB],
                )
                iters[j] = it + 1
                going[j] = ok
                solved[i] = ok
                if ok:
                    fp[j, 0], fp[j, 1], fp[j, 2] = now_mode, w_next, wob_next
                    fp[j, 3], fp[j, 4], fp[j, 5] = wob, tob, wob_raw
                    bit_force[j, 0] = force_u
                    bit_force[j, ROTATION] = torque
            for i in range(act.size):
                if not solved[i]:
                    continue
                j = act[i]
                r = live[j]
                f_u, f_t = bit_force[j, 0], bit_force[j, ROTATION]
                change = 0.0
                scale = 0.0
                for k in range(nq):
                    x = qf[i, k] + PB[k, 0] * f_u + PB[k, ROTATION] * f_t
                    change += (x - qk[j, k]) ** 2
                    scale += (x - q[j, k]) ** 2
                    qk[j, k] = x
                change = np.sqrt(change)
                scale = np.sqrt(scale) + 1e-300
                rhs[j] = rhs_a[i]
                new_touching[r] = nt[i]
                converged, fp[j, 6], unmeasured[j] = accepted(
                    it,
                    change,
                    scale,
                    fp[j, 7],
                    fp[j, 6],
                    unmeasured[j],
                    tol,
                    fp[j, 0] == state[r, BIT_CONTACT] and same_flags(nt[i], touching[r]),
                )
                if converged:
                    going[j] = False
                    done[j] = True
                fp[j, 7] = change
            again = np.flatnonzero(going)  # the next iteration's nodal fields
            if again.size:
                nd_k[again] = nodal_rows(qk[again], fam)
        stop = False
        for j in range(m):
            r = live[j]
            if not done[j] or not all_finite(qk[j]):
                failed[r] = True
                stop = True
                continue
            mult = theta[j] * top_stiffness - r_top @ (rhs[j] + bit_modes @ bit_force[j])
            values = (
                theta[j],
                begun[j, 0],
                begun[j, 1],
                fp[j, 0],
                fp[j, 1],
                fp[j, 6],
                fp[j, 2],
                fp[j, 3],
                fp[j, 5],
                fp[j, 4],
                mult,
            )
            commit_step(
                Q[r],
                V[r],
                A[r],
                qk[j],
                coef,
                dt,
                vel_history[j],
                touching[r],
                new_touching[r],
                state[r],
                counters[r],
                drive[r],
                new_drive[r],
                bit_rows,
                values,
                iters[j],
                unmeasured[j],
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
            shifted = nodal_rows(qk[moved], fam)
            for i in range(moved.size):
                j = moved[i]
                row = fields[live[j]]
                newmark_commit(row[0], row[1], row[2], shifted[i], nd_vh[j], coef, dt)
        rows = live[fresh]
        if rows.size:
            projected = nodal_rows(np.vstack((Q[rows], V[rows], A[rows])), fam)
            for j in range(rows.size):
                for k in range(3):
                    fields[rows[j], k] = projected[k * rows.size + j]
        if stop:
            return n + 1
    return n_steps
