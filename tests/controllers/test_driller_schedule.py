"""The driller's schedule without ROS: steps and ramps against the hand-computed profile, and
bad schedules refused with the step and key named."""

from __future__ import annotations

import pytest
import yaml

from drillstring_ros.controllers.driller import ScheduleError, load_schedule, parse_schedule

SCHEDULE = """\
steps:
  - {time: 0.0, top_speed: 5.0, wob: 100.0e+3}
  - {time: 1.0, wob: 150.0e+3, ramp: 2.0}
  - {time: 2.5, top_speed: 7.0}
  - {time: 4.0, wob: 120.0e+3, ramp: 1.0}
"""


def by_hand(t: float) -> dict[str, float]:
    """The schedule above: a speed step at 2.5 s, WOB ramps over 1..3 s and 4..5 s."""
    if t < 4.0:
        wob = 100.0e3 + 50.0e3 * min(max(t - 1.0, 0.0), 2.0) / 2.0
    else:
        wob = 150.0e3 - 30.0e3 * min(t - 4.0, 1.0)
    return {'top_speed': 5.0 if t < 2.5 else 7.0, 'wob': wob}


def test_the_schedule_steps_and_ramps_as_written(tmp_path):
    path = tmp_path / 'schedule.yaml'
    path.write_text(SCHEDULE)
    schedule = load_schedule(path)
    assert schedule.steps == 4
    for k in range(25):  # 0 .. 6 s in 0.25 s, through every corner
        t = 0.25 * k
        assert schedule.at(t) == pytest.approx(by_hand(t), rel=1e-12), t


def test_a_quantity_is_commanded_from_the_first_step_naming_it():
    schedule = parse_schedule(yaml.safe_load('steps:\n  - {time: 2.0, wob: 1.0}'))
    assert schedule.at(1.999) == {}
    assert schedule.at(2.0) == {'wob': 1.0}


@pytest.mark.parametrize(
    ('text', 'message'),
    [
        ('steps: []', 'empty'),
        ('steps:\n  - {time: 1.0, top_speed: 5.0}\n  - {time: 1.0, wob: 1.0}', 'not after'),
        ('steps:\n  - {time: 0.0, wob: 1.0, ramp: 2.0}', 'no earlier value'),
        ('steps:\n  - {time: 0.0, rpm: 100}', 'unknown key'),
        ('steps:\n  - {time: 0.0}', 'names none'),
        ('steps:\n  - {time: .nan, wob: 1.0}', 'finite'),
        ('- {time: 0.0, wob: 1.0}', 'one key, steps'),
    ],
)
def test_schedule_errors_name_the_step(text, message):
    with pytest.raises(ScheduleError, match=message):
        parse_schedule(yaml.safe_load(text))
