"""Nonlinear forces of eq. 10 in reduced coordinates: finite strain, gyroscopic, borehole contact.

Fields are evaluated at the Gauss points straight from the generalized coordinates with
precomputed modal operators (one dense product per family), the pointwise forces in a compiled
kernel, and projected back with the transposed operators.

- f_se: gradient of the higher-order strain energy U'_NL of DERIVATIONS.md section 3.3 with the
  prestress split: the E A/2 u_S' P part is the geometric stiffness K_g (linear, in K) and is
  not counted here; u_S' = N_eff / (E A).
- f_ke: gyroscopic coupling T'_NL = 1/2 rho Ip tx_dot (tz ty_dot - ty tz_dot) (section 3.4).
- f_ip: at every laterally free node, a radial spring k_ip (r - r_c) beyond the gap r_c and a
  rubbing torque -mu k_ip (r - r_c) Do/2 sgn(tx_dot), sgn smoothed as s / sqrt(s^2 + eps^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from drillstring_ros.config import Config

U, V, TZ, W, TY, TX = range(6)


@njit(cache=True)
def _pointwise(s, c, out_g, out_h, finite_strain, gyroscopic):
    """Per Gauss point generalized stresses.

    s rows: 0 du, 1 tx, 2 dtx, 3 dv, 4 tz, 5 dtz, 6 dw, 7 ty, 8 dty, 9 txd, 10 tzd, 11 tyd,
    12 txdd, 13 tzdd, 14 tydd. c rows: 0 E, 1 A, 2 I, 3 Ip, 4 I4, 5 rho, 6 uS'.
    out_g rows (dU'/ds): 0 du, 1 tx, 2 dtx, 3 dv, 4 dtz, 5 dw, 6 dty.
    out_h rows (kinetic forces): 0 tx, 1 ty, 2 tz.
    """
    n = s.shape[1]
    for i in range(n):
        du = s[0, i]
        tx = s[1, i]
        dtx = s[2, i]
        dv = s[3, i]
        tz = s[4, i]
        dtz = s[5, i]
        dw = s[6, i]
        ty = s[7, i]
        dty = s[8, i]
        e = c[0, i]
        a = c[1, i]
        ii = c[2, i]
        ip = c[3, i]
        i4 = c[4, i]
        if finite_strain:
            sn = math.sin(tx)
            cs = math.cos(tx)
            p = dv * dv + dw * dw
            s_t = dtz * (dv * sn - dw * cs) - dty * (dv * cs + dw * sn)
            dtx2 = dtx * dtx
            out_g[0, i] = e * (0.5 * a * p + 0.5 * ip * dtx2)
            out_g[1, i] = e * ii * dtx * (dtz * (dv * cs + dw * sn) + dty * (dv * sn - dw * cs))
            out_g[2, i] = e * (
                ip * dtx * (c[6, i] + du) + ip * dtx * p + 0.5 * i4 * dtx2 * dtx + ii * s_t
            )
            out_g[3, i] = e * (
                a * du * dv + 0.5 * a * p * dv + ip * dtx2 * dv + ii * dtx * (dtz * sn - dty * cs)
            )
            out_g[4, i] = e * ii * dtx * (dv * sn - dw * cs)
            out_g[5, i] = e * (
                a * du * dw + 0.5 * a * p * dw + ip * dtx2 * dw - ii * dtx * (dtz * cs + dty * sn)
            )
            out_g[6, i] = -e * ii * dtx * (dv * cs + dw * sn)
        else:
            for k in range(7):
                out_g[k, i] = 0.0
        if gyroscopic:
            rip = c[5, i] * ip
            txd = s[9, i]
            txdd = s[12, i]
            out_h[0, i] = -0.5 * rip * (tz * s[14, i] - ty * s[13, i])
            out_h[1, i] = -rip * (txd * s[10, i] + 0.5 * txdd * tz)
            out_h[2, i] = rip * (txd * s[11, i] + 0.5 * txdd * ty)
        else:
            out_h[0, i] = 0.0
            out_h[1, i] = 0.0
            out_h[2, i] = 0.0


@njit(cache=True)
def _strain_energy(s, c, w):
    """Higher-order strain energy (J) with the same quadrature (for consistency tests)."""
    total = 0.0
    for i in range(s.shape[1]):
        du, tx, dtx, dv, dtz, dw, dty = s[0, i], s[1, i], s[2, i], s[3, i], s[5, i], s[6, i], s[8, i]
        e, a, ii, ip, i4 = c[0, i], c[1, i], c[2, i], c[3, i], c[4, i]
        p = dv * dv + dw * dw
        s_t = dtz * (dv * math.sin(tx) - dw * math.cos(tx)) - dty * (
            dv * math.cos(tx) + dw * math.sin(tx)
        )
        u = e * (
            0.5 * a * du * p
            + a * p * p / 8.0
            + 0.5 * ip * dtx * dtx * (c[6, i] + du)
            + 0.5 * ip * dtx * dtx * p
            + i4 * dtx**4 / 8.0
            + ii * dtx * s_t
        )
        total += w[i] * u
    return total


def _columns(op: np.ndarray) -> np.ndarray:
    return np.flatnonzero(np.any(op != 0.0, axis=0))


@dataclass
class _Group:
    cols: np.ndarray  # generalized coordinates the group's fields depend on
    op: np.ndarray  # (k * n_gp, len(cols)) stacked field operators


class NonlinearForces:
    """Evaluates the reduced nonlinear force vector Phi^T f_NL(Phi q, Phi v, Phi a)."""

    def __init__(self, config: Config, basis) -> None:
        model = basis.model
        phi = basis.phi
        g = model.gauss
        n_el, n_g, _ = g.N['u'].shape
        self.n_gp = n_el * n_g
        self.weights = np.ascontiguousarray(g.weights.reshape(-1))
        self.n = phi.shape[1]
        pe = phi[g.dofs]  # (n_el, 12, n)

        def op(table, f):
            return np.einsum('egk,ekm->egm', table[f], pe).reshape(self.n_gp, self.n)

        fields = {
            'du': op(g.dN, 'u'), 'tx': op(g.N, 'tx'), 'dtx': op(g.dN, 'tx'),
            'dv': op(g.dN, 'v'), 'tz': op(g.N, 'tz'), 'dtz': op(g.dN, 'tz'),
            'dw': op(g.dN, 'w'), 'ty': op(g.N, 'ty'), 'dty': op(g.dN, 'ty'),
        }
        layout = {'a': ('du',), 't': ('tx', 'dtx'), 'y': ('dv', 'tz', 'dtz'),
                  'z': ('dw', 'ty', 'dty')}
        self.groups = {}
        for name, names in layout.items():
            stacked = np.vstack([fields[f] for f in names])
            cols = _columns(stacked)
            self.groups[name] = _Group(cols, np.ascontiguousarray(stacked[:, cols]))

        def per_gp(v):
            return np.repeat(np.asarray(v, dtype=float), n_g)

        e = per_gp(model.E)
        a = per_gp(model.A)
        self.consts = np.ascontiguousarray(
            np.vstack([
                e, a, per_gp(model.I), per_gp(model.Ip), per_gp(model.I4), per_gp(model.rho),
                model.tension.reshape(-1) / (e * a),
            ])
        )
        phys = config.physics
        self.finite_strain = bool(phys.finite_strain and phys.lateral)
        self.gyroscopic = bool(phys.gyroscopic and phys.lateral)
        self.active = self.finite_strain or self.gyroscopic
        self._s = np.zeros((15, self.n_gp))
        self._g = np.zeros((7, self.n_gp))
        self._h = np.zeros((3, self.n_gp))

        # Contact at the laterally free nodes.
        n_nodes = len(model.x)
        free_nodes = np.array([model.free[6 * i + V] for i in range(n_nodes)])
        self._free_node = free_nodes
        self.impacts = bool(phys.impacts and phys.lateral and config.contact.stiffness > 0.0)
        self.gap = model.gap if hasattr(model, 'gap') else _node_gaps(config, model)
        self.k_ip = config.contact.stiffness
        self.mu = config.contact.friction
        self.eps = config.contact.smoothing_speed
        nodes = np.arange(n_nodes)
        self.node_v = phi[6 * nodes + V]  # (n_nodes, n)
        self.node_w = phi[6 * nodes + W]
        self.node_tx = phi[6 * nodes + TX]
        self.node_radius = _node_outer_radius(model)

    def fields(self, q: np.ndarray, v: np.ndarray, acc: np.ndarray) -> np.ndarray:
        """Field values at the Gauss points (15, n_gp), rows as in ``_pointwise``."""
        s = self._s
        m = self.n_gp
        ga, gt, gy, gz = (self.groups[k] for k in 'atyz')
        s[0] = ga.op @ q[ga.cols]
        tq = gt.op @ np.stack([q[gt.cols], v[gt.cols], acc[gt.cols]], axis=1)
        s[1], s[2] = tq[:m, 0], tq[m:, 0]
        s[9], s[12] = tq[:m, 1], tq[:m, 2]
        if len(gy.cols):
            yq = gy.op @ np.stack([q[gy.cols], v[gy.cols], acc[gy.cols]], axis=1)
            zq = gz.op @ np.stack([q[gz.cols], v[gz.cols], acc[gz.cols]], axis=1)
            s[3], s[4], s[5] = yq[:m, 0], yq[m : 2 * m, 0], yq[2 * m :, 0]
            s[10], s[13] = yq[m : 2 * m, 1], yq[m : 2 * m, 2]
            s[6], s[7], s[8] = zq[:m, 0], zq[m : 2 * m, 0], zq[2 * m :, 0]
            s[11], s[14] = zq[m : 2 * m, 1], zq[m : 2 * m, 2]
        return s

    def beam(self, q: np.ndarray, v: np.ndarray, acc: np.ndarray) -> np.ndarray:
        """Reduced finite-strain + gyroscopic force (n,)."""
        f = np.zeros(self.n)
        if not self.active:
            return f
        s = self.fields(q, v, acc)
        _pointwise(s, self.consts, self._g, self._h, self.finite_strain, self.gyroscopic)
        wg = self._g * self.weights
        wh = self._h * self.weights
        ga, gt, gy, gz = (self.groups[k] for k in 'atyz')
        f[ga.cols] -= ga.op.T @ wg[0]
        f[gt.cols] += gt.op.T @ np.concatenate([wh[0] - wg[1], -wg[2]])
        f[gy.cols] += gy.op.T @ np.concatenate([-wg[3], wh[2], -wg[4]])
        f[gz.cols] += gz.op.T @ np.concatenate([-wg[5], wh[1], -wg[6]])
        return f

    def strain_energy(self, q: np.ndarray) -> float:
        """Higher-order strain energy (J) of the configuration q (for checks)."""
        z = np.zeros_like(q)
        s = self.fields(q, z, z)
        return float(_strain_energy(s, self.consts, self.weights))

    def contact(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Reduced impact/rubbing force (n,) and the per-node contact flags."""
        yv = self.node_v @ q
        zw = self.node_w @ q
        r = np.hypot(yv, zw)
        pen = r - self.gap
        touching = (pen > 0.0) & self._free_node
        f = np.zeros(self.n)
        if not (self.impacts and touching.any()):
            return f, touching
        idx = np.flatnonzero(touching)
        fn = self.k_ip * pen[idx]
        fy = -fn * yv[idx] / r[idx]
        fz = -fn * zw[idx] / r[idx]
        txd = self.node_tx[idx] @ v
        torque = -self.mu * fn * self.node_radius[idx] * txd / np.sqrt(txd**2 + self.eps**2)
        f += self.node_v[idx].T @ fy + self.node_w[idx].T @ fz + self.node_tx[idx].T @ torque
        return f, touching


def _node_outer_radius(model) -> np.ndarray:
    do = np.asarray(model.Do, dtype=float)
    r = np.empty(len(model.x))
    r[:-1] = do / 2.0
    r[-1] = do[-1] / 2.0
    r[1:-1] = np.maximum(do[:-1], do[1:]) / 2.0
    return r


def _node_gaps(config: Config, model) -> np.ndarray:
    return config.geometry.borehole_diameter / 2.0 - _node_outer_radius(model)
