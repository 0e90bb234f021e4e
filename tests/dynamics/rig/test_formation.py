"""Formation layers: the bit-rock law changes where the hole bottom crosses a layer top.

With a1, a2 and a3 halved the forward law ROP = Z^2 (a2 WOB - a1) + a3 w Z halves at the same
WOB and bit speed, and the hook_load model holds the WOB: the ROP of steady drilling halves."""

from __future__ import annotations

import numpy as np
import pytest

from drillstring_ros.config import ConfigError, load_config, replace
from drillstring_ros.dynamics.simulator import Simulator

TOP = 1600.02  # m, the harder layer's top: 2 cm below the start
PERIOD = 0.01  # s, 4 steps of 2.5 ms


@pytest.mark.parametrize(
    ('layers', 'message'),
    [
        ([{'name': 'a', 'top': 1700.0}, {'name': 'b', 'top': 1650.0}], r'layers\[1\].top'),
        ([{'name': 'a', 'top': 1700.0, 'a2': 0.0}], r'layers\[0\].a2'),
        ([{'name': 'a', 'top': 1700.0, 'a5': -1.0}], r'layers\[0\].a5'),
        ([{'name': 'a', 'top': 1700.0}, {'name': 'a', 'top': 1800.0}], r'layers\[1\].name'),
        ([{'name': 'a', 'top': 1700.0, 'a6': 1.0}], r'layers\[0\].a6: unknown key'),
        ([{'top': 1700.0}], r'layers\[0\].name: missing'),
    ],
)
def test_bad_layers_are_refused_with_one_line_naming_the_key(layers, message):
    with pytest.raises(ConfigError, match=message) as err:
        replace(load_config(), formation={'layers': layers})
    assert '\n' not in str(err.value)


@pytest.fixture(scope='module')
def crossing():
    """Paper's case at 3 rad/s (no stick-slip), axial-torsional, into a layer with a1..a3
    halved; the samples of 22 s advanced 25 periods per call (the node's free-running path)."""
    cfg = load_config()
    rock = cfg.bit_rock
    hard = {'name': 'hard', 'top': TOP, 'a1': rock.a1 / 2, 'a2': rock.a2 / 2, 'a3': rock.a3 / 2}
    cfg = replace(
        cfg,
        physics={'lateral': False},
        operation={'top_speed': 3.0},
        formation={'layers': [{'name': 'soft', 'top': 0.0}, hard]},
    )
    sim = Simulator(cfg)
    samples = []
    while sim.time < 22.0 - 1e-9:
        batch, error = sim.periods(25, 4)
        assert error is None
        samples += batch
    return samples


def test_the_layer_changes_at_the_first_step_after_the_hole_crosses_its_top(crossing):
    names = [s.layer for s in crossing]
    first = names.index('hard')
    assert set(names[:first]) == {'soft'} and set(names[first:]) == {'hard'}
    before, after = crossing[first - 1], crossing[first]
    # Near a top the simulator advances step by step: the period that crosses it ends in the
    # new layer, entered at the first step after the crossing.
    assert after.hole_depth >= TOP > before.hole_depth
    assert after.hole_depth - TOP < PERIOD * before.rop
    assert 8.0 < after.time < 14.0


def test_halved_a1_a2_a3_halve_the_rop_at_the_held_wob(crossing):
    first = [s.layer for s in crossing].index('hard')
    enter = crossing[first].time
    soft = [s for s in crossing if 4.0 <= s.time < enter]
    hard = [s for s in crossing if s.time >= enter + 6.0]
    rop_soft, rop_hard = (np.mean([s.rop for s in part]) for part in (soft, hard))
    wob_soft, wob_hard = (np.mean([s.wob for s in part]) for part in (soft, hard))
    assert wob_hard == pytest.approx(wob_soft, rel=1e-3)
    assert rop_hard / rop_soft == pytest.approx(0.5, rel=0.01)


def test_the_start_is_in_the_layer_of_its_hole_depth():
    cfg = replace(
        load_config(),
        physics={'lateral': False},
        operation={'start': 'off_bottom', 'off_bottom_clearance': 0.5},
        formation={'layers': [{'name': 'above', 'top': 1600.2}, {'name': 'below', 'top': 1600.6}]},
    )
    sample = Simulator(cfg).sample()
    assert sample.layer == 'above' and sample.hole_depth == pytest.approx(1600.5)
    assert Simulator(load_config()).sample().layer == ''
