"""The step called through its specialization: the kernel's own results, typed once, typed
afresh after ``retype`` (new records), and the batch's rows stepped on one reduced model."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

import drillstring_ros as ds
from drillstring_ros.dynamics.batch.rows import Batch
from drillstring_ros.dynamics.step.dispatch import Specialized


@njit
def _scaled(x, k):
    return x * k


def test_a_specialization_gives_the_kernels_results_and_is_typed_once() -> None:
    call = Specialized(_scaled)
    x = np.arange(3.0)
    assert np.array_equal(call(x, 2.0), _scaled(x, 2.0))
    assert np.array_equal(call(x + 1.0, 0.5), (x + 1.0) * 0.5)
    assert len(_scaled.signatures) == 1


def test_retype_takes_the_specialization_of_the_new_types() -> None:
    call = Specialized(_scaled)
    call(np.arange(3.0), 2.0)
    call.retype()
    got = call(np.arange(3), 2)
    assert got.dtype == np.int64 and got.tolist() == [0, 2, 4]


def test_a_simulator_that_adopts_new_arrays_steps_them() -> None:
    """After ``adopt`` the step writes the adopted arrays, the old ones are left as they were."""
    config = ds.load_config()
    sim, twin = ds.Simulator(config), ds.Simulator(config)
    old = sim.state
    kept = old.q.copy()
    rows = type(old)(*(np.empty((2, *x.shape), dtype=x.dtype) for x in old))
    counters = np.zeros((2, sim.counters.size), dtype=sim.counters.dtype)
    sim.adopt(type(old)(*(x[1] for x in rows)), counters[1])
    sim.step(0.1)
    twin.step(0.1)
    assert np.array_equal(old.q, kept)
    assert np.array_equal(rows.q[1], twin.state.q)
    assert counters[1].tolist() == twin.counters.tolist()


def test_a_batch_needs_one_reduced_model() -> None:
    config = ds.load_config()
    first = ds.Simulator(config)
    other = ds.Simulator(config, basis=first.basis)
    with pytest.raises(ValueError, match='share one reduced model'):
        Batch([first, other])
    assert Batch([first, ds.Simulator(config, reduced=first.reduced)]).reduced is first.reduced
