"""Batched realizations: each row of a Batch is its single run (bit for bit while the batch's
products are the C loop's, to round-off beyond), and a row that fails leaves the others
running."""

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.dynamics import state as slot
from drillstring_ros.dynamics.batch import Batch
from drillstring_ros.dynamics.projection import SMALL_ROWS
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.studies.montecarlo import with_delta

SEED = 4
STEPS = 200  # 0.5 s at the default dt
# BLAS's matrix-matrix products (batches of more than SMALL_ROWS / 2 rows) against the C loop's,
# relative to the largest entry, as measured after 0.5 s with sums of another order: 4e-13 on
# q, 2e-12 on v, 1.2e-8 on a (the stiff modes' accelerations amplify it), 1e-10 on the bit
# forces. The bounds leave a margin of 10 to 100.
BOUND = {'_q': 1e-10, '_v': 1e-10, '_a': 1e-6}
STATE_BOUND = 1e-9


@pytest.fixture(scope='module')
def config():
    return with_delta(ds.load_config(), 0.1, SEED)


@pytest.fixture(scope='module')
def singles(config):
    """Three realizations run alone."""
    out = []
    for i in range(3):
        sim = Simulator(config, seed=SEED, realization=i)
        sim._run(STEPS, sim.dt, 0)
        out.append(sim)
    return out


def new_batch(config, rows: int) -> Batch:
    first = Simulator(config)
    batch = Batch([first] + [Simulator(config, basis=first.basis) for _ in range(rows - 1)])
    batch.reset([(SEED, i, 0.1) for i in range(rows)])
    return batch


def close(a: np.ndarray, b: np.ndarray, name: str = '_q') -> bool:
    return bool(np.abs(a - b).max() <= BOUND[name] * np.abs(b).max())


def test_rows_are_their_single_runs_bit_for_bit(config, singles):
    batch = new_batch(config, 3)  # 6 stacked lateral rows: the C loop (SMALL_ROWS)
    batch.advance(STEPS)
    assert not batch.failed.any()
    for r, sim in enumerate(singles):
        row = batch.sims[r]
        assert row.time == sim.time
        assert np.array_equal(row.germ, sim.germ)
        for name in ('_q', '_v', '_a', '_fields', '_st', '_touching'):
            assert np.array_equal(getattr(row, name), getattr(sim, name)), (r, name)
        assert row.stats.steps == sim.stats.steps == STEPS


def test_rows_of_a_large_batch_follow_their_single_runs(config, singles):
    batch = new_batch(config, SMALL_ROWS)  # 2 SMALL_ROWS stacked rows: BLAS
    batch.advance(STEPS)
    assert not batch.failed.any()
    for r, sim in enumerate(singles):
        row = batch.sims[r]
        for name in ('_q', '_v', '_a'):
            assert close(getattr(row, name), getattr(sim, name), name), (r, name)
        for k in (slot.WOB, slot.TOB, slot.TOP_TORQUE, slot.HOLE):
            assert row._st[k] == pytest.approx(sim._st[k], rel=STATE_BOUND, abs=1e-12), (r, k)
        assert row._st[slot.BIT_CONTACT] == sim._st[slot.BIT_CONTACT]
        assert np.array_equal(row._touching, sim._touching)


def test_a_failed_row_leaves_the_others_running(config, singles):
    batch = new_batch(config, 3)
    batch.advance(STEPS // 2)
    batch.rows['_q'][1, :] = np.nan  # a state no step can recover from
    batch.advance(STEPS - STEPS // 2)
    assert batch.failed.tolist() == [False, True, False]
    assert batch.errors[1].startswith('SolverError') and batch.errors[0] is None
    assert batch.failed_at[1] == pytest.approx(STEPS // 2 * config.integrator.dt)
    for r in (0, 2):
        assert batch.sims[r].time == singles[r].time
        assert close(batch.sims[r]._q, singles[r]._q), r
    signals = batch.signals(10)
    assert all(len(v) == 3 for v in signals.values())


SAMPLES, SAMPLE_STEPS, NODE = 26, 8, 10  # 0.5 s sampled every 20 ms


def sampled_one_by_one(batch: Batch) -> dict[str, np.ndarray]:
    """The record of ``Batch.record`` built from ``advance`` and ``signals``, sample by sample."""
    out = [batch.signals(NODE)]
    for _ in range(SAMPLES - 1):
        batch.advance(SAMPLE_STEPS)
        out.append(batch.signals(NODE))
    return {name: np.column_stack([o[name] for o in out]) for name in out[0]}


def test_a_record_is_the_samples_of_advance_bit_for_bit(config):
    record = new_batch(config, 3).record(SAMPLES, SAMPLE_STEPS, NODE)
    want = sampled_one_by_one(new_batch(config, 3))
    assert list(record) == list(want)
    for name, values in want.items():
        assert record[name].shape == (3, SAMPLES) and record[name].dtype == values.dtype
        assert np.array_equal(record[name], values), name
    assert np.all(np.diff(record['depth'], axis=1) >= 0.0)  # the bit drills on


def test_a_record_goes_on_past_a_failed_row(config):
    batch = new_batch(config, 3)
    batch.advance(STEPS // 2)
    batch.rows['_q'][1, :] = np.nan  # fails in the first period recorded
    record = batch.record(SAMPLES, SAMPLE_STEPS, NODE)
    want = new_batch(config, 3)
    want.advance(STEPS // 2)
    good = want.record(SAMPLES, SAMPLE_STEPS, NODE)
    assert batch.failed.tolist() == [False, True, False]
    assert batch.errors[1].startswith('SolverError')
    for r in (0, 2):
        assert batch.sims[r].time == pytest.approx(
            (STEPS // 2 + 25 * SAMPLE_STEPS) * batch.sims[r].dt
        )
        assert close(record['rop'][r], good['rop'][r], '_v'), r
    assert np.all(np.isnan(record['radial'][1]))  # the failed row repeats its (NaN) state
