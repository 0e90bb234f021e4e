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
"""

from __future__ import annotations

import numpy as np

from drillstring_ros.config import Config, ConfigError
from drillstring_ros.dynamics.step.newmark import bordered_solve
from drillstring_ros.dynamics.step.stages import ROTATION
from drillstring_ros.model.dofs import TX, TZ, V, dof, field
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
