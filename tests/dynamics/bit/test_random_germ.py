"""The random germ of appendix A against its defining properties and the Wishart law (eq. 23)."""

import math

import numpy as np
import pytest
from scipy import stats

import drillstring_ros as ds
from drillstring_ros.config import DELTA_MAX
from drillstring_ros.dynamics.bit.germ import germ_for, sample_germ

DELTAS = [0.001, 0.1, 0.3, 0.6]
N_SAMPLES = 40_000


@pytest.fixture(scope='module', params=DELTAS)
def draws(request):
    delta = request.param
    rng = np.random.default_rng(12345)
    return delta, sample_germ(delta, N_SAMPLES, rng)


def test_exported():
    assert ds.sample_germ is sample_germ


def test_shape_and_symmetry(draws):
    _, g = draws
    assert g.shape == (N_SAMPLES, 2, 2)
    np.testing.assert_array_equal(g, np.swapaxes(g, 1, 2))


def test_mean_is_identity_within_4_standard_errors(draws):
    _, g = draws
    mean = g.mean(axis=0)
    se = g.std(axis=0, ddof=1) / math.sqrt(len(g))
    assert np.all(np.abs(mean - np.eye(2)) <= 4.0 * se), (mean, se)


def test_dispersion_within_2_percent(draws):
    delta, g = draws
    est = math.sqrt(0.5 * np.mean(np.sum((g - np.eye(2)) ** 2, axis=(1, 2))))
    assert abs(est / delta - 1.0) < 0.02, est


def test_every_sample_positive_definite(draws):
    _, g = draws
    assert np.all(np.linalg.eigvalsh(g)[:, 0] > 0.0)
    np.linalg.cholesky(g)  # raises LinAlgError on any non-positive-definite sample


def test_diagonal_marginals_are_the_gamma_laws(draws):
    """G11 = 2 sigma^2 V1 is Gamma(3/(2 d^2), scale 2 d^2/3): variance and skewness."""
    delta, g = draws
    k = 3.0 / (2.0 * delta**2)
    theta = 2.0 * delta**2 / 3.0
    g11 = g[:, 0, 0]
    var = k * theta**2  # = 2 delta^2 / 3
    assert abs(g11.var(ddof=1) / var - 1.0) < 0.05
    assert stats.kstest(g11, stats.gamma(k, scale=theta).cdf).pvalue > 1e-3
    # Moments of the Wishart law of eq. 23: Var G12 = delta^2 / 3, E{det G} = 1 - delta^2/3.
    assert abs(g[:, 0, 1].var(ddof=1) / (delta**2 / 3.0) - 1.0) < 0.05
    det = np.linalg.det(g)
    assert abs(det.mean() - (1.0 - delta**2 / 3.0)) < 4.0 * det.std() / math.sqrt(len(g))


def test_matches_max_entropy_density_two_sample(draws):
    """Eq. 23, p ~ det(G)^(3(1-d^2)/(2d^2)) exp(-3 tr G / (2 d^2)), is Wishart(3/d^2, d^2/3 I).

    scipy's Wishart sampler (Bartlett decomposition, not our code) is compared by two-sample
    Kolmogorov-Smirnov tests on the trace, determinant, off-diagonal entry and eigenvalues.
    """
    delta, g = draws
    ref = stats.wishart(df=3.0 / delta**2, scale=(delta**2 / 3.0) * np.eye(2)).rvs(
        size=N_SAMPLES, random_state=np.random.default_rng(7)
    )
    for f in (
        lambda a: np.trace(a, axis1=1, axis2=2),
        np.linalg.det,
        lambda a: a[:, 0, 1],
        lambda a: np.linalg.eigvalsh(a)[:, 0],
        lambda a: np.linalg.eigvalsh(a)[:, 1],
    ):
        assert stats.ks_2samp(f(g), f(ref)).pvalue > 1e-3


def test_density_normalizes_over_samples():
    """The log-density of eq. 23 written by hand equals scipy's Wishart logpdf up to a constant."""
    delta = 0.3
    g = sample_germ(delta, 200, np.random.default_rng(3))
    a = 3.0 * (1.0 - delta**2) / (2.0 * delta**2)
    b = 3.0 / (2.0 * delta**2)
    ours = a * np.log(np.linalg.det(g)) - b * np.trace(g, axis1=1, axis2=2)
    ref = stats.wishart(df=3.0 / delta**2, scale=(delta**2 / 3.0) * np.eye(2)).logpdf(
        np.moveaxis(g, 0, -1)
    )
    diff = ref - ours
    assert np.ptp(diff) < 1e-8 * np.abs(diff).max()


def test_delta_zero_is_identity_exactly():
    g = sample_germ(0.0, 5, np.random.default_rng(0))
    np.testing.assert_array_equal(g, np.tile(np.eye(2), (5, 1, 1)))


def test_tiny_delta_is_near_identity():
    g = sample_germ(1e-9, 1000, np.random.default_rng(0))
    assert np.abs(g - np.eye(2)).max() < 1e-8


@pytest.mark.parametrize('bad', [DELTA_MAX, 0.7, 1.0, -0.1, math.nan, math.inf])
def test_inadmissible_delta_refused(bad):
    with pytest.raises(ValueError, match=r'uncertainty\.delta'):
        sample_germ(bad, 10, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r'uncertainty\.delta'):
        germ_for(bad, 0, 0)


def test_largest_admissible_delta_accepted():
    g = sample_germ(np.nextafter(DELTA_MAX, 0.0), 100, np.random.default_rng(0))
    assert np.all(np.linalg.eigvalsh(g)[:, 0] > 0.0)


def test_bad_size_refused():
    with pytest.raises(ValueError):
        sample_germ(0.1, -1, np.random.default_rng(0))
    with pytest.raises(ValueError):
        sample_germ(0.1, 2.5, np.random.default_rng(0))
    assert sample_germ(0.1, 0, np.random.default_rng(0)).shape == (0, 2, 2)


def test_same_seed_and_realization_same_germ():
    np.testing.assert_array_equal(germ_for(0.1, 42, 7), germ_for(0.1, 42, 7))


def test_different_realizations_and_seeds_differ():
    germs = [germ_for(0.1, 42, i) for i in range(50)]
    flat = np.array([g.ravel() for g in germs])
    assert len(np.unique(flat, axis=0)) == 50
    assert not np.array_equal(germ_for(0.1, 42, 0), germ_for(0.1, 43, 0))


def test_germ_for_is_the_documented_stream():
    rng = np.random.default_rng(np.random.SeedSequence([5, 3]))
    np.testing.assert_array_equal(germ_for(0.2, 5, 3), sample_germ(0.2, 1, rng)[0])


def test_bad_seed_refused():
    with pytest.raises(ValueError):
        germ_for(0.1, -1, 0)
    with pytest.raises(ValueError):
        germ_for(0.1, 0, 1.5)
