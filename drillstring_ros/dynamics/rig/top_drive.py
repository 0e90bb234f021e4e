"""A top drive with dynamics: rotor inertia, a PI speed loop and a motor torque limit (no ROS).

The rotor (inertia ``J``, kg m^2, referred to the quill) carries the motor torque ``T_m`` and
the reaction of the string ``T_s`` (the torque the drive applies to the string, N m):

    J dw/dt = T_m - T_s,    T_m = kp (w_sp - w) + I,    dI/dt = ki (w_sp - w),

with ``|T_m| <= max_torque``. On a rigid rotor (``T_s`` constant) the closed loop is
``w / w_sp = (kp s + ki) / (J s^2 + kp s + ki)``: natural frequency ``sqrt(ki / J)`` rad/s and
damping ratio ``kp / (2 sqrt(ki J))``; the integral makes the steady speed error zero.

:func:`drive_step` advances one step with the trapezoidal rule (A-stable, second order, the rule
the simulator's Newmark step uses for the top rotation), the setpoint and the string torque
held over the step. It is compiled and works on a small state array so that the integrator can
call it in place of its kinematic rate limiter; :class:`TopDrive` wraps it for Python callers.
While the motor torque is at the limit the integral is held (conditional integration).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drillstring_ros.config import TopDrive as TopDriveConfig

# Slots of the drive state array.
SPEED = 0  # rotor (quill) speed, rad/s
INTEGRAL = 1  # integral term I of the PI loop, N m
TORQUE = 2  # motor torque at the end of the last step, N m
N_DRIVE_STATE = 3

# Slots of the drive parameter array.
INERTIA = 0
KP = 1
KI = 2
MAX_TORQUE = 3


def drive_params(cfg: TopDriveConfig) -> np.ndarray:
    """Parameter array of :func:`drive_step` from the ``top_drive`` configuration."""
    return np.array([cfg.inertia, cfg.kp, cfg.ki, cfg.max_torque])


def drive_state(speed: float, string_torque: float) -> np.ndarray:
    """A drive turning steadily at ``speed`` (rad/s) against ``string_torque`` (N m): the
    integral carries the load, so the loop starts in equilibrium."""
    st = np.zeros(N_DRIVE_STATE)
    st[SPEED] = speed
    st[INTEGRAL] = string_torque
    st[TORQUE] = string_torque
    return st


@njit(cache=True)
def drive_step(state, params, setpoint, string_torque, dt):
    """Advance the drive ``state`` in place over ``dt`` (s) toward ``setpoint`` (rad/s) against
    ``string_torque`` (N m); returns the new rotor speed (rad/s)."""
    inertia, kp, ki, t_max = params[INERTIA], params[KP], params[KI], params[MAX_TORQUE]
    w0 = state[SPEED]
    i0 = state[INTEGRAL]
    gain = kp + 0.5 * dt * ki  # torque per unit of the mid-step speed error
    error0 = setpoint - w0
    dw = (dt / inertia) * (gain * error0 + i0 - string_torque)
    dw /= 1.0 + 0.5 * dt * gain / inertia
    mid_error = error0 - 0.5 * dw
    motor = gain * mid_error + i0  # mid-step motor torque
    if abs(motor) <= t_max:
        i1 = i0 + dt * ki * mid_error
        w1 = w0 + dw
        torque = kp * (setpoint - w1) + i1
    else:
        torque = math.copysign(t_max, motor)
        i1 = i0
        w1 = w0 + dt * (torque - string_torque) / inertia
    state[SPEED] = w1
    state[INTEGRAL] = i1
    state[TORQUE] = min(max(torque, -t_max), t_max)
    return w1


def natural_frequency(cfg: TopDriveConfig) -> float:
    """Natural frequency of the speed loop on the rotor alone, sqrt(ki / J), rad/s."""
    return math.sqrt(cfg.ki / cfg.inertia)


def damping_ratio(cfg: TopDriveConfig) -> float:
    """Damping ratio of the speed loop on the rotor alone, kp / (2 sqrt(ki J))."""
    return cfg.kp / (2.0 * math.sqrt(cfg.ki * cfg.inertia))


class TopDrive:
    """A PI top drive advanced step by step; the measured speed is the rotor speed."""

    def __init__(self, cfg: TopDriveConfig, speed: float = 0.0, string_torque: float = 0.0):
        self.config = cfg
        self.params = drive_params(cfg)
        self.state = drive_state(speed, string_torque)

    @property
    def speed(self) -> float:
        """Measured rotor speed, rad/s."""
        return float(self.state[SPEED])

    @property
    def motor_torque(self) -> float:
        """Motor torque at the end of the last step, N m (within +-max_torque)."""
        return float(self.state[TORQUE])

    def step(self, dt: float, setpoint: float, string_torque: float) -> float:
        """Advance ``dt`` s toward ``setpoint`` (rad/s) against ``string_torque`` (N m, the
        torque the drive applies to the string); returns the new speed (rad/s)."""
        return float(drive_step(self.state, self.params, setpoint, string_torque, dt))
