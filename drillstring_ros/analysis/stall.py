"""The stick phase of stick-slip, one rule: a bit turning slower than ``STALL_RATIO`` times
the top-drive speed sticks."""

from __future__ import annotations

import numpy as np

STALL_RATIO = 0.1


def sticking(bit_speed, top_speed):
    """Whether the bit sticks (a bool, or a bool array for arrays of speeds in rad/s)."""
    return np.asarray(bit_speed) < STALL_RATIO * np.asarray(top_speed)
