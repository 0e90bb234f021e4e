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

import numpy as np
from numba import njit

from drillstring_ros.dynamics.element_forces import CONTRACT, nodal_forces

PAIR_TOLERANCE = 1e-12  # relative difference of the two planes' blocks left to round-off
DIAGONAL_TOLERANCE = 1e-14  # off-diagonal entries of a diagonal block relative to its largest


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


def paired_blocks(blocks: tuple) -> tuple:
    """Family blocks (axial, torsional, y, z) with the z block emptied when it equals the y
    block to ``PAIR_TOLERANCE`` relative to the largest entry, and the blocks diagonal to
    ``DIAGONAL_TOLERANCE`` held as their diagonal (module docstring)."""
    by, bz = blocks[2], blocks[3]
    scale = np.abs(by).max() if by.size else 0.0
    if by.shape == bz.shape and np.all(np.abs(by - bz) <= PAIR_TOLERANCE * scale):
        blocks = (*blocks[:3], np.zeros((0, 0)))
    return tuple(_diagonal_row(b) for b in blocks)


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
def block_rows(blocks, idx, x):
    """Each row of x (R, n) times a block-diagonal matrix held as ``paired_blocks``."""
    rows = x.shape[0]
    out = np.zeros(x.shape)
    _small_rows(blocks[0], idx[0], x, out)
    _small_rows(blocks[1], idx[1], x, out)
    iy, iz = idx[2], idx[3]
    if iy.size == 0:
        return out
    if blocks[2].shape[0] != iy.size:
        _scaled_rows(blocks[2], iy, x, out)
        _small_rows(blocks[3] if blocks[3].size else blocks[2][:, : iz.size], iz, x, out)
        return out
    if blocks[3].size == 0 and iz.size > 0:
        ny, nz = iy.size, iz.size
        stacked = np.zeros((2 * rows, ny))
        for r in range(rows):
            for k in range(ny):
                stacked[2 * r, k] = x[r, iy[k]]
            for k in range(nz):
                stacked[2 * r + 1, k] = x[r, iz[k]]
        prod = stacked @ blocks[2].T
        for r in range(rows):
            for k in range(ny):
                out[r, iy[k]] = prod[2 * r, k]
            for k in range(nz):
                out[r, iz[k]] = prod[2 * r + 1, k]
        return out
    out[:, iy] = np.ascontiguousarray(x[:, iy]) @ blocks[2].T
    if blocks[3].shape[0] != iz.size:
        _scaled_rows(blocks[3], iz, x, out)
    elif iz.size:
        out[:, iz] = np.ascontiguousarray(x[:, iz]) @ blocks[3].T
    return out


@njit(cache=True, fastmath=CONTRACT)
def modal_forces_rows(q, v, acc, fam, packed, sections, contact, flags, work, touching):
    """Reduced nonlinear forces (R, n) of the rows of q, v, acc; ``touching`` (R, n_nodes) is
    overwritten. ``fam`` the ``forces.ModalFamilies``, ``work`` its scratch arrays, as plain
    tuples."""
    ia, it, iy, iz, phia, phit, phil, sign = fam
    fa, ft, fy, fz = work
    rows, n = q.shape
    n_nodes = phia.shape[0]
    ny, nz = iy.size, iz.size
    # Lateral nodal fields of every row: columns 6 r + (0, 1, 2) the xy plane's displacement,
    # velocity and acceleration, 6 r + (3, 4, 5) the xz plane's (rotations' sign unflipped).
    modal = np.zeros((ny, 6 * rows))
    for r in range(rows):
        for k in range(ny):
            modal[k, 6 * r] = q[r, iy[k]]
            modal[k, 6 * r + 1] = v[r, iy[k]]
            modal[k, 6 * r + 2] = acc[r, iy[k]]
        for k in range(nz):
            modal[k, 6 * r + 3] = q[r, iz[k]]
            modal[k, 6 * r + 4] = v[r, iz[k]]
            modal[k, 6 * r + 5] = acc[r, iz[k]]
    nodal = phil @ modal if ny else np.zeros((2 * n_nodes, 6 * rows))
    ua = np.empty(n_nodes)
    ut = np.empty((n_nodes, 3))
    uy = np.empty((2 * n_nodes, 3))
    uz = np.empty((2 * n_nodes, 3))
    back = np.empty((2 * n_nodes, 2 * rows))
    f = np.zeros((rows, n))
    for r in range(rows):
        for i in range(n_nodes):
            s = 0.0
            for k in range(ia.size):
                s += phia[i, k] * q[r, ia[k]]
            ua[i] = s
            s0 = s1 = s2 = 0.0
            for k in range(it.size):
                p = phit[i, k]
                s0 += p * q[r, it[k]]
                s1 += p * v[r, it[k]]
                s2 += p * acc[r, it[k]]
            ut[i, 0] = s0
            ut[i, 1] = s1
            ut[i, 2] = s2
        for i in range(2 * n_nodes):
            for c in range(3):
                uy[i, c] = nodal[i, 6 * r + c]
                uz[i, c] = sign[i] * nodal[i, 6 * r + 3 + c]
        nodal_forces(ua, ut, uy, uz, packed, sections, contact, flags, work, touching[r])
        for i in range(2 * n_nodes):
            back[i, 2 * r] = fy[i]
            back[i, 2 * r + 1] = sign[i] * fz[i]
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
        lateral = phil.T @ back
        for r in range(rows):
            for k in range(ny):
                f[r, iy[k]] = lateral[k, 2 * r]
            for k in range(nz):
                f[r, iz[k]] = lateral[k, 2 * r + 1]
    return f


@njit(cache=True)
def modal_forces(q, v, acc, fam, packed, sections, contact, flags, work, touching):
    """Reduced nonlinear force (n,) of one realization (``modal_forces_rows`` with R = 1)."""
    f = modal_forces_rows(
        q.reshape(1, -1),
        v.reshape(1, -1),
        acc.reshape(1, -1),
        fam,
        packed,
        sections,
        contact,
        flags,
        work,
        touching.reshape(1, -1),
    )
    return f[0]
