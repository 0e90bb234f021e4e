"""The named records the compiled step takes: the model, the state of a run and its workspace.

A step is ``run_steps(n_steps, dt, model, law, germ, state, counters, work)``: ``model`` a
``StepModel`` (the reduced operators of a step of dt, the bit and top modes, the nonlinear
forces' tables, the rig's limits and the fixed point's controls: constant over a run at one
static WOB), ``law`` and ``germ`` the bit law's ``LawParams`` and ``GermEntries``, ``state`` a
``StepState`` (advanced in place), ``counters`` the integrator's bookkeeping (``state``
module's slots) and ``work`` a ``StepWorkspace``. A new operator or state array is a new field
here; the batch step takes the same records with one row per realization.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from drillstring_ros.dynamics.forces.nonlinear import ForceTables
from drillstring_ros.dynamics.forces.projection import FamilyBlocks, RowScratch, scratch


class RigLimits(NamedTuple):
    """What the rig's equipment imposes on a step."""

    max_top_accel: float  # rad/s^2, the kinematic drive's acceleration limit
    drive_params: np.ndarray  # the PI drive's parameters (rig.top_drive), empty: kinematic
    wob_rate: float  # N/s, rate of the static WOB towards its setpoint


class FixedPoint(NamedTuple):
    """Controls of the fixed point of a step."""

    tolerance: float  # relative change of the iterate that ends it
    max_iterations: int  # a step that has not converged after them is not applied


class NewmarkCoefficients(NamedTuple):
    """Scalar coefficients of a Newmark step of size dt."""

    a0: float  # 1 / (beta dt^2), 1/s^2
    a1: float  # gamma / (beta dt), 1/s
    beta: float
    gamma: float
    top_stiffness: float  # 1 / (b^T S^-1 b): lambda = theta top_stiffness - top_row . rhs


class StepOperators(NamedTuple):
    """Constant matrices of a Newmark step of size ``dt`` (s) at one static state
    (``newmark.step_operators``), the block-diagonal ones by family
    (``projection.FamilyBlocks``)."""

    dt: float
    coefficients: NewmarkCoefficients
    mass: FamilyBlocks  # M_r
    damping: FamilyBlocks  # C_r
    solution: FamilyBlocks  # P: the constrained solution operator, q = P r + c theta
    top_response: np.ndarray  # (n,) c: the response to the imposed top rotation
    bit_response: np.ndarray  # (n, 2) P B: the response to unit bit forces
    bit_compliance: np.ndarray  # (2, 2) W = gamma/(beta dt) B^T P B
    top_row: np.ndarray  # (n,) lambda = theta top_stiffness - top_row . rhs
    line_response: np.ndarray  # (n,) P phi_t: the response to a unit drill-line load (block)


class StepModel(NamedTuple):
    """The constant inputs of a step of size ``operators.dt``."""

    operators: StepOperators
    bit_modes: np.ndarray  # (n, 2) B: the modes at the bit's axial and rotation DOFs
    bit_rows: np.ndarray  # (2, n) B^T, contiguous
    top_modes: np.ndarray  # (n,) b: the modes at the top rotation
    top_axial: np.ndarray  # (n,) phi_t: the modes at the top's axial DOF (the block's)
    forces: ForceTables
    rig: RigLimits
    solver: FixedPoint


class StepState(NamedTuple):
    """The state of a run that a step advances in place (one row per realization in a batch)."""

    q: np.ndarray  # (n,) generalized displacement
    v: np.ndarray  # (n,) generalized velocity
    a: np.ndarray  # (n,) generalized acceleration
    fields: np.ndarray  # (3, 6 n_nodes) nodal fields of q, v, a (projection.nodal_fields)
    slots: np.ndarray  # (state.N_STATE,) the named physical state (state.TIME, ...)
    touching: np.ndarray  # (n_nodes,) bool, nodes against the borehole wall
    drive: np.ndarray  # the PI drive's state (rig.top_drive), empty: kinematic drive


class StepOutcome(NamedTuple):
    """What a converged step leaves in the state (``stages.commit_step``)."""

    top_angle: float  # rad
    top_speed: float  # rad/s
    static_wob: float  # N
    bit_contact: float  # bit.law.OFF_BOTTOM, DRILLING or STALLED
    bit_speed_guess: float  # rad/s
    contraction: float  # of the fixed point
    mean_wob_guess: float  # N
    wob: float  # N
    raw_wob: float  # N
    tob: float  # N m
    top_multiplier: float  # N m
    iterations: int
    unmeasured: int  # steps accepted on the contraction estimate since it was measured


class StepWorkspace(NamedTuple):
    """The arrays ``run_steps`` fills at every step (none read before it is written in a
    step); n coordinates, n_nodes nodes."""

    touching: np.ndarray  # (n_nodes,) contact flags of the iterate
    bit_force: np.ndarray  # (2,) F_u (N), F_theta (N m) of the iterate
    rhs: np.ndarray  # (n,) right-hand side without the bit forces
    iterate: np.ndarray  # (n,) q_{n+1} of the fixed point
    history_terms: np.ndarray  # (3, n) velocity, mass and damping histories (step_history)
    history: np.ndarray  # (1, n) M_r times the mass history plus C_r times the damping one
    damping_history: np.ndarray  # (1, n) C_r times the damping history
    forces: np.ndarray  # (1, n) reduced nonlinear forces of the iterate
    free: np.ndarray  # (1, n) constrained solution without the bit forces
    bit_history: np.ndarray  # (2, 2) B^T of the velocity history, B^T q (step_history)
    bit_disp_free: np.ndarray  # (2,) bit displacements without the bit forces, m and rad
    bit_speed_free: np.ndarray  # (2,) bit velocities without the bit forces, m/s and rad/s
    nodal_iterate: np.ndarray  # (1, 6 n_nodes) nodal fields of the iterate
    nodal_velocity: np.ndarray  # (1, 6 n_nodes) its velocity's
    nodal_acceleration: np.ndarray  # (1, 6 n_nodes) its acceleration's
    nodal_velocity_history: np.ndarray  # (6 n_nodes,) of the velocity history
    rows: RowScratch  # projection.scratch of one row


def step_workspace(n: int, tables: ForceTables) -> StepWorkspace:
    """The workspace of a run of n coordinates with the nonlinear forces' ``tables``."""
    n_nodes = tables.modes.phi_axial.shape[0]
    return StepWorkspace(
        np.zeros(n_nodes, dtype=np.bool_),
        np.zeros(2),
        np.zeros(n),
        np.zeros(n),
        np.zeros((3, n)),
        *(np.zeros((1, n)) for _ in range(4)),
        np.zeros((2, 2)),
        np.zeros(2),
        np.zeros(2),
        *(np.zeros((1, 6 * n_nodes)) for _ in range(3)),
        np.zeros(6 * n_nodes),
        scratch(1, tables.modes.lateral_y.size, n_nodes),
    )
