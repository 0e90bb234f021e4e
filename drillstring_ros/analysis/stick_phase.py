"""The stick phase of stick-slip, one rule: a bit turning slower than ``STICK_RATIO`` times
the top-drive speed sticks. (Not the bit-contact mode ``stalled`` of a sample: a bit held on
the rock at ROP = 0.) The metric ``stall_fraction`` is the share of time in this phase."""

from __future__ import annotations

import numpy as np

STICK_RATIO = 0.1


def sticking(bit_speed, top_speed):
    """Whether the bit sticks (a bool, or a bool array for arrays of speeds in rad/s)."""
    return np.asarray(bit_speed) < STICK_RATIO * np.asarray(top_speed)
