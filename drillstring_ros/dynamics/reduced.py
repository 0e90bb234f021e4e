"""The reduced model of a configuration: what its runs share, built once from a Config.

The modal basis, the nonlinear forces' tables, the reduced matrices, the bit and top modes,
the rig's limits and the step operators. Every realization of the random law (every
``Simulator`` and every row of a ``Batch``) of one configuration steps on one such object:
they differ only in their germ and their state.
"""

from __future__ import annotations

import numpy as np

from drillstring_ros.config import Config
from drillstring_ros.dynamics.forces.nonlinear import NonlinearForces
from drillstring_ros.dynamics.rig.drawworks import helical_buckling_load
from drillstring_ros.dynamics.rig.hoisting import with_block
from drillstring_ros.dynamics.rig.top_drive import drive_params
from drillstring_ros.dynamics.step.newmark import step_operators
from drillstring_ros.dynamics.step.records import FixedPoint, RigLimits, StepModel
from drillstring_ros.model.assembly import unit_geometric_stiffness
from drillstring_ros.model.dofs import TX, U, dof
from drillstring_ros.model.modal import ModalBasis, modal_analysis

NO_DRIVE = np.empty(0)  # the kinematic drive has no state and no parameters of its own


class ReducedModel:
    """The operators of one configuration's runs; ``step_model(dt, wob)`` the step's record at
    step size dt (s) and static WOB (N), built on first use and kept."""

    def __init__(self, config: Config, basis: ModalBasis | None = None) -> None:
        self.basis = modal_analysis(config) if basis is None else basis
        model = self.basis.model
        phi = self.basis.phi
        bit = len(model.x) - 1
        self.node_positions = np.asarray(model.x, dtype=float)
        self.hook_load0 = float(model.hook_load)  # N, at the initial WOB
        self.forces = NonlinearForces(config, self.basis)
        # Modes at the bit's axial and rotation DOFs (n, 2) B, and at the top rotation (n,) b.
        self.bit_modes = np.ascontiguousarray(phi[[dof(bit, U), dof(bit, TX)]].T)
        self.bit_rows = np.ascontiguousarray(self.bit_modes.T)
        self.top_modes = np.ascontiguousarray(phi[dof(0, TX)])
        # Modes at the top's axial DOF (n,) phi_t: where the drill line pulls (rig.hoisting).
        self.top_axial = np.ascontiguousarray(phi[dof(0, U)])
        self.hoisting = config.hoisting
        forces = self.forces
        self.profile_rows = np.ascontiguousarray(np.vstack((forces.node_v, forces.node_w)).T)
        self.fe_mass = model.M
        # M_r and K_r at the initial WOB, with the block's mass and the line's stiffness under
        # hoisting.model block; C_r at the initial WOB.
        mass, stiffness = with_block(self.basis.Mr, self.basis.Kr, self.top_axial, self.hoisting)
        self.mass = np.ascontiguousarray(mass)
        self.damping = np.ascontiguousarray(self.basis.Cr)
        self.stiffness = np.ascontiguousarray(stiffness)
        # Reduced geometric stiffness of a unit tension: a WOB change dW shifts N_eff by -dW.
        self.unit_geometric = phi.T @ unit_geometric_stiffness(model) @ phi
        self.buckling_wob = helical_buckling_load(model)
        op = config.operation
        self.initial_wob = op.initial_wob
        self.stiffness_damping = config.damping.beta  # s, C = alpha M + beta K
        ig = config.integrator
        self.newmark = (ig.newmark_beta, ig.newmark_gamma)
        pi = config.top_drive.model == 'pi'
        drive = drive_params(config.top_drive) if pi else NO_DRIVE
        self.rig = RigLimits(op.max_top_accel, drive, op.wob_rate)
        self.solver = FixedPoint(ig.tolerance, ig.max_iterations)
        self._models: dict[tuple[float, float], StepModel] = {}

    def matrices(self, wob: float) -> tuple[np.ndarray, np.ndarray]:
        """Reduced stiffness and damping (K_r, C_r) of the static state at ``wob`` (N): the
        tension is that of the initial state shifted by the WOB change, on the initial basis."""
        change = wob - self.initial_wob
        if change == 0.0:
            return self.stiffness, self.damping
        stiffness = np.ascontiguousarray(self.stiffness - change * self.unit_geometric)
        damping = self.stiffness_damping * change * self.unit_geometric
        return stiffness, np.ascontiguousarray(self.damping - damping)

    def step_model(self, dt: float, wob: float) -> StepModel:
        """The step's record at step size ``dt`` (s) and static WOB ``wob`` (N). Those of the
        initial WOB are kept; of the others, only the last WOB's (a ramp passes through many)."""
        key = (dt, wob)
        found = self._models.get(key)
        if found is not None:
            return found
        if wob != self.initial_wob:
            for old in [k for k in self._models if k[1] not in (wob, self.initial_wob)]:
                del self._models[old]
        stiffness, damping = self.matrices(wob)
        beta, gamma = self.newmark
        modes = self.forces.modes
        args = (self.bit_modes, self.top_modes, self.top_axial, dt, beta, gamma, modes)
        operators = step_operators(self.mass, damping, stiffness, *args)
        found = StepModel(
            operators,
            self.bit_modes,
            self.bit_rows,
            self.top_modes,
            self.top_axial,
            self.forces.tables,
            self.rig,
            self.solver,
        )
        self._models[key] = found
        return found

    def hook_load(self, static_wob: float) -> float:
        """Hook load (N) of the static state at ``static_wob`` (N)."""
        return self.hook_load0 - (static_wob - self.initial_wob)
