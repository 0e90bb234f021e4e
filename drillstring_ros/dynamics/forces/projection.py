"""Products of the reduced coordinates by family, on rows of realizations (compiled).

Every product here takes R rows (R, n) at once, the single run being R = 1, so that the linear
algebra of a row is the same whether it runs alone or in a batch. The two lateral planes share
their modes (``model.modal``: the xz-plane modes are the first n_z xy-plane modes with the
rotations' sign flipped), so the lateral products of both planes and all rows are one
matrix-matrix product against the xy-plane matrix: the z coordinates are padded with zeros to
n_y, and the z rotations' sign is flipped on the nodal side.

A block-diagonal reduced matrix is held as its family blocks (axial, torsional, lateral y,
lateral z); ``paired_blocks`` replaces an xz-plane block equal to the xy-plane one (to
round-off) by an empty array, which the products read as "the xy-plane block for both", and a
block diagonal to round-off (the reduced mass of mass-normalized modes) by its diagonal as one
row (1, k), which the products read as a scaling.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from drillstring_ros.dynamics.forces.element import CONTRACT, nodal_forces
from drillstring_ros.dynamics.forces.native import c_rows_product

PAIR_TOLERANCE = 1e-12  # relative difference of the two planes' blocks left to round-off
DIAGONAL_TOLERANCE = 1e-14  # off-diagonal entries of a diagonal block relative to its largest


class FamilyBlocks(NamedTuple):
    """A block-diagonal reduced matrix by mode family, as ``paired_blocks`` holds it."""

    axial: np.ndarray  # (n_a, n_a), or its diagonal (1, n_a)
    torsional: np.ndarray  # (n_t, n_t), or its diagonal (1, n_t)
    lateral_y: np.ndarray  # (n_y, n_y), or its diagonal (1, n_y)
    lateral_z: np.ndarray  # (n_z, n_z), its diagonal, or empty: the lateral_y block for both
    lateral_y_t: np.ndarray  # lateral_y transposed (contiguous) when held full, else empty
    lateral_z_t: np.ndarray  # lateral_z transposed (contiguous) when held full, else empty


class RowScratch(NamedTuple):
    """Scratch arrays of the ``*_into`` products of R rows, 2 per row (the lateral planes)."""

    planes: np.ndarray  # (2 R, n_y) lateral coordinates of both planes, zero past n_z
    products: np.ndarray  # (2 R, n_y) their products
    nodal: np.ndarray  # (2 R, 2 n_nodes) nodal lateral fields


def _diagonal_row(block: np.ndarray) -> np.ndarray:
    """A square block as its diagonal (1, k) when its off-diagonal entries are within
    ``DIAGONAL_TOLERANCE`` of its largest entry (module docstring), else the block itself."""
    if block.shape[0] < 2:
        return block
    diagonal = np.diag(block)
    scale = np.abs(block).max()
    if np.all(np.abs(block - np.diag(diagonal)) <= DIAGONAL_TOLERANCE * scale):
        return np.ascontiguousarray(diagonal.reshape(1, -1))
    return block


def paired_blocks(axial, torsional, lateral_y, lateral_z) -> FamilyBlocks:
    """The family blocks with the z block emptied when it equals the y block to
    ``PAIR_TOLERANCE`` relative to the largest entry, and the blocks diagonal to
    ``DIAGONAL_TOLERANCE`` held as their diagonal (module docstring); the lateral blocks held
    full are also held transposed (contiguous), for ``rows_product_into``."""
    scale = np.abs(lateral_y).max() if lateral_y.size else 0.0
    same = lateral_y.shape == lateral_z.shape
    if same and np.all(np.abs(lateral_y - lateral_z) <= PAIR_TOLERANCE * scale):
        lateral_z = np.zeros((0, 0))
    held_y, held_z = _diagonal_row(lateral_y), _diagonal_row(lateral_z)
    return FamilyBlocks(
        _diagonal_row(axial),
        _diagonal_row(torsional),
        held_y,
        held_z,
        _transposed(held_y, lateral_y),
        _transposed(held_z, lateral_z),
    )


def _transposed(held: np.ndarray, block: np.ndarray) -> np.ndarray:
    """``held`` transposed (contiguous) when it is the full square ``block``, else empty."""
    full = held.size > 0 and held.shape[0] == block.shape[0]
    return np.ascontiguousarray(held.T) if full else np.zeros((0, 0))


@njit(cache=True)
def rows_product_into(x, m, out):
    """out (c, k) = x (c, n) @ m (n, k) by the C loop (``rows_product.c``: each entry summed in
    the order of n, whatever the other rows, so a row is the same bits alone or in a batch; 4 x
    as fast as BLAS at 2 rows, 1.3-1.4 x at 16 and 32, as fast at 128)."""
    x = np.ascontiguousarray(x)
    m = np.ascontiguousarray(m)
    c_rows_product(x.shape[0], x.shape[1], m.shape[1], x.ctypes, m.ctypes, out.ctypes)


@njit(cache=True)
def scratch(rows, ny, n_nodes):
    """The scratch arrays of the ``*_into`` products of ``rows`` rows, 2 per row (the planes):
    the lateral coordinates of both planes stacked (n_y columns, zero past n_z), their products
    (n_y) and the nodal lateral fields (2 n_nodes)."""
    return RowScratch(
        np.zeros((2 * rows, ny)),
        np.empty((2 * rows, ny)),
        np.empty((2 * rows, 2 * n_nodes)),
    )


@njit(cache=True)
def scratch_rows(work, rows):
    """The part of a ``scratch`` for the first ``rows`` rows (views)."""
    return RowScratch(work.planes[: 2 * rows], work.products[: 2 * rows], work.nodal[: 2 * rows])


@njit(cache=True)
def _scaled_rows(diagonal, ix, x, out):
    """out[:, ix] = x[:, ix] * diagonal for a block held as its diagonal (1, k)."""
    for r in range(x.shape[0]):
        for i in range(ix.size):
            out[r, ix[i]] = diagonal[0, i] * x[r, ix[i]]


@njit(cache=True)
def _small_rows(block, ix, x, out):
    """out[:, ix] = x[:, ix] @ block.T for a small block, by loops."""
    if block.shape[0] != ix.size:
        _scaled_rows(block, ix, x, out)
        return
    for r in range(x.shape[0]):
        for i in range(ix.size):
            s = 0.0
            for k in range(ix.size):
                s += block[i, k] * x[r, ix[k]]
            out[r, ix[i]] = s


@njit(cache=True)
def _full_rows(block_t, ix, x, out, work):
    """out[:, ix] = x[:, ix] @ block.T for a full block (``block_t`` its transpose, contiguous)
    by the C loop, through the parts of the ``scratch`` ``work`` that hold no zeros."""
    rows, k = x.shape[0], ix.size
    xs = work.nodal.ravel()[: rows * k].reshape(rows, k)
    ps = work.products.ravel()[: rows * k].reshape(rows, k)
    for r in range(rows):
        for i in range(k):
            xs[r, i] = x[r, ix[i]]
    rows_product_into(xs, block_t, ps)
    for r in range(rows):
        for i in range(k):
            out[r, ix[i]] = ps[r, i]


@njit(cache=True)
def block_rows_into(matrix, modes, x, out, work):
    """out (R, n) = each row of x (R, n) times a block-diagonal matrix held as ``paired_blocks``
    (``modes`` the ``forces.ModalFamilies``: the coordinates of each family, ``work`` the
    ``scratch`` of R rows)."""
    rows = x.shape[0]
    _small_rows(matrix.axial, modes.axial, x, out)
    _small_rows(matrix.torsional, modes.torsional, x, out)
    iy, iz = modes.lateral_y, modes.lateral_z
    by, bz = matrix.lateral_y, matrix.lateral_z
    if iy.size == 0:
        return
    if by.shape[0] != iy.size:
        _scaled_rows(by, iy, x, out)
        _small_rows(bz if bz.size else by[:, : iz.size], iz, x, out)
        return
    if bz.size == 0 and iz.size > 0:
        ny, nz = iy.size, iz.size
        stacked, prod = work.planes, work.products  # rows 2 r, 2 r + 1: the planes of row r
        for r in range(rows):
            for k in range(ny):
                stacked[2 * r, k] = x[r, iy[k]]
            for k in range(nz):
                stacked[2 * r + 1, k] = x[r, iz[k]]
        rows_product_into(stacked, matrix.lateral_y_t, prod)
        for r in range(rows):
            for k in range(ny):
                out[r, iy[k]] = prod[2 * r, k]
            for k in range(nz):
                out[r, iz[k]] = prod[2 * r + 1, k]
        return
    _full_rows(matrix.lateral_y_t, iy, x, out, work)
    if bz.shape[0] != iz.size:
        _scaled_rows(bz, iz, x, out)
    elif iz.size:
        _full_rows(matrix.lateral_z_t, iz, x, out, work)


@njit(cache=True, fastmath=CONTRACT)
def nodal_rows_into(x, modes, out, work):
    """out (R, 6 n_nodes) = the nodal displacement fields of the rows of x (R, n): per row u, θx
    (n_nodes each), the xy plane's (v, θz) and the xz plane's (w, θy) interleaved (2 n_nodes
    each). ``modes`` the ``forces.ModalFamilies``, ``work`` the ``scratch`` of R rows."""
    ia, it, iy, iz = modes.axial, modes.torsional, modes.lateral_y, modes.lateral_z
    phia, phit, sign = modes.phi_axial, modes.phi_torsional, modes.rotation_sign
    rows = x.shape[0]
    n_nodes = phia.shape[0]
    ny, nz = iy.size, iz.size
    modal, nodal = work.planes, work.nodal  # row 2 r: row r's xy-plane coordinates, 2 r + 1 xz
    for r in range(rows):
        for k in range(ny):
            modal[2 * r, k] = x[r, iy[k]]
        for k in range(nz):
            modal[2 * r + 1, k] = x[r, iz[k]]
    rows_product_into(modal, modes.phi_lateral_t, nodal)
    for r in range(rows):
        for i in range(n_nodes):
            s = 0.0
            for k in range(ia.size):
                s += phia[i, k] * x[r, ia[k]]
            out[r, i] = s
            s = 0.0
            for k in range(it.size):
                s += phit[i, k] * x[r, it[k]]
            out[r, n_nodes + i] = s
        for i in range(2 * n_nodes):
            out[r, 2 * n_nodes + i] = nodal[2 * r, i]
            out[r, 4 * n_nodes + i] = sign[i] * nodal[2 * r + 1, i]


@njit(cache=True)
def nodal_rows(x, modes):
    """The nodal displacement fields (R, 6 n_nodes) of the rows of x (R, n) as a new array
    (``nodal_rows_into``)."""
    rows = x.shape[0]
    n_nodes = modes.phi_axial.shape[0]
    out = np.empty((rows, 6 * n_nodes))
    nodal_rows_into(x, modes, out, scratch(rows, modes.lateral_y.size, n_nodes))
    return out


@njit(cache=True)
def nodal_fields(q, v, a, modes):
    """The nodal fields (3, 6 n_nodes) of one realization's q, v, a (``nodal_rows``)."""
    return nodal_rows(np.vstack((q.reshape(1, -1), v.reshape(1, -1), a.reshape(1, -1))), modes)


@njit(cache=True, fastmath=CONTRACT)
def nodal_forces_rows_into(d, vel, acc, tables, touching, f, rows_work):
    """f (R, n) = the reduced nonlinear forces of nodal fields (``nodal_rows`` layout,
    (R, 6 n_nodes) each): displacement d, velocity vel, acceleration acc. ``touching``
    (R, n_nodes) is overwritten; ``tables`` the ``forces.ForceTables``, ``rows_work`` the
    ``scratch`` of R rows."""
    modes, out = tables.modes, tables.work
    ia, it, iy, iz = modes.axial, modes.torsional, modes.lateral_y, modes.lateral_z
    phia, phit, sign = modes.phi_axial, modes.phi_torsional, modes.rotation_sign
    fa, ft, fy, fz = out.axial, out.torsional, out.lateral_y, out.lateral_z
    rows = d.shape[0]
    n_nodes = phia.shape[0]
    ny, nz = iy.size, iz.size
    lateral, back = rows_work.products, rows_work.nodal  # back: (xy, xz) plane rows of each row
    for r in range(rows):
        dr = np.ascontiguousarray(d[r])  # (no copy of a row of a contiguous array)
        vr = np.ascontiguousarray(vel[r])
        ar = np.ascontiguousarray(acc[r])
        nodal_forces(dr, vr, ar, tables, touching[r])
        for i in range(2 * n_nodes):
            back[2 * r, i] = fy[i]
            back[2 * r + 1, i] = sign[i] * fz[i]
        for k in range(ia.size):
            s = 0.0
            for i in range(n_nodes):
                s += phia[i, k] * fa[i]
            f[r, ia[k]] = s
        for k in range(it.size):
            s = 0.0
            for i in range(n_nodes):
                s += phit[i, k] * ft[i]
            f[r, it[k]] = s
    if ny:
        rows_product_into(back, modes.phi_lateral, lateral)
        for r in range(rows):
            for k in range(ny):
                f[r, iy[k]] = lateral[2 * r, k]
            for k in range(nz):
                f[r, iz[k]] = lateral[2 * r + 1, k]


@njit(cache=True)
def modal_forces_rows(q, v, acc, tables, touching):
    """Reduced nonlinear forces (R, n) of the rows of q, v, acc (their nodal fields by one
    ``nodal_rows``, then ``nodal_forces_rows_into``); ``touching`` (R, n_nodes) is
    overwritten."""
    rows = q.shape[0]
    modes = tables.modes
    fields = nodal_rows(np.vstack((q, v, acc)), modes)
    n = modes.axial.size + modes.torsional.size + modes.lateral_y.size + modes.lateral_z.size
    f = np.zeros((rows, n))
    rows_work = scratch(rows, modes.lateral_y.size, modes.phi_axial.shape[0])
    d, vel, a = fields[:rows], fields[rows : 2 * rows], fields[2 * rows :]
    nodal_forces_rows_into(d, vel, a, tables, touching, f, rows_work)
    return f
