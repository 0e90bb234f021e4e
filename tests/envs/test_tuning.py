"""The tuning example at suite size: the cross-entropy method over the vector env lowers the
severity and raises the return of the untuned SoftTorque law at the stick-slip map's worst
point; its figure is a PNG read back by matplotlib."""

import matplotlib.image
import pytest

import drillstring_ros as ds
from drillstring_ros.envs.figures import plot_tuning
from drillstring_ros.envs.tuning import operating_point, tune


@pytest.fixture(scope='module')
def result():
    config = ds.load_config(None, {'operation': operating_point(250e3, 8.0)})
    return tune(config, iterations=2, population=4, episode_length=6.0)


def test_the_first_iteration_is_the_untuned_law(result):
    assert len(result) == 3
    assert result[0].factors == (1.0, 1.0)
    assert result[0].best >= result[0].reward  # the population searched around it


def test_tuning_lowers_the_severity_of_the_untuned_law(result):
    untuned, tuned = result[0], result[1]
    assert tuned.factors != untuned.factors
    assert tuned.reward > untuned.reward
    assert tuned.severity < 0.7 * untuned.severity


def test_the_figure_is_a_png(result, tmp_path):
    path = tmp_path / 'tuning.png'
    plot_tuning(result, str(path))
    image = matplotlib.image.imread(path)
    assert image.shape[0] > 300 and image.shape[1] > 500


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match='population >= 2'):
        tune(ds.load_config(), iterations=1, population=1, episode_length=1.0)
