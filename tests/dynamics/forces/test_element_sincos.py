"""The vectorized sin and cos of the element kernel (element_kernel.c) against libm."""

from __future__ import annotations

import math

import numpy as np

from drillstring_ros.dynamics.forces.element import SINCOS_LIMIT, sincos


def _libm(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.array([math.sin(v) for v in x]), np.array([math.cos(v) for v in x])


def test_sincos_within_an_ulp_of_libm_up_to_the_limit():
    rng = np.random.default_rng(3)
    x = np.concatenate(
        [
            rng.uniform(-SINCOS_LIMIT, SINCOS_LIMIT, 20000),
            rng.uniform(-20.0, 20.0, 20000),
            10.0 ** rng.uniform(-12, 0, 2000),
            np.arange(-400, 400) * (math.pi / 4),  # the quadrant boundaries
            np.arange(-600000, 600000, 97) * (math.pi / 2),  # near the zeros, up to the limit
        ]
    )
    sn, cs = np.empty_like(x), np.empty_like(x)
    sincos(x, sn, cs)
    want_s, want_c = _libm(x)
    # an ulp of the value (the polynomials), or 1e-20 absolute near the zeros (pi/2 carried to
    # 86 bits in the reduction, times |x| / (pi/2) < 2^20)
    for got, want in ((sn, want_s), (cs, want_c)):
        assert np.all(np.abs(got - want) <= np.maximum(np.spacing(np.abs(want)), 1e-20))


def test_sincos_beyond_the_limit_is_libm():
    x = np.array([0.5, 3.0 * SINCOS_LIMIT, -7.0])
    sn, cs = np.empty(3), np.empty(3)
    sincos(x, sn, cs)
    want_s, want_c = _libm(x)
    np.testing.assert_array_equal(sn, want_s)
    np.testing.assert_array_equal(cs, want_c)
