"""Control periods of the integrator in one compiled call, each recorded (``run_periods``).

A record row holds the state vector (``dynamics.state``) and the columns below: what a sample
(``solver.record_sample``) needs of the end of a period, and the periods that carry a lateral
profile have it computed there too (``lateral_profile``, as ``Simulator.sample`` does), so that a
run ahead of its consumer (``Simulator.periods``) returns from compiled code only once per call.
"""

from __future__ import annotations

from numba import njit

from drillstring_ros.dynamics.forces.projection import rows_product_into
from drillstring_ros.dynamics.rig.top_drive import TORQUE
from drillstring_ros.dynamics.step.newmark import run_steps
from drillstring_ros.dynamics.step.stages import AXIAL, ROTATION
from drillstring_ros.dynamics.step.state import LAST_ITERATIONS, N_STATE, TOP_TORQUE

# Columns of a record after the state vector.
RECORD_ROP = N_STATE + AXIAL  # axial bit speed, m/s
RECORD_BIT_SPEED = N_STATE + ROTATION  # bit rotation speed, rad/s
RECORD_TOP_TORQUE = N_STATE + 2  # published top-drive torque, N m
RECORD_ITERATIONS = N_STATE + 3  # fixed-point iterations of the period's last step
N_RECORD = N_STATE + 4


@njit(cache=True)
def bit_velocity(bit_modes, v):
    """(axial m/s, rotation rad/s) bit velocity of generalized velocity v."""
    axial = rotation = 0.0
    for k in range(v.size):
        axial += bit_modes[k, AXIAL] * v[k]
        rotation += bit_modes[k, ROTATION] * v[k]
    return axial, rotation


@njit(cache=True)
def record_state(row, state, counters, bit_modes, v, drive):
    """Write the record of the current state into ``row`` (``N_RECORD`` values): the state
    slots, the bit velocity of ``v``, the published top torque (the drive's when it has a state)
    and the last step's iterations."""
    row[:N_STATE] = state
    row[RECORD_ROP], row[RECORD_BIT_SPEED] = bit_velocity(bit_modes, v)
    row[RECORD_TOP_TORQUE] = drive[TORQUE] if drive.size > 0 else state[TOP_TORQUE]
    row[RECORD_ITERATIONS] = counters[LAST_ITERATIONS]


@njit(cache=True)
def lateral_profile(q, profile_rows, out):
    """out (1, 2 n_nodes) = the nodes' lateral displacements y then z (m) of generalized
    displacement q (n,); ``profile_rows`` (n, 2 n_nodes) the nodal v and w rows, transposed."""
    rows_product_into(q.reshape(1, -1), profile_rows, out)


@njit(cache=True, nogil=True)
def run_periods(
    n_periods, period_steps, record, touched, touching, record_args, step_args, lateral, profiles
):
    """Advance up to ``n_periods`` control periods of ``period_steps`` steps (``run_steps``
    with ``step_args``, its arguments after n_steps), recording the end of period p in
    ``record[p]`` (``record_state`` with ``record_args``, its arguments after the row:
    ``N_RECORD`` columns), the contact flags ``touching`` in ``touched[p]`` and, when
    ``lateral[p]``, the lateral profile in ``profiles[0][p]`` (``lateral_profile`` of q with the
    profile rows: ``profiles`` = (out (n_periods, 1, 2 n_nodes), q, profile rows)). Returns
    (periods recorded, steps taken in the next period before a step that did not converge)."""
    out, q, profile_rows = profiles
    for p in range(n_periods):
        done = run_steps(period_steps, *step_args)
        if done < period_steps:
            return p, done
        record_state(record[p], *record_args)
        touched[p] = touching
        if lateral[p]:
            lateral_profile(q, profile_rows, out[p])
    return n_periods, 0
