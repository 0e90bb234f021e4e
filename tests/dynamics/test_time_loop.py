"""The one time loop ``evolve``: sample times, the lateral rule, ``until``, the setpoint and the
control-period check, against a hand-stepped simulator and closed-form schedules."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.dynamics.evolve import LateralSchedule, control_steps, evolve
from drillstring_ros.stream import Sample

DT = 0.002  # s, the integrator step the schedules below are written for


@pytest.fixture(scope='module')
def config():
    return replace(ds.load_config(), physics={'lateral': False}, integrator={'dt': DT})


@pytest.fixture(scope='module')
def basis(config):
    return ds.modal_analysis(config)


@pytest.fixture
def sim(config, basis):
    return ds.Simulator(config, basis=basis)


def lateral_indices(publish_rate: float, lateral_rate: float, seconds: float) -> list[int]:
    """Closed form of the rule: profile k goes with the first sample at or after k / lateral_rate
    (to a quarter of a control period)."""
    n = round(seconds * lateral_rate)
    return sorted({math.ceil(k * publish_rate / lateral_rate - 0.25) for k in range(n + 1)})


def test_samples_are_those_of_the_simulator_stepped_by_hand(sim, config, basis):
    got = [s for s, _ in evolve(sim, 100.0, until=0.3)]
    ref = ds.Simulator(config, basis=basis)
    want = [ref.sample()] + [ref.step(k / 100.0) for k in range(1, 31)]
    assert len(got) == len(want) == 31
    for a, b in zip(got, want, strict=True):
        assert (a.time, a.bit_speed, a.rop, a.wob, a.depth) == (
            b.time,
            b.bit_speed,
            b.rop,
            b.wob,
            b.depth,
        )
        np.testing.assert_array_equal(a.radial, b.radial)


def test_lateral_rate_not_dividing_the_publish_rate(sim):
    """100 Hz samples, 30 Hz profiles: each profile within one control period of k / 30 s."""
    flags = [lateral for _, lateral in evolve(sim, 100.0, 30.0, until=1.0)]
    assert len(flags) == 101
    flagged = [i for i, f in enumerate(flags) if f]
    assert flagged == lateral_indices(100.0, 30.0, 1.0)
    assert len(flagged) == 31  # t = 0 and one per 1/30 s
    for k, i in enumerate(flagged):
        assert 0.0 <= i / 100.0 - k / 30.0 < 1.0 / 100.0
    assert set(np.diff(flagged)) == {3, 4}


def test_lateral_rate_dividing_the_publish_rate_is_every_nth_sample(sim):
    flags = [lateral for _, lateral in evolve(sim, 100.0, 10.0, until=1.0)]
    assert [i for i, f in enumerate(flags) if f] == list(range(0, 101, 10))


def test_lateral_rate_zero_gives_no_profile(sim):
    assert not any(lateral for _, lateral in evolve(sim, 100.0, 0.0, until=0.2))


def test_lateral_schedule_by_time_from_its_start():
    """Started at t = 2 s, 10 Hz profiles on 100 Hz samples."""
    schedule = LateralSchedule(10.0, 100.0, 2.0)
    times = [2.0 + k / 100.0 for k in range(31)]
    assert [t for t in times if schedule(t)] == [2.0, 2.1, 2.2, 2.3]


def test_lateral_rate_above_the_publish_rate_gives_every_sample(sim):
    assert all(lateral for _, lateral in evolve(sim, 50.0, 200.0, until=0.2))


def test_until_is_absolute_and_respected(sim):
    sim.step(0.2)
    times = [s.time for s, _ in evolve(sim, 100.0, until=0.505)]
    assert len(times) == 31
    assert times[0] == pytest.approx(0.2) and times[-1] == pytest.approx(0.5)
    assert sim.time == pytest.approx(0.5)
    np.testing.assert_allclose(np.diff(times), 0.01, rtol=1e-9)


def test_until_before_the_first_period_gives_the_current_sample_only(sim):
    assert [s.time for s, _ in evolve(sim, 50.0, until=0.01)] == [0.0]


def test_setpoint_is_applied_before_each_period(sim, config):
    calls = []

    def setpoint():
        calls.append(sim.time)
        return 8.0 if len(calls) == 3 else None

    samples = [s for s, _ in evolve(sim, 100.0, until=0.05, setpoint=setpoint)]
    assert calls == pytest.approx([0.0, 0.01, 0.02, 0.03, 0.04])
    top = config.operation.top_speed
    assert [s.top_setpoint for s in samples] == [top, top, top, 8.0, 8.0, 8.0]


def test_setpoint_out_of_range_is_the_simulator_value_error(sim, config):
    too_fast = config.operation.max_top_speed + 1.0
    with pytest.raises(ValueError, match='max_top_speed'):
        for _ in evolve(sim, 100.0, until=0.05, setpoint=lambda: too_fast):
            pass


@pytest.mark.parametrize(
    ('rate', 'message'),
    [
        (300.0, 'multiple of dt'),  # 3.33 ms control period on a 2 ms grid
        (1000.0, 'at least dt'),  # 1 ms < dt
        (0.0, 'positive'),
        (-100.0, 'positive'),
        (math.nan, 'positive'),
        (math.inf, 'positive'),
    ],
)
def test_control_period_off_the_dt_grid_is_refused_at_the_call(sim, rate, message):
    with pytest.raises(ValueError, match=message):
        evolve(sim, rate)  # at the call, before any sample is asked for
    assert sim.time == 0.0


def test_control_steps_per_period():
    assert control_steps(DT, 100.0) == 5
    assert control_steps(DT, 500.0) == 1
    assert control_steps(0.001, 1.0 / 0.007) == 7


def test_samples_without_profiles_keep_every_scalar(sim, config, basis):
    bare = [s for s, _ in evolve(sim, 100.0, until=0.1, profiles=False)]
    full = [s for s, _ in evolve(ds.Simulator(config, basis=basis), 100.0, until=0.1)]
    for a, b in zip(bare, full, strict=True):
        assert (a.time, a.bit_speed, a.rop, a.wob, a.torque, a.depth) == (
            b.time,
            b.bit_speed,
            b.rop,
            b.wob,
            b.torque,
            b.depth,
        )
        assert len(a.radial) == 0 < len(b.radial)


def _fields(s) -> tuple:
    """Every field of a sample but the (empty) lateral profiles, the contact flags as a tuple."""
    skip = ('lateral_y', 'lateral_z', 'radial', 'contact')
    values = tuple(getattr(s, f.name) for f in dataclasses.fields(s) if f.name not in skip)
    return (*values, tuple(s.contact))


@pytest.mark.parametrize(
    'over',
    [
        {},
        {'top_drive': {'model': 'pi'}},
        {'operation': {'initial_wob': 90e3}},  # started off its setpoint: the WOB ramps
    ],
    ids=['kinematic', 'pi-drive', 'wob-ramp'],
)
def test_ahead_gives_the_samples_of_the_period_by_period_loop(config, basis, over):
    """The same samples, to the bit: the same steps in the same order, more periods a call."""
    cfg = replace(config, **over)
    sim = ds.Simulator(cfg, basis=basis)
    if over.get('operation'):
        sim.set_wob_setpoint(100e3)
    ahead = [s for s, _ in evolve(sim, 100.0, until=0.505, profiles=False, ahead=True)]
    ref = ds.Simulator(cfg, basis=basis)
    if over.get('operation'):
        ref.set_wob_setpoint(100e3)
    want = [s for s, _ in evolve(ref, 100.0, until=0.505, profiles=False)]
    assert len(ahead) == len(want) == 51
    assert [_fields(s) for s in ahead] == [_fields(s) for s in want]
    assert sim.time == ref.time


def test_ahead_with_lateral_profiles_gives_those_of_the_period_by_period_loop(config, basis):
    """A profile every 10th sample, computed in the compiled call: every field of every
    sample and the contact flags to the bit, and the profile of every sample that carries one
    (the others have none: the loop computes one for each)."""
    runs = []
    for ahead in (True, False):
        sim = ds.Simulator(config, basis=basis)
        runs.append(list(evolve(sim, 100.0, 10.0, until=1.505, ahead=ahead)))
    (got, want) = runs
    assert len(got) == len(want) == 151
    assert [lateral for _, lateral in got] == [lateral for _, lateral in want]
    assert sum(lateral for _, lateral in got) == 16
    for (a, lateral), (b, _) in zip(got, want, strict=True):
        assert _fields(a) == _fields(b)
        for name in ('lateral_y', 'lateral_z', 'radial'):
            kept = getattr(b, name).tobytes() if lateral else b''
            assert getattr(a, name).tobytes() == kept


@pytest.mark.parametrize(
    'kwargs',
    [{'setpoint': lambda: None}, {'until': math.inf}],
    ids=['setpoint', 'endless'],
)
def test_ahead_without_its_conditions_is_refused_at_the_call(sim, kwargs):
    args = {'until': 1.0, 'profiles': False, **kwargs}
    with pytest.raises(ValueError, match='ahead needs'):
        evolve(sim, 100.0, ahead=True, **args)


def test_a_sample_of_the_simulator_has_every_field_and_is_frozen(sim):
    """Samples are built from record rows without Sample's __init__: every field, the same
    sample as the dataclass would make, still frozen."""
    (sample, _), *_ = evolve(sim, 100.0, until=0.02, ahead=True)
    assert set(vars(sample)) == {f.name for f in dataclasses.fields(Sample)}
    assert Sample(**vars(sample)) == sample
    with pytest.raises(dataclasses.FrozenInstanceError):
        sample.time = 1.0
