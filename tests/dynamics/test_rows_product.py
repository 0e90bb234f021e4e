"""projection.rows_product_into: the C loop product of few rows against numpy's, on both sides
of the switch to BLAS, odd row counts included, with column counts that leave a partial block
of the C loop (of 16 columns) and sums longer than its padded copies (of 64 rows); every entry
of the output is written."""

from __future__ import annotations

import numpy as np
import pytest

from drillstring_ros.dynamics.projection import SMALL_ROWS, rows_product_into


def rows_product(x: np.ndarray, m: np.ndarray) -> np.ndarray:
    out = np.full((x.shape[0], m.shape[1]), np.nan)
    rows_product_into(x, m, out)
    return out


@pytest.mark.parametrize('shape', [(79, 114), (114, 79), (200, 5), (16, 32)])
@pytest.mark.parametrize('rows', [1, 2, 3, SMALL_ROWS - 1, SMALL_ROWS, SMALL_ROWS + 1, 16])
def test_rows_product_is_the_matrix_product(rows: int, shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(rows)
    x, m = rng.normal(size=(rows, shape[0])), rng.normal(size=shape)
    want = x @ m
    bound = shape[0] * np.finfo(float).eps * (np.abs(x) @ np.abs(m))  # sums of n products
    assert np.all(np.abs(rows_product(x, m) - want) <= bound)
    if rows <= SMALL_ROWS:  # the C loop: a row's result does not depend on the other rows
        assert np.array_equal(rows_product(x[:1], m)[0], rows_product(x, m)[0])
        assert np.array_equal(rows_product(x[-1:], m)[0], rows_product(x, m)[-1])
