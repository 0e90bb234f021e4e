"""The element kernels of the nonlinear forces (compiled): nodal forces from nodal fields at the
Gauss points, and the higher-order strain energy (``forces`` module docstring: the terms).

The element loop of the forces is C (``element_kernel.c``, in the package's library of C loops,
``native``): four Gauss points per 4-wide vector of doubles, which LLVM does not
make of this loop in numba; numba calls it by its symbol, so its callers stay in numba's cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillstring_ros.dynamics.forces.native import c_sincos, element_loop

# Rows of the section constants ``consts`` (n_rows, n_el); row STRAIN + g is u_S' at point g.
YOUNG, AREA, INERTIA, POLAR, QUARTIC, DENSITY, STRAIN = range(7)
# Entries of the physics switches ``flags``.
FINITE_STRAIN, GYROSCOPIC, IMPACTS = range(3)
# Rows of a chunk of the packed shape table (``pack_tables``), each LANES Gauss points wide:
# the element rows of u', θx, θx', v', θz, θz', w', θy, θy' (2, 2, 2, then 4 each), the weights
# and u_S'. The C kernel's enum lists the same rows.
LANES = 4
PACKED_ROWS = (2, 2, 2, 4, 4, 4, 4, 4, 4)
WEIGHT_ROW, STRAIN_ROW, N_PACKED_ROWS = 30, 31, 32
SINCOS_LIMIT = 1.0e6  # rad; beyond it the kernel's sin and cos are libm's (element_kernel.c)
# The kernels below let LLVM fuse a product and a sum into one fused multiply-add (one rounding
# instead of two; 14 % faster here); they reorder no sum.
CONTRACT = {'contract'}


def pack_tables(tab, weights: np.ndarray, strain: np.ndarray) -> np.ndarray:
    """The shape tables (``forces.ShapeTables``, each (n_el, n_g, k)), the weights (n_el, n_g;
    m) and u_S' (n_el, n_g) in chunks of LANES Gauss points, (n_el, n_chunk, N_PACKED_ROWS,
    LANES); the points past n_g have zero rows and weight."""
    n_el, n_g = weights.shape
    n_chunk = -(-n_g // LANES)
    packed = np.zeros((n_el, n_chunk * LANES, N_PACKED_ROWS))
    row = 0
    for table, k in zip(tab, PACKED_ROWS, strict=True):
        packed[:, :n_g, row : row + k] = table
        row += k
    packed[:, :n_g, WEIGHT_ROW] = weights
    packed[:, :n_g, STRAIN_ROW] = strain
    chunks = packed.reshape(n_el, n_chunk, LANES, N_PACKED_ROWS)
    return np.ascontiguousarray(chunks.transpose(0, 1, 3, 2))


@njit(cache=True)
def sincos(x, sn, cs):
    """sn, cs (overwritten) = sin x, cos x of the contiguous array x (rad), as the element kernel
    computes them (element_kernel.c: fdlibm's reduction and polynomials in 4-wide vectors,
    within an ulp of libm; libm beyond SINCOS_LIMIT)."""
    c_sincos(x.size, x.ctypes, sn.ctypes, cs.ctypes)


@njit(cache=True, fastmath=CONTRACT)
def nodal_forces(d, vel, acc, tables, touching):
    """Nodal nonlinear forces from the nodal displacement, velocity and acceleration fields d,
    vel, acc (``projection.nodal_rows`` layout, contiguous (6 n_nodes,) each: u, θx, then the
    interleaved (v, θz) and (w, θy)), with the ``forces.ForceTables`` ``tables``: its
    ``packed`` tables (``pack_tables``), ``sections`` (n_el, 6) the section constants
    YOUNG..DENSITY by element and its ``contact`` law. Outputs ``tables.work`` (the nodal
    forces by family: n_nodes axial and torsional, 2 n_nodes per lateral plane) and touching
    (n_nodes,) are overwritten.
    """
    contact, flags, out = tables.contact, tables.flags, tables.work
    gap, radius, lat_free = contact.gap, contact.radius, contact.lat_free
    k_ip, mu, eps = contact.stiffness, contact.friction, contact.smoothing_speed
    packed, sections = tables.packed, tables.sections
    fa, ft, fy, fz = out.axial, out.torsional, out.lateral_y, out.lateral_z
    impacts = flags[IMPACTS]
    fa[:] = 0.0
    ft[:] = 0.0
    fy[:] = 0.0
    fz[:] = 0.0
    if flags[FINITE_STRAIN] or flags[GYROSCOPIC]:
        element_loop(
            packed.shape[0],
            packed.shape[1],
            packed.ctypes,
            sections.ctypes,
            d.ctypes,
            vel.ctypes,
            acc.ctypes,
            int(flags[FINITE_STRAIN]),
            int(flags[GYROSCOPIC]),
            fa.ctypes,
            ft.ctypes,
            fy.ctypes,
            fz.ctypes,
        )
    n = fa.size
    for i in range(n):
        touching[i] = False
        if not lat_free[i]:
            continue
        vy = d[2 * n + 2 * i]
        wz = d[4 * n + 2 * i]
        r = math.sqrt(vy * vy + wz * wz)
        pen = r - gap[i]
        if pen > 0.0:
            touching[i] = True
            if impacts:
                fn = k_ip * pen
                fy[2 * i] -= fn * vy / r
                fz[2 * i] -= fn * wz / r
                txd = vel[n + i]
                ft[i] -= mu * fn * radius[i] * txd / math.sqrt(txd * txd + eps * eps)


@njit(cache=True, fastmath=CONTRACT)
def strain_energy(q, modes, tab, consts, wts):
    """Higher-order strain energy (J) of generalized displacement q (``modes`` the
    ``forces.ModalFamilies``, ``tab`` the ``forces.ShapeTables``)."""
    ia, it, iy, iz = modes.axial, modes.torsional, modes.lateral_y, modes.lateral_z
    phia, phit = modes.phi_axial, modes.phi_torsional
    phil, sign = modes.phi_lateral, modes.rotation_sign
    t_du, t_tx, t_dtx, t_dv, t_dtz = tab.du, tab.tx, tab.dtx, tab.dv, tab.dtz
    t_dw, t_dty = tab.dw, tab.dty
    ua = phia @ q[ia]
    ut = phit @ q[it]
    uy = phil @ q[iy]
    uz = sign * (np.ascontiguousarray(phil[:, : iz.size]) @ q[iz])
    total = 0.0
    n_el, n_g = wts.shape
    tx = np.empty((n_el, n_g))
    for e in range(n_el):
        for g in range(n_g):
            tx[e, g] = t_tx[e, g, 0] * ut[e] + t_tx[e, g, 1] * ut[e + 1]
    sn = np.empty((n_el, n_g))
    cs = np.empty((n_el, n_g))
    sincos(tx, sn, cs)
    for e in range(n_el):
        for g in range(n_g):
            du = t_du[e, g, 0] * ua[e] + t_du[e, g, 1] * ua[e + 1]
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
            s_t = dtz * (dv * sn[e, g] - dw * cs[e, g]) - dty * (dv * cs[e, g] + dw * sn[e, g])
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
