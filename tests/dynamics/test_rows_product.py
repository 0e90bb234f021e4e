"""projection.rows_product: the loop product of few rows against numpy's, on both sides of the
switch to BLAS, odd row counts included."""

from __future__ import annotations

import numpy as np
import pytest

from drillstring_ros.dynamics.projection import SMALL_ROWS, rows_product


@pytest.mark.parametrize('rows', [1, 2, 3, SMALL_ROWS - 1, SMALL_ROWS, SMALL_ROWS + 1, 16])
def test_rows_product_is_the_matrix_product(rows: int) -> None:
    rng = np.random.default_rng(rows)
    x, m = rng.normal(size=(rows, 79)), rng.normal(size=(79, 114))
    want = x @ m
    bound = 79 * np.finfo(float).eps * (np.abs(x) @ np.abs(m))  # sums of 79 products
    assert np.all(np.abs(rows_product(x, m) - want) <= bound)
    if rows <= SMALL_ROWS:  # the loops: a row's result does not depend on the other rows
        assert np.array_equal(rows_product(x[:1], m)[0], rows_product(x, m)[0])
