"""The random germ G of the nonparametric bit-rock model (Ritto, Soize & Sampaio, appendix A).

G is a random 2x2 symmetric positive-definite matrix with E{G} = I and dispersion
delta = {1/2 E ||G - I||_F^2}^(1/2). Its maximum-entropy density (eq. 23) is the Wishart
law with 3/delta^2 degrees of freedom and scale (delta^2 / 3) I; it is generated as
G = L^T L with L upper triangular and independent entries (Soize's construction):
off-diagonal sigma V, V standard normal; diagonal j (1-based) sigma sqrt(2 V_j), V_j gamma of
shape 3/(2 delta^2) + (1 - j)/2 and scale 1; sigma = delta / sqrt(3).
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_ros.config import Uncertainty, check_number

N = 2  # size of the germ: (axial speed, rotation speed) of the bit


def check_delta(delta: float) -> float:
    """``delta`` as a float, checked by the configuration's one rule for uncertainty.delta
    (0 <= delta < sqrt(3/7), as at load): ConfigError, a ValueError naming the key, if not."""
    meta = Uncertainty.__dataclass_fields__['delta'].metadata
    return float(check_number('uncertainty.delta', delta, meta))


def sample_germ(delta: float, size: int, rng: np.random.Generator) -> np.ndarray:
    """``size`` independent germs G, array (size, 2, 2); delta = 0 gives identities exactly."""
    d = check_delta(delta)
    if isinstance(size, bool) or int(size) != size or size < 0:
        raise ValueError(f'size must be a non-negative integer, got {size!r}')
    size = int(size)
    if d == 0.0:
        return np.tile(np.eye(N), (size, 1, 1))
    sigma = d / math.sqrt(N + 1)
    j = np.arange(1, N + 1)
    shape = (N + 1) / (2.0 * d * d) + (1.0 - j) / 2.0
    gam = rng.gamma(shape, 1.0, size=(size, N))
    off = rng.standard_normal(size=(size, N * (N - 1) // 2))
    lg = np.zeros((size, N, N))
    lg[:, j - 1, j - 1] = sigma * np.sqrt(2.0 * gam)
    iu = np.triu_indices(N, 1)
    lg[:, iu[0], iu[1]] = sigma * off
    return np.einsum('sji,sjk->sik', lg, lg)


def germ_for(delta: float, seed: int, realization: int) -> np.ndarray:
    """The germ (2, 2) of realization ``realization`` of the run seeded ``seed``.

    Reproducible from (seed, realization) alone, independent of how realizations are
    distributed over workers: the stream is ``default_rng(SeedSequence([seed, realization]))``.
    """
    for name, value in (('seed', seed), ('realization', realization)):
        if isinstance(value, bool) or int(value) != value or value < 0:
            raise ValueError(f'{name} must be a non-negative integer, got {value!r}')
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(realization)]))
    return sample_germ(delta, 1, rng)[0]
