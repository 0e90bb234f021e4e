"""One published state of the simulated rig: what the node, the CLI and the recorders consume."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Sample:
    """The rig at simulation time ``time`` (s). SI units; signs as in the message definitions."""

    time: float
    bit_speed: float  # rad/s
    rop: float  # m/s, axial bit speed, positive downward
    wob: float  # N, compressive positive, >= 0
    torque: float  # N m, torque on bit (resisting), TOB
    depth: float  # m drilled since the start
    on_bottom: bool
    top_speed: float  # rad/s
    top_setpoint: float  # rad/s
    top_torque: float  # N m applied by the top drive
    hook_load: float  # N, tension positive
    lateral_y: np.ndarray  # (n_nodes,) m
    lateral_z: np.ndarray  # (n_nodes,) m
    radial: np.ndarray  # (n_nodes,) m
    contact: np.ndarray  # (n_nodes,) bool
    iterations: int  # fixed-point iterations of the last step
