"""Node parameters and pacing without a ROS graph: validation, coercion, the wall schedule."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from drillstring_ros.config import DELTA_MAX, load_config
from drillstring_ros.runtime.options import (
    BY_NAME,
    SPECS,
    build_config,
    check,
    coerce,
    config_defaults,
    config_overrides,
)
from drillstring_ros.runtime.pacing import Pacer

PARAMS_FILE = Path(__file__).resolve().parents[2] / 'drillstring_ros' / 'params' / 'sim.yaml'
# The node's section in any namespace, as rcl matches it.
PARAMS_KEY = '/**/drillstring_sim'


def defaults() -> dict:
    values = {s.name: s.default for s in SPECS}
    values.update(config_defaults(load_config()))
    return values


def test_params_file_lists_every_parameter_with_its_default():
    data = yaml.safe_load(PARAMS_FILE.read_text())
    assert list(data) == [PARAMS_KEY]
    params = data[PARAMS_KEY]['ros__parameters']
    assert set(params) == {s.name for s in SPECS}
    for name, value in defaults().items():
        assert coerce(BY_NAME[name], params[name]) == value, name
    check({n: coerce(BY_NAME[n], v) for n, v in params.items()})


def test_config_parameters_come_from_and_go_to_the_configuration(tmp_path):
    path = tmp_path / 'cfg.yaml'
    path.write_text('integrator: {dt: 0.0005}\nuncertainty: {delta: 0.2, seed: 7}\n')
    d = config_defaults(load_config(path))
    assert d['dt'] == 0.0005 and d['delta'] == 0.2 and d['seed'] == 7
    assert d['initial_top_speed'] == 5.215
    values = defaults() | {'config_file': str(path), 'dt': 0.002, 'max_top_accel': 5.0}
    cfg = build_config(values)
    assert cfg.integrator.dt == 0.002
    assert cfg.operation.max_top_accel == 5.0
    assert cfg.uncertainty.delta == values['delta']
    assert config_overrides({'seed': 3}) == {'uncertainty': {'seed': 3}}


def test_command_line_yaml_types_are_accepted():
    assert coerce(BY_NAME['duration'], 10) == 10.0
    assert isinstance(coerce(BY_NAME['duration'], 10), float)
    assert coerce(BY_NAME['rerun'], False) == 'off'
    assert coerce(BY_NAME['mcap_path'], '') == ''
    assert coerce(BY_NAME['seed'], 4) == 4
    for name, bad in [('duration', 'long'), ('seed', 1.5), ('seed', True), ('rerun', True)]:
        with pytest.raises(ValueError, match=name):
            coerce(BY_NAME[name], bad)


@pytest.mark.parametrize(
    ('changes', 'words'),
    [
        ({'real_time_factor': -0.5}, ['real_time_factor', 'outside']),
        ({'publish_rate': math.inf}, ['publish_rate', 'finite']),
        ({'lateral_rate': 150.0}, ['lateral_rate', 'publish_rate']),
        ({'publish_rate': 500.0, 'dt': 0.01}, ['publish_rate', 'dt']),
        ({'publish_rate': 300.0}, ['publish_rate', 'multiple of dt']),
        ({'delta': DELTA_MAX}, ['uncertainty.delta', 'range']),
        ({'initial_top_speed': 31.0}, ['operation.top_speed', 'max_top_speed']),
        ({'rerun': 'sideways'}, ['rerun', 'one of']),
        ({'rerun': 'save'}, ['rrd_path']),
        ({'config_file': '/nonexistent/cfg.yaml'}, ['/nonexistent/cfg.yaml']),
    ],
)
def test_invalid_values_are_refused_with_a_reason(changes, words):
    with pytest.raises(ValueError) as info:
        check(defaults() | changes)
    for w in words:
        assert w in str(info.value)


def test_defaults_are_valid_and_rates_may_change_together():
    check(defaults())
    check(defaults() | {'publish_rate': 200.0, 'lateral_rate': 150.0, 'real_time_factor': 0.0})
    check(defaults() | {'rerun': 'save', 'rrd_path': 'x.rrd'})


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_pacer_waits_for_the_schedule_of_the_real_time_factor():
    clock = FakeClock()
    pacer = Pacer(max_lag=0.25, clock=clock)
    pacer.anchor(sim_time=2.0, rtf=0.5)
    clock.t += 0.004  # the step of 0.01 s of simulated time took 4 ms
    report = pacer.after_step(2.01)
    assert report.delay == pytest.approx(0.02 - 0.004)
    assert not report.overrun
    clock.t += report.delay
    # a slow step: behind by 30 ms, caught up by not waiting
    clock.t += 0.05
    report = pacer.after_step(2.02)
    assert report.delay == 0.0 and report.lag == pytest.approx(0.03)
    clock.t += 0.001
    report = pacer.after_step(2.03)
    assert report.delay == 0.0 and report.lag == pytest.approx(0.011)
    assert pacer.due(2.03) == pytest.approx(100.0 + 0.06)
    clock.t += 0.002
    assert pacer.after_step(2.04).delay == pytest.approx(0.02 - 0.013)


def test_pacer_reanchors_after_a_large_lag_and_counts_it():
    clock = FakeClock()
    pacer = Pacer(max_lag=0.25, clock=clock)
    pacer.anchor(0.0, 1.0)
    clock.t += 1.0  # 10 ms of simulated time took 1 s
    report = pacer.after_step(0.01)
    assert report.overrun and report.lag == pytest.approx(0.99)
    assert pacer.overruns == 1
    # the old debt is forgotten: the next period is due 10 ms after now
    clock.t += 0.002
    report = pacer.after_step(0.02)
    assert report.delay == pytest.approx(0.008)


def test_pacer_free_running_never_waits():
    clock = FakeClock()
    pacer = Pacer(clock=clock)
    pacer.anchor(0.0, 0.0)
    clock.t += 5.0
    assert pacer.after_step(0.01).delay == 0.0
    assert pacer.overruns == 0
