"""The C element loop (element_kernel.c, called by element_forces.nodal_forces) against a numpy
transcription of the terms of the forces module docstring, with 2 to 5 Gauss points (the 4-wide
chunks of the kernel padded) and large twists (test_element_sincos: the sin and cos)."""

from __future__ import annotations

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.dynamics.forces.element import nodal_forces
from drillstring_ros.dynamics.forces.nonlinear import NodalForces


def reference(forces, ua, ut, uy, uz) -> tuple[np.ndarray, ...]:
    """fa, ft, fy, fz of the finite-strain and gyroscopic terms, by numpy."""
    tab, wts, consts = forces.tab, forces.weights, forces.consts
    e = np.arange(wts.shape[0])
    rows = 2 * e[:, None] + np.arange(4)

    def axial(t, x):
        return t[:, :, 0] * x[e, None] + t[:, :, 1] * x[e + 1, None]

    def lateral(t, x):
        return np.einsum('egj,ej->eg', t, x[rows])

    du = axial(tab.du, ua)
    tx, dtx = axial(tab.tx, ut[:, 0]), axial(tab.dtx, ut[:, 0])
    txd, txdd = axial(tab.tx, ut[:, 1]), axial(tab.tx, ut[:, 2])
    dv, tz, dtz = lateral(tab.dv, uy[:, 0]), lateral(tab.tz, uy[:, 0]), lateral(tab.dtz, uy[:, 0])
    tzd, tzdd = lateral(tab.tz, uy[:, 1]), lateral(tab.tz, uy[:, 2])
    dw, ty, dty = lateral(tab.dw, uz[:, 0]), lateral(tab.ty, uz[:, 0]), lateral(tab.dty, uz[:, 0])
    tyd, tydd = lateral(tab.ty, uz[:, 1]), lateral(tab.ty, uz[:, 2])
    em, a, ii, ip, i4, rho = (consts[k][:, None] for k in range(6))
    us = consts[6:].T
    sn, cs = np.sin(tx), np.cos(tx)
    p = dv**2 + dw**2
    vs, vc = dv * sn - dw * cs, dv * cs + dw * sn
    g_du = em * (a * p / 2 + ip * dtx**2 / 2)
    g_tx = em * ii * dtx * (dtz * vc + dty * vs)
    g_dtx = em * (ip * dtx * (us + du + p) + i4 * dtx**3 / 2 + ii * (dtz * vs - dty * vc))
    stretch = a * du + a * p / 2 + ip * dtx**2
    g_dv = em * (stretch * dv + ii * dtx * (dtz * sn - dty * cs))
    g_dw = em * (stretch * dw - ii * dtx * (dtz * cs + dty * sn))
    g_dtz, g_dty = em * ii * dtx * vs, -em * ii * dtx * vc
    h_tx = -rho * ip * (tz * tydd - ty * tzdd) / 2
    h_ty = -rho * ip * (txd * tzd + txdd * tz / 2)
    h_tz = rho * ip * (txd * tyd + txdd * ty / 2)

    def gather(terms, n, local):
        out = np.zeros(n)
        for coef, t in terms:
            np.add.at(out, local, np.einsum('eg,egk->ek', wts * coef, t))
        return out

    n = ua.size
    pair = e[:, None] + np.arange(2)
    fa = gather([(-g_du, tab.du)], n, pair)
    ft = gather([(h_tx - g_tx, tab.tx), (-g_dtx, tab.dtx)], n, pair)
    fy = gather([(-g_dv, tab.dv), (h_tz, tab.tz), (-g_dtz, tab.dtz)], 2 * n, rows)
    fz = gather([(-g_dw, tab.dw), (h_ty, tab.ty), (-g_dty, tab.dty)], 2 * n, rows)
    return fa, ft, fy, fz


def kernel(forces, ua, ut, uy, uz) -> tuple[np.ndarray, ...]:
    """fa, ft, fy, fz of nodal_forces (the finite-strain and gyroscopic terms, no contact), its
    fields laid out as projection.nodal_rows does (u, θx, (v, θz), (w, θy))."""
    flags = np.array([True, True, False])
    out = NodalForces(*(np.zeros_like(w) for w in forces.work))
    tables = forces.tables._replace(flags=flags, work=out)
    touching = np.zeros(ua.size, dtype=np.bool_)
    d, vel, acc = (np.concatenate([ua * (c == 0), ut[:, c], uy[:, c], uz[:, c]]) for c in range(3))
    nodal_forces(d, vel, acc, tables, touching)
    return out


def fields(n: int, twist: float, seed: int) -> tuple[np.ndarray, ...]:
    """Random nodal fields of drilling magnitudes (m, rad, their rates) on n nodes."""
    rng = np.random.default_rng(seed)
    ua = rng.normal(scale=1e-3, size=n)
    ut = rng.normal(scale=[0.5, 10.0, 100.0], size=(n, 3))
    ut[:, 0] += twist + np.linspace(0.0, 30.0, n)
    lateral = np.array([[2e-2, 0.5, 20.0], [1e-3, 5e-2, 1.0]] * n)
    uy = rng.normal(size=(2 * n, 3)) * lateral
    uz = rng.normal(size=(2 * n, 3)) * lateral
    return ua, ut, uy, uz


@pytest.mark.parametrize(('gauss_points', 'twist'), [(4, 0.0), (2, 0.0), (3, 40.0), (5, 2000.0)])
def test_element_loop_matches_numpy(gauss_points: int, twist: float) -> None:
    cfg = replace(ds.load_config(), discretization={'gauss_points': gauss_points})
    forces = ds.Simulator(cfg).forces
    assert forces.weights.shape[1] == gauss_points
    values = fields(forces.weights.shape[0] + 1, twist, seed=gauss_points)
    # round-off, and the twist's own rounding in sin and cos (an ulp of |θx| rad): the kernel
    # fuses the products of θx at the points, numpy does not
    tolerance = 1e-13 * (1.0 + np.abs(values[1][:, 0]).max())
    for got, want in zip(kernel(forces, *values), reference(forces, *values), strict=True):
        scale = np.abs(want).max()
        assert scale > 0.0
        np.testing.assert_allclose(got, want, rtol=0.0, atol=tolerance * scale)
