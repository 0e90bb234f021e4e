"""The initial lateral state of a run: the laterally deflected column, as a documented choice.

The paper says only that "the column is deflected laterally". ``operation.initial_lateral_shape``
picks the shape, in the xy plane, of peak ``operation.initial_lateral_deflection`` (m):

- ``bow`` (default): a half-sine of the column between its two upper lateral supports, the top
  (x = 0) and the first stabilizer (the bit when there is none), zero below it. It is a
  geometric shape, the same whatever the mesh, the number of modes or the pressure reading, and
  it reaches the whole drill pipe (peak at mid-span, 700 m for the paper's string), where the
  paper's figure 3 is taken. The first drill-pipe mode would be nearly the same shape but moves
  with the prestress (docs/modes.md).
- ``lowest_mode``: the lowest lateral mode. With the paper's data it is confined to the
  compressed collars below the stabilizer (peak near 1543 m): 0.5 % of it reaches 700 m.

The shape (deflection v and slope theta_z = v') is M-projected on the modal basis; the
deflection it gives must stay inside the radial clearance at every node, else ConfigError.
``initial_state`` puts the whole state of a run at t = 0 together (the paper's: uniform axial
speed at the initial rate of penetration and rotation, the bent string, the twist that carries
the initial TOB when ``operation.initial_twist``).
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_ros.config import Config, ConfigError
from drillstring_ros.dynamics.bit import law
from drillstring_ros.dynamics.forces.projection import nodal_fields
from drillstring_ros.dynamics.rig.hoisting import set_line
from drillstring_ros.dynamics.rig.top_drive import drive_state
from drillstring_ros.dynamics.step import state as slot
from drillstring_ros.dynamics.step.newmark import bordered_solve
from drillstring_ros.dynamics.step.records import StepState
from drillstring_ros.dynamics.step.stages import AXIAL, ROTATION
from drillstring_ros.model.dofs import TX, TZ, U, V, dof, field
from drillstring_ros.model.modal import ModalBasis


def bow_span(config: Config) -> float:
    """Length (m) of the bow: from the top to the first stabilizer, or to the bit."""
    positions = [s.position for s in config.stabilizers if s.position > 0.0]
    return min(positions) if positions else config.geometry.length


def lateral_coordinates(config: Config, basis: ModalBasis, gap: np.ndarray) -> np.ndarray:
    """Generalized coordinates (n_modes,) of the initial lateral deflection; ``gap`` is the
    radial clearance at every node (m). ConfigError when it reaches the borehole wall."""
    op = config.operation
    phi = basis.phi
    q = np.zeros(phi.shape[1])
    lateral_y = np.flatnonzero((basis.family == 'lateral') & (basis.plane == 'y'))
    if not len(lateral_y) or op.initial_lateral_deflection == 0.0:
        return q
    amplitude = op.initial_lateral_deflection
    if op.initial_lateral_shape == 'lowest_mode':
        k = lateral_y[np.argmin(basis.omega[lateral_y])]
        q[k] = amplitude / np.max(np.abs(phi[field(V), k]))
    else:
        x = basis.model.x
        span = bow_span(config)
        inside = x <= span
        shape = np.zeros(phi.shape[0])
        shape[field(V)] = np.where(inside, amplitude * np.sin(np.pi * x / span), 0.0)
        slope = amplitude * np.pi / span * np.cos(np.pi * x / span)
        shape[field(TZ)] = np.where(inside, slope, 0.0)
        ly = lateral_y
        q[ly] = np.linalg.solve(basis.Mr[np.ix_(ly, ly)], phi[:, ly].T @ (basis.model.M @ shape))
    deflection = np.abs(phi[field(V)] @ q)
    worst = int(np.argmax(deflection - gap))
    if deflection[worst] >= gap[worst]:
        raise ConfigError(
            f'operation.initial_lateral_deflection: {amplitude} m ({op.initial_lateral_shape}) '
            f'gives {deflection[worst]:.4g} m at x = {basis.model.x[worst]:.1f} m, beyond the '
            f'borehole clearance {gap[worst]:.4g} m there'
        )
    return q


def static_twist(
    basis: ModalBasis, Kr: np.ndarray, damping_force: np.ndarray, bit_modes: np.ndarray, tob: float
) -> np.ndarray:
    """Torsional coordinates of ``basis`` of the twist that carries ``tob`` (N m) to the held
    top (reduced stiffness ``Kr``), against the reduced damping force ``damping_force`` (C_r v,
    N) of the initial velocity; ``bit_modes`` (n, 2) as in the step."""
    it = np.flatnonzero(basis.family == 'torsional')
    load = -bit_modes[it, ROTATION] * tob - damping_force[it]
    twist = np.zeros(len(Kr))
    top_modes = basis.phi[dof(0, TX)]
    twist[it], _ = bordered_solve(Kr[np.ix_(it, it)], top_modes[it], load)
    return twist


def initial_state(config: Config, reduced, bit_law: law.BitLaw) -> tuple[StepState, float]:
    """The state of a run at t = 0 on the ``ReducedModel`` ``reduced`` with the law
    ``bit_law`` (module docstring), and the hole bottom there (m, the bit's axial displacement
    plus the clearance off bottom): on bottom (``operation.start``) the bit drilling at the
    initial WOB, off bottom the string hanging at rest axially, its static WOB 0, the bit
    ``operation.off_bottom_clearance`` above the hole bottom; the top at the setpoint
    ``operation.top_speed``."""
    op = config.operation
    off = op.start == 'off_bottom'
    wob_start = 0.0 if off else op.initial_wob
    clearance = op.off_bottom_clearance if off else 0.0
    basis = reduced.basis
    phi = basis.phi
    p = bit_law.params
    stiffness, damping = reduced.matrices(wob_start)
    bit_modes, top_modes = reduced.bit_modes, reduced.top_modes
    omega0 = op.top_speed
    rop0 = law.consistent_rop(bit_law, op.initial_wob, omega0)
    vel = np.zeros(phi.shape[0])
    vel[field(U)] = 0.0 if off else rop0
    vel[field(TX)] = omega0
    momentum = phi.T @ (reduced.fe_mass @ vel)
    hoisting = config.hoisting
    if hoisting.model == 'block':  # the block moves with the top
        momentum += hoisting.block_mass * vel[dof(0, U)] * reduced.top_axial
    v = np.linalg.solve(reduced.mass, momentum)  # M-projection on the basis
    q = lateral_coordinates(config, basis, reduced.forces.gap)
    on_rock = config.physics.bit_rock
    wob_m0 = law.mean_wob(rop0, omega0, p) if omega0 != 0.0 else op.initial_wob
    tob0 = 0.0
    if on_rock and not off:
        _, tob_r = law.random_forces(wob_m0, rop0, omega0, p, bit_law.germ)
        tob0 = float(tob_r)
    if op.initial_twist:
        q += static_twist(basis, stiffness, damping @ v, bit_modes, tob0)
    f, touching = reduced.forces.evaluate(q, v, np.zeros_like(q))
    # Bit force at t = 0: on bottom the law balances the static reaction (F_u = 0); with the
    # bit-rock law off (or off bottom), only the static compensation f_c acts (as in every
    # step).
    f_u = 0.0 if on_rock and not off else wob_start
    rhs = f + bit_modes @ np.array([f_u, -tob0]) - damping @ v - stiffness @ q
    acc, mu = bordered_solve(reduced.mass, top_modes, rhs)
    acc = np.ascontiguousarray(acc)
    bit_u = float((bit_modes.T @ q)[AXIAL])
    hole = bit_u + clearance
    st = slot.new_state()
    st[slot.BIT_U] = bit_u
    st[slot.BLOCK_VELOCITY] = float(reduced.top_axial @ v)
    set_line(st, hoisting)
    st[slot.TOP_ANGLE] = float(top_modes @ q)
    st[slot.TOP_SPEED] = st[slot.SETPOINT] = omega0
    if on_rock:
        st[slot.BIT_CONTACT] = law.OFF_BOTTOM if off else law.DRILLING
        st[slot.HOLE] = hole
    else:
        st[slot.HOLE] = math.inf  # off bottom for ever: the bit never reaches the rock
    st[slot.BIT_SPEED_GUESS] = omega0
    st[slot.MEAN_WOB_GUESS] = wob_m0
    st[slot.WOB] = st[slot.LAST_RAW_WOB] = 0.0 if off else op.initial_wob
    st[slot.TOB] = tob0
    # M a + b mu = rhs: the top torque is -mu
    st[slot.TOP_TORQUE] = st[slot.LAST_MULTIPLIER] = -mu
    st[slot.STATIC_WOB] = st[slot.WOB_SETPOINT] = wob_start
    pi = config.top_drive.model == 'pi'
    drive = drive_state(omega0, -mu) if pi else np.empty(0)
    fields = nodal_fields(q, v, acc, reduced.forces.modes)
    return StepState(q, v, acc, fields, st, touching, drive), hole
