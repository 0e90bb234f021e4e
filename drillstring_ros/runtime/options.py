"""The settings of a run: names, types, ranges and validation, in one table.

Plain Python (no rclpy): the node turns each :class:`ParamSpec` into a ROS parameter
descriptor and calls :func:`coerce` and :func:`check` for every value it is given; the
``drillstring`` commands derive the options that mean the same thing (rates, duration, dt,
delta, seed) with :func:`add_option`, so both refuse the same values with the same reason.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from drillstring_ros.config import DELTA_MAX, Config, ConfigError, load_config
from drillstring_ros.runtime.lockstep import topic_list

RERUN_MODES = ('off', 'save', 'spawn', 'connect')
STAMP_ORIGINS = ('zero', 'wall')
RESET_GERMS = ('next', 'same')

# When a change takes effect.
NOW = 'now'
RESET = 'reset'  # at the next ~/reset (the simulator is rebuilt when the configuration changes)
START = 'start'  # read-only: given at start-up


@dataclass(frozen=True)
class ParamSpec:
    """One node parameter. ``config_key`` (section, key) when it overrides the configuration."""

    name: str
    kind: type  # float, int, bool or str
    default: Any  # None: taken from the configuration file
    description: str
    low: float | None = None
    high: float | None = None
    applies: str = NOW
    config_key: tuple[str, str] | None = None
    choices: tuple[str, ...] = ()

    @property
    def read_only(self) -> bool:
        return self.applies == START


SPECS: tuple[ParamSpec, ...] = (
    ParamSpec(
        'config_file',
        str,
        '',
        "YAML configuration merged over the package defaults ('' = the paper's case).",
        applies=START,
    ),
    ParamSpec(
        'duration',
        float,
        0.0,
        'Simulated time after which the node stops cleanly, s (0 = run until shut down).',
        0.0,
        1.0e9,
    ),
    ParamSpec(
        'dt',
        float,
        None,
        'Integrator time step, s (integrator.dt).',
        1.0e-6,
        0.05,
        RESET,
        ('integrator', 'dt'),
    ),
    ParamSpec(
        'publish_rate',
        float,
        100.0,
        'Control rate, Hz: the simulator advances 1/publish_rate of simulated time per step '
        'and publishes bit/state, top_drive/state and /clock after each.',
        1.0,
        1000.0,
    ),
    ParamSpec(
        'lateral_rate',
        float,
        10.0,
        'Rate of drillstring/lateral in simulated time, Hz (0 = not published; at most '
        'publish_rate).',
        0.0,
        1000.0,
    ),
    ParamSpec(
        'real_time_factor',
        float,
        1.0,
        'Simulated seconds per wall-clock second (1 = real time, 0 = as fast as possible).',
        0.0,
        1000.0,
    ),
    ParamSpec(
        'thread_priority',
        int,
        50,
        "SCHED_FIFO priority of the node's threads while it paces (real_time_factor > 0 and "
        'on schedule; 0 = ordinary scheduling; refused without CAP_SYS_NICE or an rtprio '
        'limit).',
        0,
        99,
    ),
    ParamSpec(
        'delta',
        float,
        None,
        'Dispersion of the random bit-rock germ (uncertainty.delta), 0 <= delta < sqrt(3/7).',
        0.0,
        DELTA_MAX,
        RESET,
        ('uncertainty', 'delta'),
    ),
    ParamSpec(
        'seed',
        int,
        None,
        'Seed of the random germ (uncertainty.seed).',
        0,
        2**63 - 1,
        RESET,
        ('uncertainty', 'seed'),
    ),
    ParamSpec(
        'initial_top_speed',
        float,
        None,
        'Top-drive speed at the initial state, rad/s (operation.top_speed).',
        0.0,
        100.0,
        RESET,
        ('operation', 'top_speed'),
    ),
    ParamSpec(
        'max_top_speed',
        float,
        None,
        'Largest accepted top-drive setpoint, rad/s (operation.max_top_speed).',
        0.0,
        100.0,
        RESET,
        ('operation', 'max_top_speed'),
    ),
    ParamSpec(
        'max_top_accel',
        float,
        None,
        'Top-drive acceleration limit, rad/s^2 (operation.max_top_accel).',
        0.0,
        1.0e4,
        RESET,
        ('operation', 'max_top_accel'),
    ),
    ParamSpec('publish_clock', bool, True, 'Publish the simulation time on /clock.'),
    ParamSpec(
        'start_paused',
        bool,
        False,
        'Start paused: nothing is published before ~/pause false or ~/step.',
        applies=START,
    ),
    ParamSpec(
        'reset_germ',
        str,
        'next',
        'What a reset of the state does to the random germ: next (the next realization of the '
        'seed, a new run) or same (the realization in use: the run again).',
        choices=RESET_GERMS,
    ),
    ParamSpec(
        'lockstep',
        bool,
        False,
        'Lock-step: compute control period k+1 only once every topic of lockstep_topics '
        'delivered a message stamped at least the stamp of the state of period k.',
        applies=START,
    ),
    ParamSpec(
        'lockstep_topics',
        str,
        'top_drive/speed_cmd',
        'The command topics lock-step waits for, comma-separated (top_drive/speed_cmd, '
        'drawworks/wob_cmd).',
        applies=START,
    ),
    ParamSpec(
        'lockstep_timeout',
        float,
        1.0,
        'Wall-clock s lock-step waits for the answers to a state before it goes on with the '
        'last commands (logged, counted on /diagnostics).',
        0.001,
        3600.0,
    ),
    ParamSpec(
        'stamp_origin',
        str,
        'zero',
        'What simulation time 0 is in every stamp (/clock, headers, recordings): zero (as '
        'Gazebo) or wall (the wall-clock time of the start, so tools show a real date).',
        applies=START,
        choices=STAMP_ORIGINS,
    ),
    ParamSpec(
        'mcap_path',
        str,
        '',
        "MCAP recording written during the run ('' = none).",
        applies=START,
    ),
    ParamSpec(
        'rerun',
        str,
        'off',
        'rerun logging: off, save (to rrd_path), spawn (a local viewer) or connect '
        '(to rerun_addr).',
        applies=START,
        choices=RERUN_MODES,
    ),
    ParamSpec('rrd_path', str, '', 'rerun recording file for rerun:=save.', applies=START),
    ParamSpec(
        'overwrite',
        bool,
        False,
        'Replace existing recording files (mcap_path, rrd_path); refused otherwise.',
        applies=START,
    ),
    ParamSpec(
        'rerun_addr',
        str,
        '',
        "gRPC address of a rerun viewer for rerun:=connect ('' = rerun's local default).",
        applies=START,
    ),
    ParamSpec(
        'metrics_window',
        float,
        0.0,
        'Sliding window of drillstring/metrics, s of simulated time (0 = two first torsional '
        'periods of the string).',
        0.0,
        600.0,
        RESET,
    ),
)

BY_NAME = {s.name: s for s in SPECS}


def coerce(spec: ParamSpec, value: Any) -> Any:
    """The value in the parameter's type, or ValueError with the reason.

    Command-line values are YAML: ``-p duration:=10`` gives an int for a float parameter and
    ``-p rerun:=off`` gives False; both are accepted.
    """
    if spec.kind is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if spec.choices and value is False:
        return 'off'
    if spec.kind is float:
        ok = isinstance(value, float)
    elif spec.kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, spec.kind)
    if not ok:
        raise ValueError(f'{spec.name}: expected {spec.kind.__name__}, got {value!r}')
    return value


def problem(spec: ParamSpec, value: Any) -> str:
    """Why a value of the parameter's type is out of range ('' when it is not)."""
    if spec.kind is float and not math.isfinite(value):
        return f'must be finite, got {value!r}'
    if spec.low is not None and not spec.low <= value <= spec.high:
        return f'{value!r} is outside [{spec.low}, {spec.high}]'
    if spec.choices and value not in spec.choices:
        return f'{value!r} is not one of {", ".join(spec.choices)}'
    return ''


def check_one(spec: ParamSpec, value: Any) -> None:
    """Range check of one value of the parameter's type; ValueError names the problem."""
    reason = problem(spec, value)
    if reason:
        raise ValueError(f'{spec.name}: {reason}')


def check_rates(publish_rate: float, lateral_rate: float, dt: float) -> None:
    """The rates (Hz) against each other and the time step (s); ValueError names the problem.

    The control period must be a multiple of dt, the rule of
    :func:`~drillstring_ros.dynamics.evolve.control_steps`.
    """
    from drillstring_ros.dynamics.evolve import control_steps

    if lateral_rate > publish_rate:
        raise ValueError(f'lateral_rate: {lateral_rate} Hz exceeds publish_rate {publish_rate} Hz')
    try:
        control_steps(dt, publish_rate)
    except ValueError as exc:
        raise ValueError(f'publish_rate: {exc}') from None


def check(values: dict[str, Any], config: bool = True) -> None:
    """Range and consistency checks of a full set of values; ValueError names the problem.

    The configuration-derived parameters are checked by building the configuration (skipped
    when ``config`` is false: none of them changed), so the reason of a refusal is the
    configuration's own (key and allowed range).
    """
    for name, value in values.items():
        check_one(BY_NAME[name], value)
    check_rates(values['publish_rate'], values['lateral_rate'], values['dt'])
    if values['rerun'] == 'save' and not values['rrd_path']:
        raise ValueError("rerun: 'save' needs rrd_path")
    topic_list(values['lockstep_topics'])
    if config:
        try:
            build_config(values)
        except ConfigError as exc:
            raise ValueError(str(exc)) from None


def config_overrides(values: dict[str, Any]) -> dict:
    """The configuration overrides given by the configuration-derived parameters."""
    out: dict = {}
    for spec in SPECS:
        if spec.config_key is not None and spec.name in values:
            section, key = spec.config_key
            out.setdefault(section, {})[key] = values[spec.name]
    return out


def build_config(values: dict[str, Any]) -> Config:
    """The configuration file (or the defaults) with the parameter overrides applied."""
    return load_config(values.get('config_file') or None, config_overrides(values))


def config_defaults(config: Config) -> dict[str, Any]:
    """The defaults of the configuration-derived parameters, read from ``config``."""
    return {
        s.name: getattr(getattr(config, s.config_key[0]), s.config_key[1])
        for s in SPECS
        if s.config_key is not None
    }


def option_type(name: str, positive: bool = False) -> Callable[[str], Any]:
    """An argparse ``type`` for a command-line option meaning the parameter ``name``: parsed
    and range-checked as the node checks the parameter (``positive``: 0 refused too)."""
    spec = BY_NAME[name]

    def parse(text: str) -> Any:
        try:
            value = spec.kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f'expected {spec.kind.__name__}, got {text!r}'
            ) from None
        reason = problem(spec, value) or ('must be positive' if positive and value <= 0 else '')
        if reason:
            key = f', configuration {".".join(spec.config_key)}' if spec.config_key else ''
            raise argparse.ArgumentTypeError(f'{reason} (the node parameter {name}{key})')
        return value

    parse.__name__ = spec.kind.__name__
    return parse


def add_option(
    parser: argparse.ArgumentParser,
    flag: str,
    name: str,
    text: str,
    *,
    default: Any = None,
    positive: bool = False,
) -> None:
    """Add ``flag`` meaning the parameter ``name`` to ``parser``; ``text`` is its help, the
    allowed range is appended from the table."""
    spec = BY_NAME[name]
    if spec.low is not None:
        text += f' in [{spec.low:g}, {spec.high:g}]'
    parser.add_argument(
        flag,
        type=option_type(name, positive) if spec.kind in (float, int) else spec.kind,
        default=default,
        help=text,
    )
