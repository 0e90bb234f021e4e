"""The recorded signals of a batch of realizations, and its sampled advance (compiled).

``run_batch_samples`` advances a batch sample period after sample period and records the
signals of every row after each, in one compiled call, until the last sample or until a row
fails (``batch.Batch.record`` then recovers it and calls again).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from drillstring_ros.dynamics.batch.steps import run_batch_steps
from drillstring_ros.dynamics.bit.law import STALLED
from drillstring_ros.dynamics.step.stages import AXIAL, ROTATION
from drillstring_ros.dynamics.step.state import BIT_CONTACT, HOLE, TOB, WOB

# The recorded signals, in the order of the first axis of a record: bit speed (rad/s), ROP
# (m/s), WOB (N), TOB (N m), depth (m), radial displacement of a node (m), on bottom, stalled
# (1.0 or 0.0).
SIGNALS = ('bit_speed', 'rop', 'wob', 'torque', 'depth', 'radial', 'on_bottom', 'stalled')
FLAGS = ('on_bottom', 'stalled')


class RecordedNode(NamedTuple):
    """What the signals need beside the rows' state."""

    hole0: np.ndarray  # (R,) the initial hole bottom of each row, m
    node_v: np.ndarray  # (n,) the modes at the lateral displacement v of the recorded node
    node_w: np.ndarray  # (n,) and at w


@njit(cache=True, nogil=True)
def record_signals(out, k, state, bit_modes, node):
    """Write the signals (``SIGNALS``) of every row of the ``records.StepState`` ``state``
    (rows q, v (R, n), slots (R, N_STATE)) into out[:, :, k], with the ``RecordedNode``
    ``node``."""
    Q, V, slots = state.q, state.v, state.slots
    node_v, node_w = node.node_v, node.node_w
    for r in range(Q.shape[0]):
        rop = speed = y = z = 0.0
        for i in range(Q.shape[1]):
            rop += bit_modes[i, AXIAL] * V[r, i]
            speed += bit_modes[i, ROTATION] * V[r, i]
            y += node_v[i] * Q[r, i]
            z += node_w[i] * Q[r, i]
        st = slots[r]
        out[0, r, k] = speed
        out[1, r, k] = rop
        out[2, r, k] = st[WOB]
        out[3, r, k] = st[TOB]
        out[4, r, k] = st[HOLE] - node.hole0[r]
        out[5, r, k] = math.hypot(y, z)
        out[6, r, k] = 1.0 if st[BIT_CONTACT] > 0.5 else 0.0
        out[7, r, k] = 1.0 if st[BIT_CONTACT] == STALLED else 0.0


@njit(cache=True, nogil=True)
def run_batch_samples(
    first, sample_steps, dt, model, law, germs, state, counters, failed, out, node
):
    """From sample ``first`` to the last of ``out`` (len(SIGNALS), R, n_samples): advance the
    running rows ``sample_steps`` steps (``steps.run_batch_steps`` with the same arguments) and
    record the signals (``record_signals`` of the ``RecordedNode`` ``node``). Returns
    (n_samples, 0), or (k, steps taken) when a row failed during the steps of sample k, which
    is not recorded."""
    for k in range(first, out.shape[2]):
        before = failed.copy()
        done = run_batch_steps(sample_steps, dt, model, law, germs, state, counters, failed)
        if np.any(failed & ~before):
            return k, done
        record_signals(out, k, state, model.bit_modes, node)
    return out.shape[2], 0
