"""The nodal fields the step loop keeps beside q, v, a (integrator module docstring): a run is
the same bit for bit however it is split into calls, and the fields stay those of the state."""

from __future__ import annotations

import numpy as np

import drillstring_ros as ds
from drillstring_ros.dynamics.forces.projection import nodal_fields
from drillstring_ros.dynamics.step.stages import REPROJECT_STEPS


def test_a_run_is_the_same_however_it_is_split_into_calls() -> None:
    one, steps, periods = (ds.Simulator(ds.load_config()) for _ in range(3))
    one.step(1.0)
    for k in range(1, 101):
        steps.step(k * 0.01)
    period_steps = round(0.01 / periods.dt)
    left = 100
    while left:  # calls of 7 periods, in compiled calls of as many run_steps
        samples, error = periods.periods(min(7, left), period_steps)
        assert error is None
        left -= len(samples)
    for sim in (steps, periods):
        assert sim.time == one.time
        for name in ('q', 'v', 'a', 'fields', 'slots'):
            assert np.array_equal(getattr(sim.state, name), getattr(one.state, name)), name


def test_the_kept_fields_are_those_of_the_state() -> None:
    sim = ds.Simulator(ds.load_config())
    for t in (0.5, 1.5, 3.0):
        sim.step(t)
        while sim.stats.steps % REPROJECT_STEPS != REPROJECT_STEPS - 1:  # the most advanced
            sim.step(sim.time + sim.dt)
        fresh = nodal_fields(sim.state.q, sim.state.v, sim.state.a, sim.forces.modes)
        assert np.array_equal(sim.state.fields[0], fresh[0])  # the displacement: projected
        for k, bound in ((1, 1e-10), (2, 1e-7)):  # velocity, acceleration: by the recursion
            scale = np.abs(fresh[k]).max()
            assert scale > 0.0
            assert np.abs(sim.state.fields[k] - fresh[k]).max() <= bound * scale
