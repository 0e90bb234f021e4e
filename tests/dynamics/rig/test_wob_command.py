"""The WOB command in the simulator: validation, the hook load and the reduced stiffness of the
new static state (against the FE model assembled at that WOB), and a WOB step 100 -> 150 kN
whose mean WOB settles at the setpoint and whose ROP moves to the bit-rock law's value."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring_ros.config import load_config, replace
from drillstring_ros.dynamics.bit.law import forward_rop
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.model.modal import modal_analysis

CONTROL_PERIOD = 0.01  # s
STEP_TIME = 1.0  # s, the setpoint goes 100 -> 150 kN
STEADY_FROM = 12.0  # s: ramp of 5 s at 10 kN/s, then a few axial-torsional settling times
END = 18.0  # s


@pytest.fixture(scope='module')
def cfg():
    # 3 rad/s: the stick-slip map's point without stick-slip at 100 and 150 kN, so that the
    # mean ROP is the law at the mean bit speed.
    return replace(load_config(), operation={'top_speed': 3.0})


@pytest.fixture(scope='module')
def sim(cfg):
    return Simulator(cfg)


@pytest.mark.parametrize(
    ('wob', 'message'),
    [
        (math.nan, 'finite'),
        (math.inf, 'finite'),
        (-1.0, 'negative'),
        (401e3, 'max_wob'),
        (350e3, 'helical buckling'),
    ],
)
def test_bad_wob_setpoints_are_rejected(sim, wob, message):
    before = sim.wob_setpoint
    with pytest.raises(ValueError, match=message):
        sim.set_wob_setpoint(wob)
    assert sim.wob_setpoint == before


def test_buckling_bound_is_the_helical_load_of_the_bottom_section(sim, cfg):
    model = sim.basis.model
    w = model.prestress.load[-1]
    assert sim.buckling_wob == pytest.approx(5.55 * (model.E[-1] * model.I[-1] * w * w) ** (1 / 3))
    assert cfg.operation.initial_wob < sim.buckling_wob < cfg.operation.max_wob


def test_reduced_stiffness_is_the_projection_of_the_model_at_the_new_wob(cfg):
    sim = Simulator(cfg)
    phi = sim.basis.phi
    new = modal_analysis(replace(cfg, operation={'initial_wob': 150e3})).model
    for reduced, full in zip(sim.reduced.matrices(150e3), (new.K, new.C), strict=True):
        exact = phi.T @ full @ phi
        assert np.abs(reduced - exact).max() <= 1e-12 * np.abs(exact).max()


@pytest.fixture(scope='module')
def wob_step(cfg):
    sim = Simulator(cfg)
    hook0 = sim.hook_load
    rows = []
    for i in range(1, int(round(END / CONTROL_PERIOD)) + 1):
        t = i * CONTROL_PERIOD
        if t > STEP_TIME - 1e-9 and sim.wob_setpoint != 150e3:
            sim.set_wob_setpoint(150e3)
        s = sim.step(t, lateral=False)
        rows.append((t, s.wob, s.rop, s.bit_speed, s.hook_load))
    return sim, hook0, np.array(rows)


def test_wob_step_mean_wob_settles_at_the_setpoint(wob_step, cfg):
    sim, hook0, a = wob_step
    t, wob, hook = a[:, 0], a[:, 1], a[:, 4]
    before = t <= STEP_TIME
    assert wob[before].mean() == pytest.approx(100e3, rel=2e-3)
    steady = t >= STEADY_FROM
    assert wob[steady].mean() == pytest.approx(150e3, rel=2e-3)
    # The hook load ramps at the drawworks rate, then holds buoyed weight - drag - setpoint.
    assert np.all(hook[steady] == hook0 - 50e3)
    ramp = cfg.operation.wob_rate * CONTROL_PERIOD
    assert np.all(np.abs(np.diff(hook)) <= ramp * (1 + 1e-9))


def test_wob_step_rop_moves_to_the_law(wob_step):
    sim, _, a = wob_step
    t, wob, rop, w = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    p = sim.law.params
    for window in (t <= STEP_TIME, t >= STEADY_FROM):
        law = float(forward_rop(wob[window].mean(), w[window].mean(), p))
        assert rop[window].mean() == pytest.approx(law, rel=0.02)
    assert rop[t >= STEADY_FROM].mean() > 1.3 * rop[t <= STEP_TIME].mean()
