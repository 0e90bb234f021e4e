"""The driller's schedule of top-speed and WOB setpoints, ROS-free (the ``driller`` node of
``ros/driller.py`` plays it).

The schedule is a YAML file (times in s of simulated time, speeds in rad/s, WOB in N)::

    steps:
      - {time: 0.0, top_speed: 5.215, wob: 100.0e+3}
      - {time: 30.0, wob: 150.0e+3, ramp: 10.0}    # 100 -> 150 kN over 30..40 s
      - {time: 60.0, top_speed: 8.0}               # a step at 60 s
      - {time: 90.0, block_velocity: -0.05}        # m/s, positive lowers: pick up

A step sets the quantities it names at ``time``; with ``ramp`` (s) they move linearly from
their value at ``time`` to the new one over ``ramp`` s. A quantity is commanded from the first
step that names it on. :meth:`Schedule.at` gives the values at a time.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path

from drillstring_ros.config import read_yaml

QUANTITIES = ('top_speed', 'wob', 'block_velocity')
SIGNED = ('block_velocity',)  # quantities that may be negative
STEP_KEYS = ('time', 'ramp', *QUANTITIES)


class ScheduleError(ValueError):
    """A schedule file or step is not acceptable; the message names the step and key."""


class Profile:
    """A piecewise-linear function of time (s) defined from its first point on."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.values: list[float] = []

    def __call__(self, t: float) -> float | None:
        """The value at ``t`` (None before the first point); at a jump, the new value."""
        i = bisect.bisect_right(self.times, t) - 1
        if i < 0:
            return None
        if i == len(self.times) - 1:
            return self.values[i]
        t0, t1 = self.times[i], self.times[i + 1]
        v0, v1 = self.values[i], self.values[i + 1]
        return v0 + (v1 - v0) * (t - t0) / (t1 - t0)

    def move(self, t: float, value: float, ramp: float) -> None:
        """From ``t`` on, go from the current value to ``value`` over ``ramp`` s."""
        if not self.times:
            self.times, self.values = [t], [value]
            return
        start = self(t)
        keep = bisect.bisect_right(self.times, t)
        del self.times[keep:], self.values[keep:]
        self.times += [t, t + ramp]
        self.values += [start, value]


@dataclass
class Schedule:
    """The profiles of a schedule: ``top_speed`` (rad/s), ``wob`` (N) and ``block_velocity``
    (m/s, positive lowers) against time (s)."""

    top_speed: Profile
    wob: Profile
    steps: int
    block_velocity: Profile

    def at(self, t: float) -> dict[str, float]:
        """The quantities commanded at ``t`` (s): those already named by a step."""
        out = {}
        for name in QUANTITIES:
            value = getattr(self, name)(t)
            if value is not None:
                out[name] = value
        return out


def _number(step: dict, key: str, where: str) -> float:
    value = step[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScheduleError(f'{where}.{key}: expected a number, got {value!r}')
    if not math.isfinite(value) or (value < 0.0 and key not in SIGNED):
        raise ScheduleError(f'{where}.{key}: must be finite and >= 0, got {value!r}')
    return float(value)


def parse_schedule(data) -> Schedule:
    """A Schedule from the YAML mapping ``{steps: [...]}``; ScheduleError names bad entries."""
    if not isinstance(data, dict) or set(data) != {'steps'} or not isinstance(data['steps'], list):
        raise ScheduleError('schedule: expected a mapping with one key, steps: a list of steps')
    profiles = {name: Profile() for name in QUANTITIES}
    last = -math.inf
    for i, step in enumerate(data['steps']):
        where = f'steps[{i}]'
        if not isinstance(step, dict):
            raise ScheduleError(f'{where}: expected a mapping, got {step!r}')
        unknown = sorted(set(step) - set(STEP_KEYS))
        if unknown:
            raise ScheduleError(f'{where}.{unknown[0]}: unknown key (allowed: {STEP_KEYS})')
        if 'time' not in step:
            raise ScheduleError(f'{where}.time: missing')
        named = [q for q in QUANTITIES if q in step]
        if not named:
            raise ScheduleError(f'{where}: names none of {", ".join(QUANTITIES)}')
        t = _number(step, 'time', where)
        if t <= last:
            raise ScheduleError(f'{where}.time: {t} s is not after the previous step ({last} s)')
        last = t
        ramp = _number(step, 'ramp', where) if 'ramp' in step else 0.0
        for q in named:
            if ramp > 0.0 and not profiles[q].times:
                raise ScheduleError(f'{where}.ramp: {q} has no earlier value to ramp from')
            profiles[q].move(t, _number(step, q, where), ramp)
    if not data['steps']:
        raise ScheduleError('schedule: steps is empty')
    steps = len(data['steps'])
    return Schedule(profiles['top_speed'], profiles['wob'], steps, profiles['block_velocity'])


def load_schedule(path: str | Path) -> Schedule:
    """Read and parse a schedule file; ScheduleError says what is wrong with it."""
    return parse_schedule(read_yaml(path, 'schedule file', ScheduleError))
