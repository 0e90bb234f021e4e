"""Slots of the integrator state vector and of its counters (compile-time constants in numba).

The physical state of a run travels to the compiled step loop as one float64 vector
``state[N_STATE]`` beside the generalized coordinates (q, v, a); the integrator's bookkeeping
travels apart, as an int64 vector ``counters[N_COUNTERS]``. Read ``state[TIME]``, never
``state[0]``.
"""

from __future__ import annotations

import numpy as np

# Physical state, float64.
TIME = 0  # s
TOP_ANGLE = 1  # imposed top rotation, rad
TOP_SPEED = 2  # top-drive speed, rad/s
SETPOINT = 3  # top-drive speed setpoint, rad/s
BIT_CONTACT = 4  # contact mode of the bit: bitrock.OFF_BOTTOM, DRILLING or STALLED
HOLE = 5  # axial bit displacement at the hole bottom, m (inf: the bit never reaches the rock)
BIT_SPEED_GUESS = 6  # bit speed of the last bit solve, rad/s (its next initial guess)
MEAN_WOB_GUESS = 7  # mean-law WOB of the last bit solve, N (its next initial guess)
WOB = 8  # weight on bit, N
TOB = 9  # torque on bit, N m
TOP_TORQUE = 10  # top-drive torque, N m (mean of the last two multipliers)
LAST_MULTIPLIER = 11  # raw Lagrange multiplier of the top rotation at the last step, N m
CONTRACTION = 12  # contraction factor of the fixed point, as last measured (inf: not yet)
LAST_RAW_WOB = 13  # raw bit reaction of the last step, N (a stall publishes the mean)
STATIC_WOB = 14  # static WOB f_c of the current hook load (compensation at the bit), N
WOB_SETPOINT = 15  # WOB setpoint, N: STATIC_WOB follows it at operation.wob_rate
BIT_U = 16  # axial bit displacement, m (positive down)
BLOCK_POSITION = 17  # axial displacement of the top of the string (the block, the hook), m
BLOCK_VELOCITY = 18  # its velocity, m/s (positive down)
LINE_POSITION = 19  # drawworks' end of the drill line, in block travel, m (positive down)
LINE_SPEED = 20  # its speed, m/s
BLOCK_SETPOINT = 21  # commanded block velocity, m/s: LINE_SPEED follows it at BLOCK_ACCEL
BLOCK_ACCEL = 22  # acceleration limit of the drawworks, m/s^2
LINE_STIFFNESS = 23  # axial stiffness of the drill line, N/m (0: hook_load, no line)
N_STATE = 24

# Counters since the last reset, int64.
STEPS = 0  # steps taken
ITERATIONS = 1  # fixed-point iterations in total
LAST_ITERATIONS = 2  # fixed-point iterations of the last step
MAX_ITERATIONS = 3  # most fixed-point iterations in one step
HALVINGS = 4  # steps split in two after a failed fixed point
UNMEASURED_STEPS = 5  # steps accepted on the contraction estimate since it was last measured
N_COUNTERS = 6


def new_state() -> np.ndarray:
    """A zero state vector, the contraction factor not yet measured."""
    state = np.zeros(N_STATE)
    state[CONTRACTION] = np.inf
    return state


def new_counters() -> np.ndarray:
    """Zero counters."""
    return np.zeros(N_COUNTERS, dtype=np.int64)
