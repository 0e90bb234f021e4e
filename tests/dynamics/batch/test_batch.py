"""Batched realizations: each row of a Batch is its single run bit for bit, whatever the batch
size (the products are the C loop's, whose sums do not depend on the other rows), and a row
that fails leaves the others running."""

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.dynamics.batch.rows import Batch
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.studies.montecarlo import with_delta

SEED = 4
STEPS = 200  # 0.5 s at the default dt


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
    batch = Batch([first] + [Simulator(config, reduced=first.reduced) for _ in range(rows - 1)])
    batch.reset([(SEED, i, 0.1) for i in range(rows)])
    return batch


def same_as_singles(batch: Batch, singles: list[Simulator]) -> None:
    assert not batch.failed.any()
    for r, sim in enumerate(singles):
        row = batch.sims[r]
        assert row.time == sim.time
        assert np.array_equal(row.germ, sim.germ)
        for name in ('q', 'v', 'a', 'fields', 'slots', 'touching'):
            assert np.array_equal(getattr(row.state, name), getattr(sim.state, name)), (r, name)
        assert row.stats.steps == sim.stats.steps == STEPS


@pytest.mark.parametrize('rows', [3, 8, 9])
def test_rows_are_their_single_runs_bit_for_bit(config, singles, rows):
    """Blocks of 4, 2 and 1 stacked lateral rows in the C loop (2 per realization)."""
    batch = new_batch(config, rows)
    batch.advance(STEPS)
    same_as_singles(batch, singles)


def test_unpaired_planes_are_their_single_runs_bit_for_bit(config):
    """An odd lateral mode count: the planes' blocks differ in size, each its own product."""
    odd = with_delta(ds.load_config(None, {'discretization': {'modes': {'lateral': 41}}}), 0.1)
    singles = []
    for i in range(2):
        sim = Simulator(odd, seed=SEED, realization=i)
        sim._run(STEPS, sim.dt, 0)
        singles.append(sim)
    damping = singles[0].step_model(singles[0].dt).operators.damping
    assert damping.lateral_z.size and damping.lateral_z_t.size  # not paired
    batch = new_batch(odd, 5)
    batch.advance(STEPS)
    same_as_singles(batch, singles)


def test_a_failed_row_leaves_the_others_running(config, singles):
    batch = new_batch(config, 3)
    batch.advance(STEPS // 2)
    batch.rows.q[1, :] = np.nan  # a state no step can recover from
    batch.advance(STEPS - STEPS // 2)
    assert batch.failed.tolist() == [False, True, False]
    assert batch.errors[1].startswith('SolverError') and batch.errors[0] is None
    assert batch.failed_at[1] == pytest.approx(STEPS // 2 * config.integrator.dt)
    for r in (0, 2):
        assert batch.sims[r].time == singles[r].time
        assert np.array_equal(batch.sims[r].state.q, singles[r].state.q), r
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
    batch.rows.q[1, :] = np.nan  # fails in the first period recorded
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
        assert np.array_equal(record['rop'][r], good['rop'][r]), r
    assert np.all(np.isnan(record['radial'][1]))  # the failed row repeats its (NaN) state
