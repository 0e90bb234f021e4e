"""Simulator.reset: a new germ (seed, realization, delta) on the kept model, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.dynamics import reduced as reduced_module
from drillstring_ros.dynamics.bit.germ import germ_for

STEPS = (0.1, 0.2, 0.3)  # s, sample times compared after the reset


@pytest.fixture(scope='module')
def config():
    return ds.load_config()


def with_germ(config, delta: float, seed: int):
    return replace(config, uncertainty={'delta': delta, 'seed': seed})


def trajectory(sim: ds.Simulator) -> list:
    """The samples at the reset and at STEPS, then the final generalized state."""
    samples = [sim.sample()] + [sim.step(t) for t in STEPS]
    return samples + [sim.state.q.copy(), sim.state.v.copy(), sim.state.a.copy(), sim.stats.steps]


def assert_same(a: list, b: list) -> None:
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)
            continue
        if not dataclasses.is_dataclass(x):
            assert x == y
            continue
        for f in dataclasses.fields(x):
            u, v = getattr(x, f.name), getattr(y, f.name)
            if isinstance(u, np.ndarray):
                np.testing.assert_array_equal(u, v, err_msg=f.name)
            else:
                assert u == v, f.name


@pytest.fixture()
def used(config):
    """A simulator of (delta 0.1, seed 3, realization 0) that has run."""
    sim = ds.Simulator(with_germ(config, 0.1, 3), realization=0)
    sim.step(0.25)
    return sim


def reset_on_kept_model(sim: ds.Simulator, **germ) -> None:
    """``sim.reset(**germ)``, failing if it builds a modal basis or new step operators."""
    basis, ops = sim.basis, sim.step_model(sim.dt)

    def forbidden(*args, **kwargs):
        raise AssertionError('the modal basis was rebuilt')

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(reduced_module, 'modal_analysis', forbidden)
        sim.reset(**germ)
    assert sim.basis is basis and sim.step_model(sim.dt) is ops


def test_new_realization_is_the_fresh_simulator_bit_for_bit(config, used):
    reset_on_kept_model(used, realization=2)
    np.testing.assert_array_equal(used.germ, germ_for(0.1, 3, 2))
    got = trajectory(used)
    assert_same(got, trajectory(ds.Simulator(with_germ(config, 0.1, 3), realization=2)))


def test_new_delta_and_seed_are_the_fresh_simulator_bit_for_bit(config, used):
    reset_on_kept_model(used, seed=5, realization=1, delta=0.3)
    assert used.config.uncertainty.delta == 0.3 and (used.seed, used.realization) == (5, 1)
    got = trajectory(used)
    assert_same(got, trajectory(ds.Simulator(with_germ(config, 0.3, 5), realization=1)))


def test_delta_zero_is_the_mean_model(config, used):
    reset_on_kept_model(used, delta=0.0)
    np.testing.assert_array_equal(used.germ, np.eye(2))
    assert_same(trajectory(used), trajectory(ds.Simulator(with_germ(config, 0.0, 3))))


def test_plain_reset_keeps_the_germ_and_restarts(config, used):
    germ = used.germ.copy()
    reset_on_kept_model(used)
    np.testing.assert_array_equal(used.germ, germ)
    assert used.time == 0.0 and used.stats.steps == 0
    assert_same(trajectory(used), trajectory(ds.Simulator(with_germ(config, 0.1, 3))))


def test_inadmissible_delta_changes_nothing(used):
    before = (used.config, used.germ.copy(), used.time)
    with pytest.raises(ValueError, match=r'uncertainty\.delta'):
        used.reset(delta=0.7)
    assert used.config == before[0] and used.time == before[2]
    np.testing.assert_array_equal(used.germ, before[1])
