"""Forecasts from a snapshot of a running simulator: the node's own future bit for bit, each
realization its single run, worker processes equal to this process, the checks of a request
and the reduction to probabilities and bands."""

import math
import threading

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.dynamics.evolve import control_steps
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.studies.forecast import (
    BIT_SPEED,
    COLUMNS,
    ROP,
    STALLED_COLUMN,
    TOP_SPEED,
    Limits,
    Rows,
    Scenario,
    check_request,
    reduce,
)
from drillstring_ros.studies.forecast_pool import Forecaster, shares
from drillstring_ros.studies.forecast_rows import (
    Cancelled,
    Plan,
    dumps,
    loads,
    run_rows,
    take_snapshot,
)
from drillstring_ros.studies.montecarlo import with_delta

RATE = 100.0  # Hz: the node's default control rate
CHEAP = {'physics': {'lateral': False}}  # axial-torsional: the part the germ changes


def request(sim, horizon=1.0, n=1, delta=math.nan, scenarios=(), quantiles=(), seed=5):
    limits = Limits.of(sim)
    node = sim.config.uncertainty.delta
    args = (horizon, n, delta, seed, list(scenarios), list(quantiles), 0.0)
    return check_request(*args, limits, node)


def started(config, seconds):
    """A simulator run ``seconds`` s in control periods, and its steps per period."""
    sim = Simulator(config)
    steps = control_steps(sim.dt, RATE)
    sim.periods(round(seconds * RATE), steps)
    return sim, steps


def follow(sim, plan, events):
    """The samples of ``sim`` itself over the plan, the events' setpoints applied as the node
    applies commands (at the start of a period)."""
    out = [sim.sample(False)]
    for p in range(plan.periods):
        speed, wob = events.get(p, (None, None))
        if speed is not None:
            sim.set_setpoint(speed)
        if wob is not None:
            sim.set_wob_setpoint(wob)
        samples, error = sim.periods(1, plan.period_steps)
        assert error is None
        out += samples
    return out


def test_delta_zero_one_realization_is_the_simulators_own_future_bit_for_bit():
    sim, steps = started(ds.load_config(), 0.5)  # the paper's case, lateral dynamics on
    scenario = Scenario('change', (0.1, 0.4), (7.0, 6.0), (110e3, 105e3))
    req = request(sim, 0.8, scenarios=[scenario])
    snapshot = take_snapshot(sim)
    rows = run_rows(snapshot, req, req.scenarios[0], (0, 1, steps), threading.Event())
    plan = Plan.of(req.horizon, sim.dt, steps)
    own = follow(sim, plan, plan.events(req.scenarios[0]))[:: plan.grid_every]
    assert rows.grid.shape == (1, 4, len(own)) == (1, 4, plan.times.size)
    for k, name in enumerate(('bit_speed', 'rop', 'wob', 'top_torque')):
        assert rows.grid[0, k].tolist() == [getattr(s, name) for s in own], name
    assert own[-1].wob != own[0].wob and own[-1].top_setpoint == 6.0  # the schedule acted
    assert snapshot.time == own[0].time  # the snapshot itself did not move


def test_each_realization_is_its_single_run_whatever_the_share():
    config = with_delta(replace(ds.load_config(), **CHEAP), 0.1)
    sim, steps = started(config, 0.5)
    req = request(sim, 0.6, n=3, scenarios=[Scenario('fast', (0.2,), (8.0,))])
    snapshot = take_snapshot(sim)
    never = threading.Event()
    both = run_rows(snapshot, req, req.scenarios[0], (0, 3, steps), never)
    last = run_rows(snapshot, req, req.scenarios[0], (2, 1, steps), never)
    assert np.array_equal(both.grid[2:], last.grid)
    plan = Plan.of(req.horizon, sim.dt, steps)
    alone = take_snapshot(snapshot)
    alone.redraw_germ(req.seed, 2, 0.1)
    own = follow(alone, plan, plan.events(req.scenarios[0]))[:: plan.grid_every]
    assert last.grid[0, 0].tolist() == [s.bit_speed for s in own]
    assert not np.array_equal(both.grid[0], both.grid[1])  # the germs differ


@pytest.fixture(scope='module')
def cheap_case():
    config = with_delta(replace(ds.load_config(), **CHEAP), 0.1)
    return started(config, 1.0)


def test_worker_processes_and_a_saved_state_give_the_same_bits(cheap_case):
    sim, steps = cheap_case
    scenarios = [Scenario('hold'), Scenario('eight', (0.0,), (8.0,))]
    req = request(sim, 0.5, n=5, scenarios=scenarios)
    saved = loads(dumps(take_snapshot(sim)), sim.basis)
    here = Forecaster(sim.basis, 0).run(saved, req, steps)
    seen = []
    pool = Forecaster(sim.basis, 2)
    try:
        there = pool.run(take_snapshot(sim), req, steps, lambda d, t: seen.append((d, t)))
    finally:
        pool.close()
    assert seen[-1] == (10, 10) and len(seen) == 2  # one share per scenario on two workers
    for a, b in zip(here, there, strict=True):
        assert a.name == b.name
        for name in ('bit_speed', 'rop', 'wob', 'surface_torque'):
            assert np.array_equal(a.bands[name], b.bands[name])
        assert np.array_equal(a.mean_rop, b.mean_rop)
        assert (a.probability_stick_slip, a.probability_stall) == (
            b.probability_stick_slip,
            b.probability_stall,
        )
    assert not np.array_equal(here[0].bands['bit_speed'], here[1].bands['bit_speed'])


def test_a_cancel_stops_the_forecast_at_the_next_period(cheap_case):
    sim, steps = cheap_case
    req = request(sim, 0.5, n=2, scenarios=[Scenario('a'), Scenario('b')])
    forecaster = Forecaster(sim.basis, 0)
    with pytest.raises(Cancelled):
        forecaster.run(take_snapshot(sim), req, steps, lambda d, t: forecaster.cancel())


def test_shares_are_consecutive_and_balanced():
    assert shares(10, 3) == [(0, 3), (3, 3), (6, 4)]
    assert shares(2, 4) == [(0, 1), (1, 1)]


@pytest.mark.parametrize(
    ('change', 'field'),
    [
        ({'horizon': 0.0}, 'horizon'),
        ({'horizon': math.inf}, 'horizon'),
        ({'n': 0}, 'realizations'),
        ({'delta': 0.7}, 'delta'),
        ({'quantiles': (0.5, 0.2)}, 'quantiles'),
        ({'quantiles': (0.0,)}, 'quantiles'),
        ({'scenarios': [Scenario('s', (0.5, 0.2), (5.0, 6.0))]}, 'scenarios[0].times'),
        ({'scenarios': [Scenario('s', (0.1, math.nan), (5.0, 6.0))]}, 'scenarios[0].times'),
        ({'scenarios': [Scenario('s', (2.0,), (5.0,))]}, 'scenarios[0].times'),
        ({'scenarios': [Scenario('s', (0.1,), (math.inf,))]}, 'scenarios[0].top_speed'),
        ({'scenarios': [Scenario('s', (0.1,), (5.0, 6.0))]}, 'scenarios[0].top_speed'),
        ({'scenarios': [Scenario('s'), Scenario('w', (0.1,), (), (-1.0,))]}, 'scenarios[1].wob'),
        ({'scenarios': [Scenario('s', (0.1,))]}, 'scenarios[0]'),
    ],
)
def test_a_bad_request_is_refused_naming_the_field(cheap_case, change, field):
    with pytest.raises(ValueError) as refused:
        request(cheap_case[0], **change)
    assert str(refused.value).startswith(field)


def test_defaults_of_a_request(cheap_case):
    req = request(cheap_case[0])
    assert req.quantiles == (0.05, 0.5, 0.95) and req.severity_threshold == 0.5
    assert req.delta == 0.1 and [s.name for s in req.scenarios] == ['hold']


def test_reduction_of_known_records_to_probabilities_and_bands(cheap_case):
    """Two realizations with the bit speed 5 + a sin: severities a / 5 (a = 1, 4); the second
    sticks (5 - 4 < 0.1 top speed of 12); ROP 1 and 3 mm/s."""
    t = np.linspace(0.0, 2.0, 201)
    record = np.zeros((t.size, 2, COLUMNS))
    for r, (a, rop) in enumerate(((1.0, 1e-3), (4.0, 3e-3))):
        record[:, r, BIT_SPEED] = 5.0 + a * np.sin(2 * np.pi * t)
        record[:, r, ROP] = rop
        record[:, r, TOP_SPEED] = 12.0
    rows = Rows.of_record(record, 10, np.zeros(2, bool), 1.0)
    assert rows.severity == pytest.approx([0.2, 0.8], rel=1e-3)
    assert rows.stalled.tolist() == [False, True]
    req = request(cheap_case[0], quantiles=(0.25, 0.75))
    band = reduce('x', rows, t[::10], req, 2.0)
    assert band.probability_stick_slip == 0.5 and band.probability_stall == 0.5
    assert band.mean_rop == pytest.approx([1.5e-3, 2.5e-3])  # numpy's linear quantiles
    assert band.bands['rop'].shape == (2, 21)
    record[5, 0, STALLED_COLUMN] = 1.0  # the rock holds the first one once
    assert Rows.of_record(record, 10, np.zeros(2, bool), 1.0).stalled.tolist() == [True, True]
    failed = Rows.of_record(record, 10, np.array([True, False]), 1.0)
    assert reduce('x', failed, t[::10], req, 2.0).failed == 1
