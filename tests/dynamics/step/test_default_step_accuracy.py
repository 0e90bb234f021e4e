"""The default time step keeps the published statistics of the two regimes that bound it in the
convergence study (docs/dynamics.md, Time step) at the accuracy of a 5 times finer step."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import drillstring_ros as ds
from drillstring_ros.studies.convergence import (
    METRICS,
    REGIMES,
    RegimeRuns,
    largest_passing,
    measure,
    spectrum_peak,
)

FINE_DT = 0.0005  # s: within 2e-4 of the 0.25 ms reference on these regimes in the study
CONTROL_PERIOD = 0.01  # s, at the default publish rate of 100 Hz


def regime(name: str, **shorter) -> object:
    (found,) = [r for r in REGIMES if r.name == name]
    return dataclasses.replace(found, **shorter)


def test_default_step_divides_the_control_period():
    dt = ds.load_config().integrator.dt
    steps = CONTROL_PERIOD / dt
    assert steps == pytest.approx(round(steps), abs=1e-9)


@pytest.mark.parametrize('f0', [0.1234, 0.2253, 1.2])
def test_spectrum_peak_of_a_known_periodic_signal(f0):
    # Square wave + second harmonic + drift, 30 s at 100 Hz: 3.7 to 36 periods in the window.
    t = np.arange(3000) / 100.0
    x = np.sign(np.sin(2 * np.pi * f0 * t)) + 0.3 * np.sin(4 * np.pi * f0 * t + 1.0) + 0.01 * t
    assert spectrum_peak(x, 100.0) == pytest.approx(f0, rel=1e-3)


@pytest.mark.parametrize(
    'case',
    [
        regime('top speed 3 rad/s', duration=30.0, transient=10.0, spectrum_from=10.0),
        regime('setpoint 5 -> 15 rad/s', duration=35.0, transient=5.0, spectrum_from=20.0),
    ],
    ids=lambda r: r.name,
)
def test_default_step_matches_a_fine_step(case):
    dt = ds.load_config().integrator.dt
    assert dt > FINE_DT
    got, ref = measure(case, dt), measure(case, FINE_DT)
    for key in ('mean_rop', 'mean_wob'):
        assert got[key] == pytest.approx(ref[key], rel=1e-3), key
    for key in ('bit_speed_min', 'bit_speed_max'):
        assert abs(got[key] - ref[key]) <= 1e-2 * max(abs(ref[key]), 1.0), key
    assert got['stick_slip_severity'] == pytest.approx(ref['stick_slip_severity'], rel=1e-2)
    assert got['spectrum_peak'] == pytest.approx(ref['spectrum_peak'], rel=5e-3)
    for key in ('contact_fraction', 'off_bottom_fraction'):
        assert abs(got[key] - ref[key]) <= 0.005, key
    assert got['halvings'] == 0.0


def test_choice_counts_only_metrics_the_reference_fixes():
    def result(**changes):
        values = {m.key: 1.0 for m in METRICS} | {'peak_spread': 0.0}
        return values | changes

    steady = RegimeRuns(REGIMES[0], result(), result())
    steady.runs = {0.001: result(mean_rop=1.0005), 0.002: result(mean_rop=1.002)}
    # Contact fraction 30 points off after a 1e-9 change of the initial state: not counted.
    chaotic = RegimeRuns(REGIMES[1], result(), result(contact_fraction=0.7))
    chaotic.runs = {0.001: result(contact_fraction=0.9), 0.002: result(contact_fraction=0.5)}
    assert 'contact_fraction' not in chaotic.determined()
    assert chaotic.passes(0.002) and not steady.passes(0.002)
    assert largest_passing({'a': steady, 'b': chaotic}) == 0.001
    # Severity 0.7 % off at the finest step, 0.15 % at the next: it does not converge with dt.
    erratic = RegimeRuns(REGIMES[2], result(), result())
    erratic.runs = {
        0.0005: result(stick_slip_severity=1.007),
        0.001: result(stick_slip_severity=1.0015),
        0.0025: result(stick_slip_severity=1.011),
    }
    assert 'stick_slip_severity' not in erratic.determined() and erratic.passes(0.0025)
    # The same errors shrinking with the step: counted, and 2.5 ms fails on them.
    erratic.runs[0.0005] = result(stick_slip_severity=1.0007)
    assert 'stick_slip_severity' in erratic.determined() and not erratic.passes(0.0025)
