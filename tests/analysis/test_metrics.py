"""Sliding stick-slip metrics and torsional figures against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring_ros.analysis.metrics import (
    PeriodicMetrics,
    SlidingMetrics,
    bit_area,
    default_window,
)
from drillstring_ros.analysis.summary import RunSummary
from drillstring_ros.config import load_config, replace
from drillstring_ros.dynamics.evolve import evolve
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.model.modal import modal_analysis
from drillstring_ros.model.torsion import first_frequency, impedance, polar_moment
from drillstring_ros.stream import Sample

RATE = 100.0  # samples/s


def sample(t, bit_speed, top_speed=5.0, rop=0.004, wob=1.0e5, top_torque=6.0e3) -> Sample:
    empty = np.zeros(0)
    return Sample(
        time=t,
        bit_speed=bit_speed,
        rop=rop,
        wob=wob,
        torque=0.0,
        depth=0.0,
        on_bottom=True,
        top_speed=top_speed,
        top_setpoint=top_speed,
        top_torque=top_torque,
        hook_load=0.0,
        lateral_y=empty,
        lateral_z=empty,
        radial=empty,
        contact=np.zeros(0, dtype=bool),
        iterations=1,
    )


@pytest.fixture(scope='module')
def cfg():
    return load_config()


def test_sinusoidal_bit_speed_gives_severity_amplitude_over_mean(cfg):
    mean, amp, f = 5.0, 2.0, 0.25  # rad/s, rad/s, Hz: 4 periods in the 16 s window
    m = SlidingMetrics(16.0, RATE, bit_area(cfg))
    for i in range(4000):  # 40 s: the window keeps only the last 16 s
        t = i / RATE
        m.add(sample(t, mean + amp * math.sin(2 * math.pi * f * t)))
    r = m.result()
    assert len(m) == 1600
    assert r.window == pytest.approx(16.0 - 1 / RATE)
    assert r.time == pytest.approx(39.99)
    assert r.severity == pytest.approx(amp / mean, rel=1e-6)
    assert r.stall_fraction == 0.0


def test_stall_fraction_is_the_share_below_a_tenth_of_the_top_speed(cfg):
    # Bit speed 5 + 5 sin: below 0.5 rad/s where sin < -0.9, a share acos(0.9)/pi of a period.
    m = SlidingMetrics(40.0, RATE, bit_area(cfg))
    for i in range(4000):
        t = i / RATE
        m.add(sample(t, 5.0 + 5.0 * math.sin(2 * math.pi * 0.25 * t)))
    r = m.result()
    assert r.stall_fraction == pytest.approx(math.acos(0.9) / math.pi, abs=2 / 4000 + 1e-3)
    assert r.severity == pytest.approx(1.0, rel=1e-6)


def test_constant_state_gives_teale_mse_by_hand(cfg):
    w, rop, wob, torque = 5.215, 0.0045, 1.2e5, 7.5e3
    m = SlidingMetrics(default_window(cfg), RATE, bit_area(cfg))
    for i in range(50):
        m.add(sample(i / RATE, w, top_speed=w, rop=rop, wob=wob, top_torque=torque))
    r = m.result()
    area = math.pi / 4 * 0.3**2  # hole diameter 0.3 m
    n = w / (2 * math.pi)  # rev/s
    assert r.mse == pytest.approx(wob / area + 2 * math.pi * n * torque / (area * rop), rel=1e-12)
    assert (r.mean_rop, r.mean_wob, r.mean_surface_torque) == pytest.approx((rop, wob, torque))
    assert r.severity == 0.0
    assert r.window == pytest.approx(49 / RATE)


def test_mse_is_infinite_without_penetration(cfg):
    m = SlidingMetrics(1.0, RATE, bit_area(cfg))
    m.add(sample(0.0, 5.0, rop=0.0))
    assert m.result().mse == math.inf


def test_empty_window_is_nan(cfg):
    r = SlidingMetrics(1.0, RATE, bit_area(cfg)).result()
    assert math.isnan(r.severity) and math.isnan(r.mse)


def test_drill_pipe_impedance_by_hand(cfg):
    ip = math.pi / 32 * (0.127**4 - 0.095**4)
    g = 210.0e9 / (2 * 1.29)
    assert polar_moment(cfg.geometry.sections[0]) == pytest.approx(ip)
    assert impedance(cfg) == pytest.approx(ip * math.sqrt(g * 7850.0), rel=1e-12)
    assert impedance(cfg) == pytest.approx(443.0, rel=0.01)


def test_first_torsional_frequency_of_pipe_with_collar(cfg):
    # One pipe of length L held at the top, a collar section below: beta tan(beta) = J_p / J_c
    # holds only for a rigid collar; compare instead with the held-top finite-element modes.
    omega = first_frequency(cfg)
    assert omega / (2 * math.pi) == pytest.approx(0.23, abs=0.005)
    held = modal_analysis(replace(cfg, discretization={'torsional_basis': 'held_top'}))
    tors = held.omega[(held.family == 'torsional') & (held.omega > 1e-6)]
    assert omega == pytest.approx(float(np.min(tors)), rel=2e-3)
    assert default_window(cfg) == pytest.approx(2 * 2 * math.pi / omega)


def test_window_over_a_whole_run_agrees_with_the_run_summary(cfg):
    samples = [s for s, _ in evolve(Simulator(cfg), RATE, until=10.0)][1:]
    summary = RunSummary()
    metrics = SlidingMetrics(len(samples) / RATE, RATE, bit_area(cfg))
    for s in samples:
        summary.add(s)
        metrics.add(s)
    r, ref = metrics.result(), summary.result()
    # one definition, (max - min) / (2 mean); the means are summed in different orders
    assert r.severity == pytest.approx(ref['stick_slip_severity'], rel=1e-12)
    assert r.stall_fraction == ref['stall_fraction']
    assert r.mean_rop == pytest.approx(ref['mean_rop'], rel=1e-12)
    assert r.mean_wob == pytest.approx(ref['mean_wob'], rel=1e-12)


@pytest.mark.parametrize('size', [1, 7, 25, 64, 300])
def test_samples_added_together_give_the_reports_of_single_adds(cfg, size):
    """PeriodicMetrics.add_many in parts of ``size`` samples (a window of 0.5 s = 50 samples,
    a report every 0.3 s; parts longer than both) reports, bit for bit and at the same
    samples, what a window fed by SlidingMetrics.add gives every 0.3 s after the first."""
    rng = np.random.default_rng(3)
    samples = [
        sample(k / RATE, *rng.uniform(0.5, 9.0, 2), *rng.uniform(1e-3, 5e-3, 1), 1e5, 6e3)
        for k in range(1000)
    ]
    reference = SlidingMetrics.from_config(cfg, RATE, 0.5)
    expected = []
    for k, s in enumerate(samples):
        reference.add(s)
        if k and k % 30 == 0:  # every 0.3 s after the first sample
            expected.append((k, reference.result()))
    many = PeriodicMetrics(cfg, RATE, 0.5, 0.3)
    got = []
    for start in range(0, len(samples), size):
        reports = many.add_many(samples[start : start + size])
        got += [(m.time, m) for m in reports]
    assert [m for _, m in got] == [m for _, m in expected]
    assert [t for t, _ in got] == [samples[k].time for k, _ in expected]
