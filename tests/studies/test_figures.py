"""PNG figures from synthetic ensemble statistics: files valid, plotted data the statistics."""

import numpy as np
import pytest
from matplotlib.image import imread
from test_ensemble_statistics import SPEC, synthetic_history

from drillstring_ros.studies import figures
from drillstring_ros.studies.ensemble import Ensemble, summarize


@pytest.fixture(scope='module')
def stats():
    rng = np.random.default_rng(0)
    mm = summarize(synthetic_history(SPEC), SPEC, -1, 0.0, np.eye(2))
    ens = Ensemble(SPEC, 0.1, mean_model=mm)
    for i in range(40):
        off = slice(700, 720) if i in (3, 17) else None
        h = synthetic_history(SPEC, 1.0 + 0.2 * rng.standard_normal(), 3e-3 * (1 + 0.1 * i), off)
        ens.add(summarize(h, SPEC, i, 0.1, np.eye(2)))
    return ens.stats()


def test_spectrum_figure_plots_the_statistics(stats):
    fig = figures.spectrum_figure(stats, 'bit_speed')
    ax = fig.axes[0]
    assert ax.get_yscale() == 'log' and ax.get_xlim() == (0.0, 2.0)
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    b = stats.spectrum['bit_speed']
    np.testing.assert_array_equal(lines['mean model'].get_ydata(), b.mean_model)
    np.testing.assert_array_equal(lines['mean of the stochastic model'].get_ydata(), b.mean)
    env = ax.collections[0].get_paths()[0].vertices
    assert env[:, 1].max() == pytest.approx(b.upper.max())


def test_time_figure_marks_lost_contact(stats):
    fig = figures.time_figure(stats, 'rop', shown=4)
    ax = fig.axes[0]
    lost = [ln for ln in ax.get_lines() if ln.get_color() == 'tab:orange']
    assert len(lost) == 2  # realizations 3 and 17 left the rock in the window
    np.testing.assert_allclose(lost[1].get_ydata(), stats.windows['rop'][17] * 1e3)
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts == ['#17', '#3']
    assert '2 realizations lose contact' in ax.get_title()
    blue = [ln for ln in ax.get_lines() if ln.get_color() == 'tab:blue']
    # mean ROP grows with the index: ranks 0, 13, 26, 39 are realizations 0, 13, 26, 39
    assert len(blue) == 4
    np.testing.assert_allclose(blue[1].get_ydata(), stats.windows['rop'][13] * 1e3)


def test_representative_ranks():
    v = np.array([5.0, 1.0, 3.0, 4.0, 2.0])
    assert figures.representative(v, 3) == [0, 1, 2]  # min (1), median (3), max (5)
    assert figures.representative(v, 10) == [0, 1, 2, 3, 4]


def test_write_all_gives_valid_pngs(stats, tmp_path):
    paths = figures.write_all(stats, tmp_path / 'out')
    names = sorted(p.name for p in paths)
    assert 'spectrum_rop.png' in names and 'time_rop.png' in names and len(names) == 8
    for p in paths:
        img = imread(p)
        assert img.shape[0] > 300 and img.shape[1] > 500
        assert img[..., :3].std() > 0.05  # not blank


def test_forked_figures_are_the_serial_ones(stats, tmp_path):
    serial = figures.write_all(stats, tmp_path / 'serial')
    shared = figures.write_all(stats, tmp_path / 'shared', processes=3)
    assert [p.name for p in shared] == [p.name for p in serial]
    for a, b in zip(serial, shared, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name
