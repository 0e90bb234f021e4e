"""What the simulator reports: its solver's failure and counters, and samples of record rows."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillstring_ros.dynamics.bit.law import STALLED
from drillstring_ros.dynamics.step import state as slot
from drillstring_ros.dynamics.step.periods import (
    RECORD_BIT_SPEED,
    RECORD_ITERATIONS,
    RECORD_ROP,
    RECORD_TOP_TORQUE,
)
from drillstring_ros.stream import Sample

_NEW = object.__new__


class SolverError(RuntimeError):
    """A step did not converge even with step halving; the simulator kept its last good state."""


@dataclass(frozen=True)
class SolverStats:
    """Counters of the integrator since the last reset."""

    steps: int
    iterations: int
    last_iterations: int
    max_iterations: int
    halvings: int
    wall_time: float  # s spent in step()

    @classmethod
    def of(cls, counters: np.ndarray, wall_time: float) -> SolverStats:
        """The stats of the integrator's ``counters`` (state.STEPS.. slots), ``wall_time`` s."""
        n = counters
        steps, iterations = int(n[slot.STEPS]), int(n[slot.ITERATIONS])
        last, most, halvings = (
            int(n[k]) for k in (slot.LAST_ITERATIONS, slot.MAX_ITERATIONS, slot.HALVINGS)
        )
        return cls(steps, iterations, last, most, halvings, wall_time)

    @property
    def mean_iterations(self) -> float:
        """Mean fixed-point iterations per step."""
        return self.iterations / self.steps if self.steps else 0.0


def record_sample(
    row: list,
    contact: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    radial: np.ndarray,
    depths: tuple[float, float],
    hook_load: float,
    layer: str,
) -> Sample:
    """The sample of a record row (``periods.N_RECORD`` values), its contact flags, lateral
    profiles (m), ``depths`` = (the hole bottom's axial displacement at the start, the measured
    depth of a zero axial displacement) (m), the hook load (N) and the formation layer.

    Its fields are set at once rather than by the frozen dataclass's ``__init__``, which sets
    each through ``object.__setattr__`` (0.4 us against 3.2 us a sample, on the stepping
    thread); the sample is the same (equal, frozen)."""
    sample = _NEW(Sample)
    sample.__dict__.update(
        time=row[slot.TIME],
        bit_speed=row[RECORD_BIT_SPEED],
        rop=row[RECORD_ROP],
        wob=row[slot.WOB],
        torque=row[slot.TOB],
        depth=row[slot.HOLE] - depths[0],
        on_bottom=row[slot.BIT_CONTACT] > 0.5,
        top_speed=row[slot.TOP_SPEED],
        top_setpoint=row[slot.SETPOINT],
        top_torque=float(row[RECORD_TOP_TORQUE]),
        hook_load=hook_load,
        lateral_y=y,
        lateral_z=z,
        radial=radial,
        contact=contact,
        iterations=int(row[RECORD_ITERATIONS]),
        stalled=row[slot.BIT_CONTACT] == STALLED,
        block_position=row[slot.BLOCK_POSITION],
        block_velocity=row[slot.BLOCK_VELOCITY],
        bit_depth=row[slot.BIT_U] + depths[1],
        hole_depth=row[slot.HOLE] + depths[1],
        layer=layer,
    )
    return sample
