"""Control periods of the integrator in one compiled call, each recorded (``run_periods``).

A record row holds the state slots (``state``) and the columns below: what a sample
(``reports.record_sample``) needs of the end of a period, and the periods that carry a lateral
profile have it computed there too (``lateral_profile``, as ``Simulator.sample`` does), so that a
run ahead of its consumer (``Simulator.periods``) returns from compiled code only once per call.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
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


class PeriodRecords(NamedTuple):
    """Where ``run_periods`` records n periods."""

    record: np.ndarray  # (n, N_RECORD) the record row of the end of each period
    touched: np.ndarray  # (n, n_nodes) bool, the contact flags then
    lateral: np.ndarray  # (n,) bool, the periods that carry a lateral profile
    profiles: np.ndarray  # (n, 1, 2 n_nodes) their lateral profiles (lateral_profile)
    profile_rows: np.ndarray  # (n_modes, 2 n_nodes) the nodal v and w rows, transposed


@njit(cache=True)
def bit_velocity(bit_modes, v):
    """(axial m/s, rotation rad/s) bit velocity of generalized velocity v."""
    axial = rotation = 0.0
    for k in range(v.size):
        axial += bit_modes[k, AXIAL] * v[k]
        rotation += bit_modes[k, ROTATION] * v[k]
    return axial, rotation


@njit(cache=True)
def record_state(row, state, counters, bit_modes):
    """Write the record of the ``records.StepState`` ``state`` into ``row`` (``N_RECORD``
    values): the state slots, the bit velocity, the published top torque (the drive's when it
    has a state) and the last step's iterations (of ``counters``)."""
    slots, drive = state.slots, state.drive
    row[:N_STATE] = slots
    row[RECORD_ROP], row[RECORD_BIT_SPEED] = bit_velocity(bit_modes, state.v)
    row[RECORD_TOP_TORQUE] = drive[TORQUE] if drive.size > 0 else slots[TOP_TORQUE]
    row[RECORD_ITERATIONS] = counters[LAST_ITERATIONS]


@njit(cache=True)
def lateral_profile(q, profile_rows, out):
    """out (1, 2 n_nodes) = the nodes' lateral displacements y then z (m) of generalized
    displacement q (n,); ``profile_rows`` (n, 2 n_nodes) the nodal v and w rows, transposed."""
    rows_product_into(q.reshape(1, -1), profile_rows, out)


@njit(cache=True, nogil=True)
def run_periods(n_periods, period_steps, dt, model, law, germ, state, counters, work, out):
    """Advance up to ``n_periods`` control periods of ``period_steps`` steps (``run_steps``
    with the same arguments), recording the end of period p in the ``PeriodRecords`` ``out``:
    ``out.record[p]`` (``record_state``), the contact flags in ``out.touched[p]`` and, when
    ``out.lateral[p]``, the lateral profile in ``out.profiles[p]``. Returns (periods recorded,
    steps taken in the next period before a step that did not converge)."""
    for p in range(n_periods):
        done = run_steps(period_steps, dt, model, law, germ, state, counters, work)
        if done < period_steps:
            return p, done
        record_state(out.record[p], state, counters, model.bit_modes)
        out.touched[p] = state.touching
        if out.lateral[p]:
            lateral_profile(state.q, out.profile_rows, out.profiles[p])
    return n_periods, 0
