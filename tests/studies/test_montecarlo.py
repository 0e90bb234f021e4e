"""Monte Carlo runner on a cheap configuration: reproducibility, limits and dispersion."""

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.dynamics.batch.rows import Batch
from drillstring_ros.dynamics.bit.germ import germ_for
from drillstring_ros.studies import montecarlo
from drillstring_ros.studies.ensemble import RecordSpec

# Axial-torsional model (lateral dynamics off): the bit-rock law, the part the germ changes.
CHEAP = {'physics': {'lateral': False}}
SPEC = RecordSpec(duration=4.0, transient=1.5, window=(2.0, 4.0))


@pytest.fixture(scope='module')
def config():
    return replace(ds.load_config(), **CHEAP)


def strip(js):
    """The statistics without timing information."""
    return {k: v for k, v in js.items() if k != 'wall_time'}


def rows(result):
    return [{k: v for k, v in r.items() if k != 'wall_time'} for r in result.table]


@pytest.fixture(scope='module')
def local_run(config):
    return montecarlo.run(config, 0.1, 4, seed=11, spec=SPEC, workers=1)


def test_workers_do_not_change_results_bit_for_bit(config, local_run):
    seen = []
    two = montecarlo.run(
        config, 0.1, 4, seed=11, spec=SPEC, workers=2, on_result=lambda s: seen.append(s)
    )
    assert two.workers == 2
    assert [s.realization for s in seen] == [montecarlo.MEAN_MODEL, 0, 1, 2, 3]
    assert strip(two.stats.to_json()) == strip(local_run.stats.to_json())
    assert rows(two) == rows(local_run)
    for k in local_run.stats.windows:
        np.testing.assert_array_equal(two.stats.windows[k], local_run.stats.windows[k])


def test_realizations_use_their_own_germs_and_differ(local_run):
    r = local_run.table
    assert [row['realization'] for row in r] == [0, 1, 2, 3]
    for row in r:
        g = germ_for(0.1, 11, row['realization'])
        assert (row['g11'], row['g12'], row['g22']) == (g[0, 0], g[0, 1], g[1, 1])
    w = local_run.stats.windows['bit_speed']
    for i in range(len(w)):
        for j in range(i):
            assert np.abs(w[i] - w[j]).max() > 1e-3
    assert len({row['mean_rop'] for row in r}) == 4


def test_tiny_delta_reproduces_the_mean_model(config):
    res = montecarlo.run(config, 1e-9, 2, seed=5, spec=SPEC, workers=1)
    mm = res.mean_model
    assert not mm.failed and np.array_equal(mm.germ, np.eye(2))
    for k in ('bit_speed', 'rop', 'wob', 'torque'):
        ref = mm.window[k]
        scale = np.abs(ref).max()
        got = res.stats.windows[k]
        assert np.abs(got - ref).max() <= 1e-6 * scale, k
        # and the realizations do differ from each other at the germ's scale (1e-9)
    assert res.stats.mean_rop == pytest.approx(mm.mean_rop, rel=1e-6)


def test_bit_speed_spectrum_more_dispersed_at_larger_delta(config):
    small = montecarlo.run(config, 0.001, 6, seed=2, spec=SPEC, workers=2)
    large = montecarlo.run(config, 0.1, 6, seed=2, spec=SPEC, workers=2)
    ws = small.stats.spectrum['bit_speed'].relative_width()
    wl = large.stats.spectrum['bit_speed'].relative_width()
    ratio = wl / ws
    # The spectrum's spread grows with the germ's dispersion over the whole 0-2 Hz band.
    assert np.all(ratio > 10.0), ratio
    assert np.median(ratio) > 20.0, ratio


def test_solver_error_is_recorded_as_failed(config, monkeypatch):
    real = Batch.record

    def poisoning(batch, n_samples, sample_steps, node):
        """The record of 0.5 s, realization 1 (row 2 after the mean model) poisoned, the rest."""
        half = round(0.5 / SPEC.sample_dt)
        first = real(batch, half + 1, sample_steps, node)
        batch.rows.q[2, :] = np.nan
        rest = real(batch, n_samples - half, sample_steps, node)
        return {k: np.concatenate([first[k], rest[k][:, 1:]], axis=1) for k in first}

    monkeypatch.setattr(Batch, 'record', poisoning)
    res = montecarlo.run(config, 0.1, 3, seed=1, spec=SPEC, workers=1)
    assert [r['failed'] for r in res.table] == [False, True, False]
    [(index, error, failed_at)] = res.stats.failed
    assert index == 1 and error.startswith('SolverError') and failed_at == pytest.approx(0.5)
    np.testing.assert_array_equal(res.stats.realizations, [0, 2])
    js = res.stats.to_json()
    assert js['realizations'] == 2 and js['failed'][0]['realization'] == 1


def test_batch_size_does_not_change_results_bit_for_bit(config, local_run):
    """Batches of 2 on 1 and 2 workers and one batch of 5: the same bits."""
    one = montecarlo.run(config, 0.1, 4, seed=11, spec=SPEC, workers=1, batch=2)
    two = montecarlo.run(config, 0.1, 4, seed=11, spec=SPEC, workers=2, batch=2)
    assert rows(one) == rows(two) == rows(local_run)
    for k in local_run.stats.windows:
        np.testing.assert_array_equal(one.stats.windows[k], two.stats.windows[k])
        np.testing.assert_array_equal(one.stats.windows[k], local_run.stats.windows[k])


def test_batches_share_the_tasks_evenly():
    """64 realizations and the mean model in batches of 8: one of 9 and seven of 8."""
    for realizations, size, expected in (
        (64, 8, [9] + [8] * 7),
        (4, 8, [5]),
        (4, 2, [3, 2]),
        (1, 1, [2]),
        (20, 8, [7, 7, 7]),
    ):
        tasks = list(range(realizations + 1))
        batches = montecarlo._batches(tasks, size)
        assert [len(b) for _, b in batches] == expected
        assert [t for _, b in batches for t in b] == tasks
        assert [first for first, _ in batches] == [b[0] for _, b in batches]


def test_quiet_without_a_terminal(config, capsys):
    montecarlo.run(config, 0.05, 1, seed=0, spec=SPEC, workers=1)
    out = capsys.readouterr()
    assert out.out == '' and out.err == ''


def test_bad_arguments(config):
    with pytest.raises(ValueError, match=r'uncertainty\.delta'):
        montecarlo.run(config, 0.7, 2, spec=SPEC)
    with pytest.raises(ValueError, match='realizations'):
        montecarlo.run(config, 0.1, 0, spec=SPEC)
    with pytest.raises(ValueError, match='seed'):
        montecarlo.run(config, 0.1, 1, seed=-1, spec=SPEC)
    with pytest.raises(ValueError, match='workers'):
        montecarlo.run(config, 0.1, 1, workers=0, spec=SPEC)
    with pytest.raises(ValueError, match='batch'):
        montecarlo.run(config, 0.1, 1, batch=0, spec=SPEC)
    for bad in (2.5, True, '3'):
        with pytest.raises(ValueError, match='realizations must be an integer'):
            montecarlo.run(config, 0.1, bad, spec=SPEC)
    with pytest.raises(ValueError, match='scheduler must be an address'):
        montecarlo.run(config, 0.1, 1, scheduler='localhost:8786', spec=SPEC)
    off_grid = RecordSpec(duration=4.0, sample_dt=0.003, transient=1.5, window=(2.0, 4.0))
    with pytest.raises(ValueError, match=r'sample_dt must be a multiple of integrator.dt'):
        montecarlo.run(config, 0.1, 1, spec=off_grid)


def test_seed_defaults_to_the_configuration_seed(config):
    seeded = replace(config, uncertainty={'seed': 11})
    res = montecarlo.run(seeded, 0.1, 1, spec=SPEC, workers=1)
    assert res.seed == 11
    g = germ_for(0.1, 11, 0)
    assert (res.table[0]['g11'], res.table[0]['g12'], res.table[0]['g22']) == (
        g[0, 0],
        g[0, 1],
        g[1, 1],
    )


def test_dask_local_cluster_gives_the_local_statistics(config, local_run):
    distributed = pytest.importorskip('distributed')
    with distributed.LocalCluster(
        host='127.0.0.1',
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        dashboard_address=None,
    ) as cluster:
        assert cluster.scheduler_address.startswith('tcp://127.0.0.1:')
        res = montecarlo.run(
            config, 0.1, 4, seed=11, spec=SPEC, scheduler=cluster.scheduler_address
        )
    assert res.scheduler == cluster.scheduler_address and res.workers == 2
    assert strip(res.stats.to_json()) == strip(local_run.stats.to_json())
    assert rows(res) == rows(local_run)


def test_real_solver_failures_in_worker_processes(config):
    """A configuration whose fixed point cannot converge fails every realization for real."""
    bad = replace(config, integrator={'max_iterations': 1, 'tolerance': 1e-14})
    short = RecordSpec(duration=0.5, transient=0.1, window=(0.1, 0.5))
    with pytest.raises(ValueError, match=r'no successful realization out of 2 \(2 failed\)'):
        montecarlo.run(bad, 0.1, 2, seed=0, spec=short, workers=2)
    s = montecarlo.run_task(montecarlo.Task(montecarlo.with_delta(bad, 0.1), short, 0, 0))
    assert s.failed and s.error.startswith('SolverError') and s.failed_at == 0.0
