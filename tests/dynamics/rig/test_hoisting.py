"""The travelling block on the drill line (hoisting.model block) and the off-bottom start.

Closed forms it is held to: off bottom the hook load is the string's buoyed weight (Archimedes,
sum of A (rho - rho_f) g L over the sections); with the block held the WOB falls by the
stiffness of the line and string in series, 1 / (1/k + sum L / (E A)), per metre drilled."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring_ros.config import load_config, replace
from drillstring_ros.dynamics.batch.rows import Batch
from drillstring_ros.dynamics.bit.law import forward_rop
from drillstring_ros.dynamics.rig.hoisting import block_command_problem
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.dynamics.step import state as slot

PERIOD_STEPS = 4  # 10 ms control periods at dt = 2.5 ms
CLEARANCE = 0.02  # m
LOWERING = 0.01  # m/s, the block's speed to tag the bottom


@pytest.fixture(scope='module')
def block_cfg():
    # Axial-torsional at 3 rad/s: no stick-slip at 100 kN (the stick-slip map), so that the
    # means are those of steady drilling.
    cfg = load_config()
    return replace(
        cfg, physics={'lateral': False}, operation={'top_speed': 3.0}, hoisting={'model': 'block'}
    )


def buoyed_weight(cfg) -> float:
    """The string's weight in the mud, N."""
    rho, rho_f, g = cfg.material.density, cfg.fluid.density, cfg.gravity
    return sum(
        math.pi / 4 * (s.outer_diameter**2 - s.inner_diameter**2) * s.length * (rho - rho_f) * g
        for s in cfg.geometry.sections
    )


def series_stiffness(cfg) -> float:
    """Axial stiffness (N/m) at the bit of the line and the string in series, the top held."""
    e = cfg.material.young_modulus
    string = sum(
        s.length / (e * math.pi / 4 * (s.outer_diameter**2 - s.inner_diameter**2))
        for s in cfg.geometry.sections
    )
    return 1.0 / (1.0 / cfg.hoisting.line_stiffness + string)


def run(sim: Simulator, until: float) -> list:
    """The samples of every control period up to ``until`` (s)."""
    samples = []
    while sim.time < until - 1e-9:
        batch, error = sim.periods(25, PERIOD_STEPS)
        assert error is None
        samples += batch
    return samples


def test_block_commands_are_checked(block_cfg):
    hoisting = block_cfg.hoisting
    assert block_command_problem(0.5, hoisting) is None
    assert block_command_problem(-1.0, hoisting) is None
    assert 'finite' in block_command_problem(math.nan, hoisting)
    assert 'max_block_speed' in block_command_problem(-1.5, hoisting)
    hook = load_config().hoisting
    assert 'hoisting.model block' in block_command_problem(0.1, hook)
    sim = Simulator(block_cfg)
    for bad in (math.inf, 2.0):
        with pytest.raises(ValueError, match='block velocity'):
            sim.set_block_velocity(bad)
    with pytest.raises(ValueError, match='command the block'):
        sim.set_wob_setpoint(120e3)
    sim = Simulator(replace(block_cfg, hoisting={'model': 'hook_load'}))
    with pytest.raises(ValueError, match='hoisting.model block'):
        sim.set_block_velocity(0.01)


def test_a_batch_refuses_the_block_and_formation_layers(block_cfg):
    with pytest.raises(ValueError, match='hook_load without formation.layers'):
        Batch([Simulator(block_cfg)])
    layered = replace(
        block_cfg,
        hoisting={'model': 'hook_load'},
        formation={'layers': [{'name': 'hard', 'top': 1700.0, 'a2': 1e-8}]},
    )
    with pytest.raises(ValueError, match='formation.layers'):
        Batch([Simulator(layered)])


@pytest.fixture(scope='module')
def off_bottom(block_cfg):
    """An off-bottom start, the block held 2 s, lowered at LOWERING until the bit tags, then at
    5 cm/s for 2.5 s, held 3 s, raised at 5 cm/s for 4 s: (config, samples of each phase)."""
    cfg = replace(block_cfg, operation={'start': 'off_bottom', 'off_bottom_clearance': CLEARANCE})
    sim = Simulator(cfg)
    hanging = run(sim, 2.0)
    sim.set_block_velocity(LOWERING)
    lowering = []
    while not (lowering and lowering[-1].on_bottom):
        lowering += run(sim, sim.time + 0.01)
        assert sim.time < 5.0, 'the bit did not tag the bottom'
    sim.set_block_velocity(0.05)
    lowering += run(sim, sim.time + 2.5)
    sim.set_block_velocity(0.0)
    held = run(sim, sim.time + 3.0)
    sim.set_block_velocity(-0.05)
    raised = run(sim, sim.time + 4.0)
    return cfg, hanging, lowering, held, raised


def test_off_bottom_the_hook_load_is_the_buoyed_weight(off_bottom):
    cfg, hanging, *_ = off_bottom
    weight = buoyed_weight(cfg)
    hook = np.array([s.hook_load for s in hanging])
    assert np.all(np.abs(hook / weight - 1.0) < 0.01), (hook.min(), hook.max(), weight)
    assert not any(s.on_bottom for s in hanging)
    assert all(s.wob == 0.0 and s.torque == 0.0 for s in hanging)
    assert all(s.bit_speed > 2.5 for s in hanging[100:])  # turning (3 rad/s) in the air
    assert hanging[0].hole_depth == pytest.approx(1600.0 + CLEARANCE, abs=1e-9)
    assert all(abs(s.bit_depth - 1600.0) < 1e-3 for s in hanging)


def test_lowering_tags_the_bottom_and_raising_lifts_the_bit_off(off_bottom):
    cfg, hanging, lowering, held, raised = off_bottom
    tag = next(s for s in lowering if s.on_bottom)
    # 2 cm at 1 cm/s from t = 2 s, and the axial lag of the bit behind the block.
    assert 3.9 < tag.time < 4.8
    assert tag.bit_depth == pytest.approx(tag.hole_depth, abs=1e-4)
    assert tag.hole_depth == pytest.approx(1600.0 + CLEARANCE, abs=1e-4)
    # Then 12.5 cm more at 5 cm/s: the WOB builds through the line and the string in series
    # (97 kN; 7 % more on the default basis, below), the bit drills (above a1/a2 = 60 kN the
    # law's ROP is positive).
    build = 0.125 * series_stiffness(cfg)
    wob = np.mean([s.wob for s in held])
    assert 0.9 * build < wob < 1.2 * build, (wob, build)
    assert all(s.on_bottom for s in held)
    assert held[-1].hole_depth > tag.hole_depth + 0.005
    # Raised: the stretch given back, the bit leaves the rock and rises.
    assert not raised[-1].on_bottom and raised[-1].wob == 0.0
    assert raised[-1].bit_depth < raised[-1].hole_depth - 0.03
    assert raised[-1].block_position < held[-1].block_position - 0.15


def test_in_steady_drilling_the_surface_wob_is_the_bit_wob(block_cfg, off_bottom):
    hook_off = np.mean([s.hook_load for s in off_bottom[1]])
    sim = Simulator(block_cfg)
    speed = forward_rop(100e3, 3.0, sim.law.params)
    sim.set_block_velocity(speed)
    samples = [s for s in run(sim, 20.0) if s.time > 10.0]
    surface = hook_off - np.mean([s.hook_load for s in samples])
    bit = np.mean([s.wob for s in samples])
    assert surface == pytest.approx(bit, rel=0.02)
    assert bit == pytest.approx(100e3, rel=0.05)
    travel = samples[-1].block_position - samples[0].block_position
    assert travel / (samples[-1].time - samples[0].time) == pytest.approx(speed, rel=0.02)


def drill_off_slope(cfg, until: float = 30.0) -> float:
    """-dWOB / d(hole depth) (N/m) with the block held on bottom, fitted over 5..until s."""
    samples = [s for s in run(Simulator(cfg), until) if s.time >= 5.0]
    depth = np.array([s.hole_depth for s in samples])
    wob = np.array([s.wob for s in samples])
    assert wob[-1] < 0.8 * wob[0]  # it drills off
    return -np.polyfit(depth, wob, 1)[0]


def test_drill_off_follows_the_line_and_string_compliance(block_cfg):
    # With every axial mode of the mesh the reduced axial model is the FE model, whose bar
    # elements give the exact static compliance.
    complete = replace(block_cfg, discretization={'modes': {'axial': 56}})
    assert drill_off_slope(complete) == pytest.approx(series_stiffness(block_cfg), rel=0.01)


def test_drill_off_on_the_default_basis_is_its_reduced_stiffness(block_cfg):
    # The paper's 3 elastic free-free axial modes: the bit's static compliance with the top on
    # the line is that of the reduced model, 7 % stiffer than the continuous string.
    sim = Simulator(block_cfg)
    axial = np.flatnonzero(sim.basis.family == 'axial')
    bit = sim.reduced.bit_modes[axial, 0]
    static_wob = float(sim.state.slots[slot.STATIC_WOB])
    stiffness = sim.reduced.matrices(static_wob)[0][np.ix_(axial, axial)]
    reduced = 1.0 / (bit @ np.linalg.solve(stiffness, bit))
    assert drill_off_slope(block_cfg) == pytest.approx(reduced, rel=0.005)
    assert reduced / series_stiffness(block_cfg) == pytest.approx(1.071, abs=0.002)


def test_off_bottom_under_hook_load_a_wob_setpoint_lowers_the_string_to_the_rock(block_cfg):
    cfg = replace(
        block_cfg,
        hoisting={'model': 'hook_load'},
        operation={'start': 'off_bottom', 'off_bottom_clearance': CLEARANCE},
    )
    sim = Simulator(cfg)
    assert sim.wob_setpoint == 0.0
    hanging = run(sim, 1.0)
    assert all(abs(s.hook_load / buoyed_weight(cfg) - 1.0) < 0.01 for s in hanging)
    assert not any(s.on_bottom for s in hanging)
    sim.set_wob_setpoint(100e3)  # the hook load falls at operation.wob_rate: the string moves
    samples = run(sim, 20.0)
    late = [s for s in samples if s.time > 15.0]
    assert all(s.on_bottom for s in late)
    assert np.mean([s.wob for s in late]) == pytest.approx(100e3, rel=0.02)
    assert late[-1].hole_depth > 1600.0 + CLEARANCE + 0.005
