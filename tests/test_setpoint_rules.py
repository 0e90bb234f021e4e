"""One acceptance rule per setpoint, the same on every path: the rule itself, the command intake
of the node (topics), the Python API (Simulator), the configuration at load and the CLI. A
negative top-drive speed is refused everywhere (the top drive does not reverse); an initial WOB
beyond the helical buckling load is refused before any step, naming operation.initial_wob."""

from __future__ import annotations

import math

import pytest

from drillstring_ros import cli
from drillstring_ros.config import ConfigError, load_config
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.runtime.accounting import Throttle
from drillstring_ros.runtime.setpoints import SetpointIntake
from drillstring_ros.stream import speed_refusal, wob_refusal

MAX = 30.0  # rad/s, operation.max_top_speed of the defaults
SPEEDS = [0.0, 5.215, MAX, -1e-12, -1.0, -5.215, MAX * (1 + 1e-12), math.nan, math.inf, 'fast']
ACCEPTED = [True, True, True] + [False] * 7


class Log:
    def __init__(self) -> None:
        self.warnings: list[str] = []

    def info(self, message: str) -> None:
        pass

    def warning(self, message: str) -> None:
        self.warnings.append(message)

    def error(self, message: str) -> None:
        pass


@pytest.fixture(scope='module')
def sim() -> Simulator:
    return Simulator(load_config())


def test_the_speed_rule_takes_zero_to_the_limit_only():
    assert [not speed_refusal(s, MAX) for s in SPEEDS] == ACCEPTED
    assert 'does not reverse' in speed_refusal(-1.0, MAX)
    assert 'finite' in speed_refusal(math.nan, MAX)


def test_the_wob_rule_takes_zero_to_the_smaller_bound_only():
    wobs = [0.0, 1e5, 2e5, -1.0, 2.5e5, 3e5, math.nan, -math.inf]
    refused = [wob_refusal(w, 2.5e5, 2.0e5) for w in wobs]
    assert [not r for r in refused] == [True, True, False, False, False, False, False, False]
    assert 'buckling' in refused[2] and 'negative' in refused[3] and 'max_wob' in refused[5]


def test_the_simulator_refuses_what_the_rule_refuses(sim):
    assert sim.max_top_speed == MAX
    for speed, ok in zip(SPEEDS, ACCEPTED, strict=True):
        if ok:
            sim.set_setpoint(speed)
        else:
            with pytest.raises(ValueError, match='top-drive speed setpoint'):
                sim.set_setpoint(speed)


def test_the_command_intake_refuses_what_the_rule_refuses():
    events, log = [], Log()
    intake = SetpointIntake(lambda: 1.5, events.append, log, Throttle(lambda: 0.0, 0.0))
    intake.limit(MAX)
    for speed in SPEEDS:
        intake.speed_command(speed)
    assert [e.accepted for e in events] == ACCEPTED
    assert {e.stamp for e in events} == {1.5}
    assert intake.counts()['accepted'] == 3 and intake.counts()['rejected'] == 7
    assert len(log.warnings) == 7 and 'does not reverse' in log.warnings[1]


@pytest.mark.parametrize('top_speed', [-1.0, -5.215, MAX + 1.0])
def test_the_configuration_refuses_the_speeds_the_rule_refuses(top_speed):
    with pytest.raises(ConfigError) as err:
        load_config(None, {'operation': {'top_speed': top_speed}})
    text = str(err.value)
    assert text.startswith('operation.top_speed') and '\n' not in text


def test_the_cli_refuses_a_negative_top_speed_in_one_line(tmp_path, capsys):
    path = tmp_path / 'reverse.yaml'
    path.write_text('operation: {top_speed: -5.215}\n')
    assert cli.main(['simulate', '--config', str(path), '--duration', '0.01']) == 2
    err = capsys.readouterr().err.strip()
    assert '\n' not in err and 'operation.top_speed' in err


@pytest.mark.parametrize(
    ('operation', 'reason'),
    [
        ({'initial_wob': 1e30}, 'max_wob'),
        ({'initial_wob': 1e30, 'max_wob': 1e31}, 'helical buckling load'),
        ({'initial_wob': 3.5e5}, 'helical buckling load'),
    ],
)
def test_an_initial_wob_beyond_the_bounds_is_refused_before_any_step(operation, reason):
    config = load_config(None, {'operation': operation})
    with pytest.raises(ConfigError) as err:
        Simulator(config)
    text = str(err.value)
    assert text.startswith('operation.initial_wob:') and reason in text and '\n' not in text
