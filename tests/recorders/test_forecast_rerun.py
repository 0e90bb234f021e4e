"""The rerun series of a forecast: one per scenario, banded signal and quantile, on the
simulation timeline from the fork on."""

import numpy as np

from drillstring_ros.recorders.rerun.forecast import forecast_entities


def test_each_quantile_of_each_scenario_is_a_series_from_the_fork():
    band = {
        'name': '8 rad/s',
        'times': [0.0, 0.1, 0.2],
        'quantiles': [0.05, 0.95],
        'bit_speed': [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        'rop': [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
    }
    series = forecast_entities({'start_time': 30.0, 'bands': [band, {**band, 'name': ''}]})
    names = [name for name, _, _ in series]
    assert names[:4] == [
        'forecast/bit_speed/8_rad_s/q0.05',
        'forecast/bit_speed/8_rad_s/q0.95',
        'forecast/rop/8_rad_s/q0.05',
        'forecast/rop/8_rad_s/q0.95',
    ]
    assert names[4] == 'forecast/bit_speed/scenario/q0.05'
    _, times, values = series[1]
    assert np.array_equal(times, [30.0, 30.1, 30.2]) and values.tolist() == [4.0, 5.0, 6.0]
