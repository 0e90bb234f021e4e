"""Per-row commands of a batch: each row steps at its own top-drive setpoint, as the single
run at that setpoint, bit for bit; a row reset alone leaves the others where they are."""

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.dynamics.batch.rows import Batch
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.dynamics.step import state as slot

SEED, DELTA, STEPS = 7, 0.1, 120
SETPOINTS = (4.0, 5.215, 7.5)


@pytest.fixture(scope='module')
def config():
    return ds.load_config()


def new_batch(config, rows: int) -> Batch:
    first = Simulator(config)
    batch = Batch([first] + [Simulator(config, reduced=first.reduced) for _ in range(rows - 1)])
    batch.reset([(SEED, i, DELTA) for i in range(rows)])
    return batch


def alone(config, realization: int, setpoint: float) -> Simulator:
    sim = Simulator(config)
    sim.reset(seed=SEED, realization=realization, delta=DELTA)
    sim.set_setpoint(setpoint)
    sim._run(STEPS, sim.dt, 0)
    return sim


def test_each_row_runs_at_its_own_setpoint_bit_for_bit(config):
    batch = new_batch(config, 3)
    batch.set_setpoints(np.array(SETPOINTS))
    batch.advance(STEPS)
    for r, setpoint in enumerate(SETPOINTS):
        sim = alone(config, r, setpoint)
        for name in ('q', 'v', 'slots'):
            mine, theirs = getattr(batch.sims[r].state, name), getattr(sim.state, name)
            assert np.array_equal(mine, theirs), (r, name)
    speeds = batch.rows.slots[:, slot.TOP_SPEED]
    assert speeds[0] < speeds[1] < speeds[2]  # the drive ramps toward each row's own setpoint


def test_a_bad_setpoint_changes_no_row(config):
    batch = new_batch(config, 3)
    before = batch.rows.slots[:, slot.SETPOINT].copy()
    for bad, word in ((np.nan, 'finite'), (1e3, 'max_top_speed')):
        with pytest.raises(ValueError, match=f'row 2: .*{word}'):
            batch.set_setpoints(np.array([1.0, 2.0, bad]))
        assert np.array_equal(batch.rows.slots[:, slot.SETPOINT], before)
    with pytest.raises(ValueError, match='shape'):
        batch.set_setpoints(np.ones(2))


def test_a_row_reset_alone_starts_afresh_and_the_others_go_on(config):
    batch = new_batch(config, 2)
    batch.advance(STEPS // 2)
    batch.reset_row(0, (SEED + 1, 0, DELTA))
    batch.advance(STEPS // 2)
    fresh = Simulator(config)
    fresh.reset(seed=SEED + 1, realization=0, delta=DELTA)
    fresh._run(STEPS // 2, fresh.dt, 0)
    assert np.array_equal(batch.sims[0].state.q, fresh.state.q)
    other = alone(config, 1, config.operation.top_speed)
    assert np.array_equal(batch.sims[1].state.q, other.state.q)
    assert batch.sims[1].time == pytest.approx(STEPS * config.integrator.dt)
