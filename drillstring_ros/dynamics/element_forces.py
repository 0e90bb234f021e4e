"""The element kernels of the nonlinear forces (compiled): nodal forces from nodal fields at the
Gauss points, and the higher-order strain energy (``forces`` module docstring: the terms)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Rows of the section constants ``consts`` (n_rows, n_el); row STRAIN + g is u_S' at point g.
YOUNG, AREA, INERTIA, POLAR, QUARTIC, DENSITY, STRAIN = range(7)
# Entries of the physics switches ``flags``.
FINITE_STRAIN, GYROSCOPIC, IMPACTS = range(3)

# sin and cos by the reduction of fdlibm (x = n pi/2 + r, pi/2 split in a 33-bit head and its
# tail: n PIO2_1 is exact for |n| < 2^20) and its minimax polynomials on |r| <= pi/4 (kernel_sin,
# kernel_cos): within an ulp of libm, or 1e-20 absolute near the zeros (the reduction), in a
# loop LLVM vectorizes (libm calls stay scalar: 12 times faster). Beyond SINCOS_LIMIT rad, libm.
TWO_OVER_PI = 6.36619772367581382433e-01
PIO2_1 = 1.57079632673412561417e00
PIO2_1T = 6.07710050650619224932e-11
S1, S2, S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
S4, S5, S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
C1, C2, C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
C4, C5, C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11
SINCOS_LIMIT = 1.0e6  # rad
# The kernels below let LLVM fuse a product and a sum into one fused multiply-add (one rounding
# instead of two; 14 % faster here); they reorder no sum. sincos keeps its exact arithmetic.
CONTRACT = {'contract'}


@njit(cache=True)
def sincos(x, sn, cs):
    """sn, cs (overwritten) = sin x, cos x of the flat array x (rad)."""
    if np.abs(x).max() > SINCOS_LIMIT:
        for i in range(x.size):
            sn[i] = math.sin(x[i])
            cs[i] = math.cos(x[i])
        return
    for i in range(x.size):
        xi = x[i]
        n = math.floor(xi * TWO_OVER_PI + 0.5)
        r = (xi - n * PIO2_1) - n * PIO2_1T
        z = r * r
        s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))))
        hz = 0.5 * z
        w = 1.0 - hz
        c = w + (
            ((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))))
        )
        quadrant = int(n) & 3
        odd = quadrant & 1
        a = c if odd else s
        b = s if odd else c
        sn[i] = -a if quadrant & 2 else a
        cs[i] = -b if quadrant == 1 or quadrant == 2 else b


@njit(cache=True, fastmath=CONTRACT)
def nodal_forces(ua, ut, uy, uz, tab, consts, wts, contact, flags, out, touching):
    """Nodal nonlinear forces from nodal fields (columns: displacement, velocity, acceleration).

    ua (n_nodes,) the axial displacement (its rates enter no term); ut (n_nodes, 3); uy, uz
    (2 n_nodes, 3) interleaved (v, θz) and (w, θy). ``tab`` is a
    ``ShapeTables``, ``contact`` a ``ContactLaw``, both as plain tuples. Outputs ``out`` =
    (fa, ft (n_nodes,), fy, fz (2 n_nodes,)) and touching (n_nodes,) are overwritten.
    """
    t_du, t_tx, t_dtx, t_dv, t_tz, t_dtz, t_dw, t_ty, t_dty = tab
    gap, radius, lat_free, k_ip, mu, eps = contact
    fa, ft, fy, fz = out
    finite_strain, gyroscopic = flags[FINITE_STRAIN], flags[GYROSCOPIC]
    impacts = flags[IMPACTS]
    fa[:] = 0.0
    ft[:] = 0.0
    fy[:] = 0.0
    fz[:] = 0.0
    n_el, n_g = wts.shape
    # sin and cos of the twist first, in one vectorized loop (``sincos``).
    sn_g = np.empty((n_el, n_g))
    cs_g = np.empty((n_el, n_g))
    if finite_strain:
        tx_g = np.empty((n_el, n_g))
        for e in range(n_el):
            for g in range(n_g):
                tx_g[e, g] = t_tx[e, g, 0] * ut[e, 0] + t_tx[e, g, 1] * ut[e + 1, 0]
        sincos(tx_g.reshape(-1), sn_g.reshape(-1), cs_g.reshape(-1))
    if finite_strain or gyroscopic:
        for e in range(n_el):
            for g in range(n_g):
                du = t_du[e, g, 0] * ua[e] + t_du[e, g, 1] * ua[e + 1]
                dtx = t_dtx[e, g, 0] * ut[e, 0] + t_dtx[e, g, 1] * ut[e + 1, 0]
                txd = t_tx[e, g, 0] * ut[e, 1] + t_tx[e, g, 1] * ut[e + 1, 1]
                txdd = t_tx[e, g, 0] * ut[e, 2] + t_tx[e, g, 1] * ut[e + 1, 2]
                dv = tz = dtz = tzd = tzdd = 0.0
                dw = ty = dty = tyd = tydd = 0.0
                for j in range(4):
                    r = 2 * e + j
                    dv += t_dv[e, g, j] * uy[r, 0]
                    tz += t_tz[e, g, j] * uy[r, 0]
                    dtz += t_dtz[e, g, j] * uy[r, 0]
                    tzd += t_tz[e, g, j] * uy[r, 1]
                    tzdd += t_tz[e, g, j] * uy[r, 2]
                    dw += t_dw[e, g, j] * uz[r, 0]
                    ty += t_ty[e, g, j] * uz[r, 0]
                    dty += t_dty[e, g, j] * uz[r, 0]
                    tyd += t_ty[e, g, j] * uz[r, 1]
                    tydd += t_ty[e, g, j] * uz[r, 2]
                em = consts[YOUNG, e]
                a = consts[AREA, e]
                ii = consts[INERTIA, e]
                ip = consts[POLAR, e]
                i4 = consts[QUARTIC, e]
                wgt = wts[e, g]
                g_du = g_tx = g_dtx = g_dv = g_dtz = g_dw = g_dty = 0.0
                h_tx = h_ty = h_tz = 0.0
                if finite_strain:
                    sn = sn_g[e, g]
                    cs = cs_g[e, g]
                    p = dv * dv + dw * dw
                    s_t = dtz * (dv * sn - dw * cs) - dty * (dv * cs + dw * sn)
                    dtx2 = dtx * dtx
                    us = consts[STRAIN + g, e]
                    g_du = em * (0.5 * a * p + 0.5 * ip * dtx2)
                    g_tx = em * ii * dtx * (dtz * (dv * cs + dw * sn) + dty * (dv * sn - dw * cs))
                    g_dtx = em * (
                        ip * dtx * (us + du) + ip * dtx * p + 0.5 * i4 * dtx2 * dtx + ii * s_t
                    )
                    g_dv = em * (
                        a * du * dv
                        + 0.5 * a * p * dv
                        + ip * dtx2 * dv
                        + ii * dtx * (dtz * sn - dty * cs)
                    )
                    g_dtz = em * ii * dtx * (dv * sn - dw * cs)
                    g_dw = em * (
                        a * du * dw
                        + 0.5 * a * p * dw
                        + ip * dtx2 * dw
                        - ii * dtx * (dtz * cs + dty * sn)
                    )
                    g_dty = -em * ii * dtx * (dv * cs + dw * sn)
                if gyroscopic:
                    rip = consts[DENSITY, e] * ip
                    h_tx = -0.5 * rip * (tz * tydd - ty * tzdd)
                    h_ty = -rip * (txd * tzd + 0.5 * txdd * tz)
                    h_tz = rip * (txd * tyd + 0.5 * txdd * ty)
                for k in range(2):
                    fa[e + k] -= wgt * g_du * t_du[e, g, k]
                    ft[e + k] += wgt * ((h_tx - g_tx) * t_tx[e, g, k] - g_dtx * t_dtx[e, g, k])
                for j in range(4):
                    r = 2 * e + j
                    fy[r] += wgt * (
                        -g_dv * t_dv[e, g, j] + h_tz * t_tz[e, g, j] - g_dtz * t_dtz[e, g, j]
                    )
                    fz[r] += wgt * (
                        -g_dw * t_dw[e, g, j] + h_ty * t_ty[e, g, j] - g_dty * t_dty[e, g, j]
                    )
    for i in range(ua.shape[0]):
        touching[i] = False
        if not lat_free[i]:
            continue
        vy = uy[2 * i, 0]
        wz = uz[2 * i, 0]
        r = math.sqrt(vy * vy + wz * wz)
        pen = r - gap[i]
        if pen > 0.0:
            touching[i] = True
            if impacts:
                fn = k_ip * pen
                fy[2 * i] -= fn * vy / r
                fz[2 * i] -= fn * wz / r
                txd = ut[i, 1]
                ft[i] -= mu * fn * radius[i] * txd / math.sqrt(txd * txd + eps * eps)


@njit(cache=True, fastmath=CONTRACT)
def strain_energy(q, fam, tab, consts, wts):
    """Higher-order strain energy (J) of generalized displacement q (``fam``, ``tab`` plain
    tuples of ``forces.ModalFamilies``, ``forces.ShapeTables``)."""
    ia, it, iy, iz, phia, phit, phil, sign = fam
    t_du, t_tx, t_dtx, t_dv, t_tz, t_dtz, t_dw, t_ty, t_dty = tab
    ua = phia @ q[ia]
    ut = phit @ q[it]
    uy = phil @ q[iy]
    uz = sign * (np.ascontiguousarray(phil[:, : iz.size]) @ q[iz])
    total = 0.0
    n_el, n_g = wts.shape
    for e in range(n_el):
        for g in range(n_g):
            du = t_du[e, g, 0] * ua[e] + t_du[e, g, 1] * ua[e + 1]
            tx = t_tx[e, g, 0] * ut[e] + t_tx[e, g, 1] * ut[e + 1]
            dtx = t_dtx[e, g, 0] * ut[e] + t_dtx[e, g, 1] * ut[e + 1]
            dv = dtz = dw = dty = 0.0
            for j in range(4):
                dv += t_dv[e, g, j] * uy[2 * e + j]
                dtz += t_dtz[e, g, j] * uy[2 * e + j]
                dw += t_dw[e, g, j] * uz[2 * e + j]
                dty += t_dty[e, g, j] * uz[2 * e + j]
            em, a, ii, ip, i4 = (
                consts[YOUNG, e],
                consts[AREA, e],
                consts[INERTIA, e],
                consts[POLAR, e],
                consts[QUARTIC, e],
            )
            p = dv * dv + dw * dw
            s_t = dtz * (dv * math.sin(tx) - dw * math.cos(tx)) - dty * (
                dv * math.cos(tx) + dw * math.sin(tx)
            )
            dens = em * (
                0.5 * a * du * p
                + a * p * p / 8.0
                + 0.5 * ip * dtx * dtx * (consts[STRAIN + g, e] + du)
                + 0.5 * ip * dtx * dtx * p
                + i4 * dtx**4 / 8.0
                + ii * dtx * s_t
            )
            total += wts[e, g] * dens
    return total
