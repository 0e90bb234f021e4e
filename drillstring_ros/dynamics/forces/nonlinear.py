"""Nonlinear forces of eq. 10 in reduced coordinates: finite strain, gyroscopic, borehole contact.

The generalized coordinates are mapped to nodal fields per family (axial u, torsion θx, the xy
plane (v, θz) and the xz plane (w, θy)), the forces are computed element by element at the
Gauss points in a compiled kernel (``element_forces``), and the nodal forces are projected back
on the modes (``projection``).

- f_se: minus the gradient of the higher-order strain energy U'_NL of docs/theory.md §3,
  with the prestress split: the E A/2 u_S' P part is the geometric stiffness K_g (linear,
  already in K) and is not counted here; u_S' = N_eff / (E A) elsewhere (torsion coupling).
- f_ke: Lagrange forces of the gyroscopic energy T'_NL = 1/2 rho Ip tx_dot (tz ty_dot -
  ty tz_dot) (docs/theory.md §3).
- f_ip: at every laterally free node, a radial spring k_ip (r - r_c) beyond the radial gap
  r_c = (D_ch - D_o)/2 and a rubbing torque -mu k_ip (r - r_c) D_o/2 sgn(tx_dot), with the sign
  smoothed as s / sqrt(s^2 + eps^2).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from drillstring_ros.config import Config
from drillstring_ros.dynamics.forces.element import DENSITY, pack_tables, strain_energy
from drillstring_ros.dynamics.forces.projection import modal_forces_rows
from drillstring_ros.model.dofs import TX, TY, TZ, U, V, W, dof, element_local, field_of

# Element-local DOF indices per family (node 0 then node 1 of the element).
LOCAL_U = element_local(U)
LOCAL_TX = element_local(TX)
LOCAL_Y = element_local(V, TZ)
LOCAL_Z = element_local(W, TY)


class ModalFamilies(NamedTuple):
    """Generalized coordinates of each family and its nodal mode blocks."""

    axial: np.ndarray  # (n_a,) columns of the axial modes
    torsional: np.ndarray  # (n_t,) columns of the torsional modes
    lateral_y: np.ndarray  # (n_y,) columns of the xy-plane modes
    lateral_z: np.ndarray  # (n_z,) columns of the xz-plane modes
    phi_axial: np.ndarray  # (n_nodes, n_a) u of the axial modes
    phi_torsional: np.ndarray  # (n_nodes, n_t) θx of the torsional modes
    phi_lateral: np.ndarray  # (2 n_nodes, n_y) (v, θz) of the xy-plane modes, interleaved
    rotation_sign: np.ndarray  # (2 n_nodes,) 1 at w, -1 at θy: the xz-plane modes' (w, θy)
    # are rotation_sign * phi_lateral[:, :n_z] (model.modal)
    phi_lateral_t: np.ndarray  # (n_y, 2 n_nodes) phi_lateral transposed, contiguous


class ShapeTables(NamedTuple):
    """Shape-function rows (n_el, n_g, k) on each family's element DOFs at the Gauss points."""

    du: np.ndarray
    tx: np.ndarray
    dtx: np.ndarray
    dv: np.ndarray
    tz: np.ndarray
    dtz: np.ndarray
    dw: np.ndarray
    ty: np.ndarray
    dty: np.ndarray


class ContactLaw(NamedTuple):
    """Borehole contact at the nodes: radial gap and outer radius (m), laterally free nodes,
    spring stiffness k_ip (N/m), friction coefficient mu and sign smoothing speed (rad/s)."""

    gap: np.ndarray
    radius: np.ndarray
    lat_free: np.ndarray
    stiffness: float
    friction: float
    smoothing_speed: float


class NodalForces(NamedTuple):
    """The nodal nonlinear forces of the element kernel by family (overwritten each call)."""

    axial: np.ndarray  # (n_nodes,) N
    torsional: np.ndarray  # (n_nodes,) N m
    lateral_y: np.ndarray  # (2 n_nodes,) the xy plane's (v, θz): N, N m interleaved
    lateral_z: np.ndarray  # (2 n_nodes,) the xz plane's (w, θy)


class ForceTables(NamedTuple):
    """What the compiled kernels need of the nonlinear forces of one modal basis."""

    modes: ModalFamilies
    packed: np.ndarray  # element.pack_tables: shape rows, weights, u_S' by Gauss point
    sections: np.ndarray  # (n_el, 6) section constants element.YOUNG..DENSITY
    contact: ContactLaw
    flags: np.ndarray  # (3,) bool: element.FINITE_STRAIN, GYROSCOPIC, IMPACTS switched on
    work: NodalForces


class NonlinearForces:
    """Compiled-kernel data for Phi^T f_NL(Phi q, Phi v, Phi a) of one modal basis."""

    def __init__(self, config: Config, basis) -> None:
        model = basis.model
        phi = basis.phi
        gauss = model.gauss
        n_nodes = len(model.x)
        nodes = np.arange(n_nodes)
        fam = basis.family
        plane = basis.plane

        def cols(mask):
            return np.ascontiguousarray(np.flatnonzero(mask), dtype=np.int64)

        ia = cols(fam == 'axial')
        it = cols(fam == 'torsional')
        iy = cols((fam == 'lateral') & (plane == 'y'))
        iz = cols((fam == 'lateral') & (plane == 'z'))
        rows_y = np.ravel(np.column_stack([dof(nodes, V), dof(nodes, TZ)]))
        rows_z = np.ravel(np.column_stack([dof(nodes, W), dof(nodes, TY)]))

        def block(rows, c):
            return np.ascontiguousarray(phi[np.ix_(rows, c)])

        lateral_modes = block(rows_y, iy)
        sign = np.where(field_of(rows_z) == TY, -1.0, 1.0)
        if not np.array_equal(block(rows_z, iz), sign[:, None] * lateral_modes[:, : iz.size]):
            raise ValueError('the xz-plane modes are not the mirrored xy-plane modes')
        self.modes = ModalFamilies(
            ia,
            it,
            iy,
            iz,
            block(dof(nodes, U), ia),
            block(dof(nodes, TX), it),
            lateral_modes,
            sign,
            np.ascontiguousarray(lateral_modes.T),
        )

        def table(kind, f, local):
            return np.ascontiguousarray(getattr(gauss, kind)[f][:, :, local])

        self.tab = ShapeTables(
            table('dN', 'u', LOCAL_U),
            table('N', 'tx', LOCAL_TX),
            table('dN', 'tx', LOCAL_TX),
            table('dN', 'v', LOCAL_Y),
            table('N', 'tz', LOCAL_Y),
            table('dN', 'tz', LOCAL_Y),
            table('dN', 'w', LOCAL_Z),
            table('N', 'ty', LOCAL_Z),
            table('dN', 'ty', LOCAL_Z),
        )
        self.weights = np.ascontiguousarray(gauss.weights)
        e_a = np.asarray(model.E) * np.asarray(model.A)
        strain = np.asarray(model.tension) / e_a[:, None]  # (n_el, n_g) u_S' at Gauss points
        self.consts = np.ascontiguousarray(
            np.vstack([model.E, model.A, model.I, model.Ip, model.I4, model.rho, strain.T])
        )
        self.packed = pack_tables(self.tab, self.weights, strain)
        self.sections = np.ascontiguousarray(self.consts[: DENSITY + 1].T)
        phys = config.physics
        lateral = phys.lateral and iy.size > 0
        self.flags = np.array(
            [
                phys.finite_strain and lateral,
                phys.gyroscopic and lateral,
                phys.impacts and lateral and config.contact.stiffness > 0.0,
            ]
        )
        self.radius = _node_outer_radius(model)
        self.gap = config.geometry.borehole_diameter / 2.0 - self.radius
        self.lat_free = np.ascontiguousarray(model.free[dof(nodes, V)])
        self.contact = ContactLaw(
            self.gap,
            self.radius,
            self.lat_free,
            float(config.contact.stiffness),
            float(config.contact.friction),
            float(config.contact.smoothing_speed),
        )
        self.n = phi.shape[1]
        self.work = NodalForces(
            np.zeros(n_nodes),
            np.zeros(n_nodes),
            np.zeros(2 * n_nodes),
            np.zeros(2 * n_nodes),
        )
        self.tables = ForceTables(
            self.modes, self.packed, self.sections, self.contact, self.flags, self.work
        )
        self.node_v = np.ascontiguousarray(phi[dof(nodes, V)])
        self.node_w = np.ascontiguousarray(phi[dof(nodes, W)])

    def evaluate(self, q: np.ndarray, v: np.ndarray, acc: np.ndarray):
        """Reduced nonlinear force (n,) and per-node contact flags."""
        touching = np.zeros((1, len(self.gap)), dtype=np.bool_)
        f = modal_forces_rows(
            *(np.ascontiguousarray(x, dtype=float).reshape(1, -1) for x in (q, v, acc)),
            self.tables,
            touching,
        )
        return f[0], touching[0]

    def strain_energy(self, q: np.ndarray) -> float:
        """Higher-order strain energy (J) at generalized displacement q, same quadrature."""
        q = np.ascontiguousarray(q, dtype=float)
        return float(strain_energy(q, self.modes, self.tab, self.consts, self.weights))


def _node_outer_radius(model) -> np.ndarray:
    """Outer radius (m) at each node: the larger of the adjacent elements'."""
    do = np.asarray(model.Do, dtype=float)
    r = np.empty(len(model.x))
    r[0] = do[0] / 2.0
    r[-1] = do[-1] / 2.0
    r[1:-1] = np.maximum(do[:-1], do[1:]) / 2.0
    return r
