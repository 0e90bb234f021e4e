"""The fixed point stops after one iteration only on a measured contraction, within tolerance."""

from __future__ import annotations

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.dynamics.step.stages import REMEASURE_STEPS

DURATION = 1.0  # s


def series(config, duration: float = DURATION):
    """Bit speed, rop and the iterations of every step of the paper case."""
    sim = ds.Simulator(config)
    rows = []
    for k in range(1, round(duration / sim.dt) + 1):
        s = sim.step(k * sim.dt)
        rows.append((s.bit_speed, s.rop, s.iterations))
    return np.array(rows), sim.stats


@pytest.fixture(scope='module')
def default_run():
    return series(ds.load_config())


def test_most_steps_take_one_iteration_and_the_estimate_is_remeasured(default_run):
    rows, stats = default_run
    iterations = rows[:, 2].astype(int)
    assert stats.mean_iterations < 1.2
    assert iterations[0] >= 2  # nothing measured yet at the first step
    one = np.flatnonzero(iterations == 1)
    assert one.size > 0.8 * iterations.size
    # No run of one-iteration steps longer than REMEASURE_STEPS.
    runs = np.diff(np.flatnonzero(np.diff(np.r_[0, iterations == 1, 0]) != 0))[::2]
    assert runs.max() == REMEASURE_STEPS


def test_one_iteration_steps_stay_within_the_tolerance_of_the_fixed_point(default_run):
    rows, _ = default_run
    tight = replace(ds.load_config(), integrator={'tolerance': 1e-14})
    converged, stats = series(tight)
    assert stats.mean_iterations >= 2.0  # the estimate never meets a 1e-14 tolerance here
    for col in (0, 1):
        scale = np.abs(converged[:, col]).max()
        assert np.abs(rows[:, col] - converged[:, col]).max() < 1e-6 * scale
