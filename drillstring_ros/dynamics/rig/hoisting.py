"""The travelling block on the drill line (``hoisting.model: block``; docs/theory.md §11).

The block, hook and top drive (mass m_b) move with the top of the string; the drill line and
derrick join them to the drawworks as an axial spring of stiffness k. The drawworks pays out
the line: its end z_c (in block travel, positive down) moves at a speed that follows the
commanded block velocity within the acceleration limit. In the coordinates of the static state
(the line carrying its static hook load H_0, the block at rest) the line adds

    m_b phi_t phi_t^T to M_r,   k phi_t phi_t^T to K_r,   k z_c(t) phi_t to the load,

phi_t the modes at the top's axial DOF, and the hook load is the line's force
H = H_0 + k (u_top - z_c), read by a weight indicator tared with the block hanging. The spring
and the mass are in the implicit step's operators; z_c(t) is a prescribed input known at the
end of every step (not a force lagged by a period). Under ``hook_load`` (the paper's case) k = 0
and m_b = 0: the top carries the commanded hook force and the step is unchanged.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillstring_ros.config import Hoisting
from drillstring_ros.dynamics.step.state import (
    BLOCK_ACCEL,
    BLOCK_POSITION,
    BLOCK_SETPOINT,
    BLOCK_VELOCITY,
    LINE_POSITION,
    LINE_SPEED,
    LINE_STIFFNESS,
)


def block_command_problem(velocity: float, hoisting: Hoisting) -> str | None:
    """Why a block velocity command (m/s, positive lowers) is refused, in one line; None when
    it is accepted."""
    if hoisting.model != 'block':
        return (
            f'block velocity commands need hoisting.model block (it is {hoisting.model}): '
            'command the WOB'
        )
    if not math.isfinite(velocity):
        return f'block velocity must be finite, got {velocity}'
    if abs(velocity) > hoisting.max_block_speed:
        return (
            f'block velocity {velocity} m/s exceeds hoisting.max_block_speed '
            f'{hoisting.max_block_speed} m/s'
        )
    return None


def with_block(Mr: np.ndarray, Kr: np.ndarray, top_axial: np.ndarray, hoisting: Hoisting):
    """The reduced mass and stiffness (n, n) with the block's mass and the line's stiffness on
    the top's axial modes ``top_axial`` (n,); unchanged under ``hook_load``."""
    if hoisting.model != 'block':
        return Mr, Kr
    outer = np.outer(top_axial, top_axial)
    mass = np.ascontiguousarray(Mr + hoisting.block_mass * outer)
    return mass, np.ascontiguousarray(Kr + hoisting.line_stiffness * outer)


def set_line(state: np.ndarray, hoisting: Hoisting) -> None:
    """The line's slots of a new state: at rest, at its start, its stiffness and acceleration
    limit (stiffness 0 under ``hook_load``)."""
    block = hoisting.model == 'block'
    state[LINE_STIFFNESS] = hoisting.line_stiffness if block else 0.0
    state[BLOCK_ACCEL] = hoisting.max_block_accel
    state[LINE_POSITION] = state[LINE_SPEED] = state[BLOCK_SETPOINT] = 0.0


def line_force(row) -> float:
    """The line's force beyond its static value (N) of a state or record row:
    k (u_top - z_c)."""
    return row[LINE_STIFFNESS] * (row[BLOCK_POSITION] - row[LINE_POSITION])


@njit(cache=True)
def line_step(state, dt):
    """(speed m/s, position m, load N) of the line's end at the end of the next step of dt:
    the speed approaches the block setpoint within the acceleration limit, the position by
    the trapezoidal rule, the load k z_c on the top's axial DOF."""
    speed = state[LINE_SPEED]
    most = state[BLOCK_ACCEL] * dt
    new_speed = speed + min(max(state[BLOCK_SETPOINT] - speed, -most), most)
    position = state[LINE_POSITION] + 0.5 * dt * (speed + new_speed)
    return new_speed, position, state[LINE_STIFFNESS] * position


@njit(cache=True)
def add_line_response(q_free, line_response, load):
    """q_free (n,) += the response to the line's load ``load`` (N): ``line_response`` (n,)
    is that to a unit load (records.StepOperators)."""
    for i in range(q_free.size):
        q_free[i] += line_response[i] * load


@njit(cache=True)
def commit_block(state, top_axial, q, v, axial, line_speed, line_position):
    """After a converged step: the block's position and velocity (the top's axial
    displacement: ``top_axial`` (n,) the modes there, summed over the axial coordinates
    ``axial``, the other families having none there) and the line's end."""
    u = w = 0.0
    for k in axial:
        u += top_axial[k] * q[k]
        w += top_axial[k] * v[k]
    state[BLOCK_POSITION] = u
    state[BLOCK_VELOCITY] = w
    state[LINE_SPEED] = line_speed
    state[LINE_POSITION] = line_position
