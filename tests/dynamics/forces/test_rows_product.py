"""projection.rows_product_into: the C loop product against numpy's, for every block of rows
(4, 2, 1) and column counts that leave a partial block (its last vector partial or not); every
entry of the output is written, and a row's or a column's sums are the same bits wherever it
falls in the blocks."""

from __future__ import annotations

import numpy as np
import pytest

from drillstring_ros.dynamics.forces.projection import rows_product_into


def rows_product(x: np.ndarray, m: np.ndarray) -> np.ndarray:
    out = np.full((x.shape[0], m.shape[1]), np.nan)
    rows_product_into(x, m, out)
    return out


@pytest.mark.parametrize('shape', [(79, 114), (114, 79), (200, 5), (16, 32)])
@pytest.mark.parametrize('rows', [1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 33])
def test_rows_product_is_the_matrix_product(rows: int, shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(rows)
    x, m = rng.normal(size=(rows, shape[0])), rng.normal(size=shape)
    want = x @ m
    bound = shape[0] * np.finfo(float).eps * (np.abs(x) @ np.abs(m))  # sums of n products
    assert np.all(np.abs(rows_product(x, m) - want) <= bound)
    whole = rows_product(x, m)
    for r in range(rows):  # a row's result does not depend on the other rows
        assert np.array_equal(rows_product(x[r : r + 1], m)[0], whole[r])


@pytest.mark.parametrize('k', [1, 2, 3, 4, 5, 15, 16, 17, 19, 31, 79, 114])
def test_a_column_is_the_same_in_every_block(k: int) -> None:
    """Each column alone, and the columns from each offset on (every tail width and vector
    alignment), give the bits of the whole product: every sum is one chain in the order of i."""
    rng = np.random.default_rng(k)
    x, m = rng.normal(size=(2, 83)), rng.normal(size=(83, k))
    whole = rows_product(x, m)
    for j in range(k):
        assert np.array_equal(
            rows_product(x, np.ascontiguousarray(m[:, j : j + 1]))[:, 0], whole[:, j]
        )
        assert np.array_equal(rows_product(x, np.ascontiguousarray(m[:, j:])), whole[:, j:])
