"""Formation layers by measured depth: the bit-rock law of the layer the hole bottom is in.

The law's coefficients (``formation.layers``: a top as a measured depth and any of a1..a5) go
to the compiled step as its parameters, so a layer is entered between compiled calls: the
simulator advances no further in one call than the hole bottom can go without reaching the
next top (at the larger of ``law.ROP_MAX`` and twice the current ROP). Near a top it thus
advances one step at a time (``Simulator.periods`` one period, through ``step``'s path) and
enters the new layer at the first step after the crossing: the new law starts at most one step
(2.5 ms, about 6 micrometres of hole at 2.5 mm/s) late. A hole bottom faster than that bound
enters the layer at the end of the call that crossed it.
"""

from __future__ import annotations

import bisect
import dataclasses
import math

import numpy as np

from drillstring_ros.config import Config
from drillstring_ros.dynamics.bit.law import ROP_MAX, BitLaw


class LayerLaws:
    """The bit-rock laws of one germ in every layer; index 0 is the rock above the first top
    (the ``bit_rock`` section's law, name '')."""

    def __init__(self, config: Config, germ: np.ndarray) -> None:
        layers = config.formation.layers
        self.tops = [layer.top for layer in layers]
        self.names = ['', *(layer.name for layer in layers)]
        rock = config.bit_rock
        self.laws = [BitLaw.from_config(rock, germ)] + [
            BitLaw.from_config(dataclasses.replace(rock, **layer.changes()), germ)
            for layer in layers
        ]

    def index_at(self, hole_depth: float) -> int:
        """The layer of a hole bottom at measured depth ``hole_depth`` (m): the last whose
        top is at or above it (0: above every top)."""
        return bisect.bisect_right(self.tops, hole_depth)

    def safe_steps(self, hole_depth: float, rop: float, dt: float, most: int) -> int:
        """How many steps of ``dt`` (s), up to ``most``, the hole bottom at ``hole_depth`` (m)
        drilled at ``rop`` (m/s) can take without reaching the next top (at least 1)."""
        i = self.index_at(hole_depth)
        if i == len(self.tops) or not math.isfinite(hole_depth):
            return most
        reach = max(ROP_MAX, 2.0 * abs(rop)) * dt
        return max(1, min(most, int((self.tops[i] - hole_depth) / reach)))
