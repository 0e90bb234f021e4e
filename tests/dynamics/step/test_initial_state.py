"""The initial lateral state: a bow of the drill pipe by default, checked against the clearance."""

from __future__ import annotations

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.config import ConfigError, replace
from drillstring_ros.dynamics.step.initial_state import bow_span
from drillstring_ros.model.modal import modal_analysis
from drillstring_ros.studies.ensemble import amplitude_spectrum

CFG = ds.load_config()


@pytest.fixture(scope='module')
def basis():
    return modal_analysis(CFG)


def test_default_bow_is_a_half_sine_of_the_drill_pipe(basis):
    sim = ds.Simulator(CFG, basis=basis)
    x = sim.node_positions
    y = sim.sample().lateral_y
    span = bow_span(CFG)
    assert span == 1400.0 and CFG.operation.initial_lateral_shape == 'bow'
    inside = x <= span
    bow = 0.01 * np.sin(np.pi * x[inside] / span)
    # The M-projection on the kept modes reproduces the half-sine to 1 % of its peak.
    np.testing.assert_allclose(y[inside], bow, atol=1e-4)
    assert np.max(np.abs(y[~inside])) < 1e-4
    assert np.max(np.abs(sim.sample().lateral_z)) == 0.0


def test_lowest_mode_is_confined_to_the_collars(basis):
    cfg = replace(CFG, operation={'initial_lateral_shape': 'lowest_mode'})
    s = ds.Simulator(cfg, basis=basis).sample()
    peak = int(np.argmax(np.abs(s.lateral_y)))
    assert basis.model.x[peak] > 1400.0
    assert np.max(np.abs(s.lateral_y)) == pytest.approx(0.01, rel=1e-12)
    i700 = int(np.argmin(np.abs(basis.model.x - 700.0)))
    assert abs(s.lateral_y[i700]) < 1e-4  # below 1 % of the peak at 700 m


@pytest.mark.parametrize('shape', ['bow', 'lowest_mode'])
def test_deflection_beyond_the_clearance_is_refused(basis, shape):
    # Clearance (0.3 - 0.127) / 2 = 86.5 mm along the drill pipe, 35.7 mm along the collars.
    cfg = replace(
        CFG, operation={'initial_lateral_deflection': 0.09, 'initial_lateral_shape': shape}
    )
    with pytest.raises(ConfigError, match='borehole clearance') as info:
        ds.Simulator(cfg, basis=basis)
    assert '\n' not in str(info.value)


def test_radial_spectrum_at_700_m_spans_three_decades(basis):
    # The paper's figure 3 layout: 20 s, spectrum of the last 15 s up to 2 Hz, 10 ms samples.
    sim = ds.Simulator(CFG, basis=basis)
    node = int(np.argmin(np.abs(sim.node_positions - 700.0)))
    radial = np.array([sim.step(k * 0.01).radial[node] for k in range(500, 2001)])
    _, amp = amplitude_spectrum(radial, 0.01, 2.0)
    assert 1e-7 <= amp.min() and amp.max() <= 1e-1
    assert np.log10(amp.max() / amp.min()) >= 3.0
