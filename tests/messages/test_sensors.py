"""The rig's sensors and MWD (messages/sensors.py) against what was asked of them: the noise's
mean and standard deviation against the configuration, the same bits for the same seed, the bit
depth a rig computes, and MWD reports of each window received exactly their delay late, holding
the window's statistics (computed here from the samples with numpy)."""

from __future__ import annotations

import dataclasses
import math
import struct

import numpy as np
import pytest
import synthetic as syn

from drillstring_ros.config import load_config, replace
from drillstring_ros.messages.sensors import NOISE_FIELDS, RigSensors, RigTopics
from drillstring_ros.stream import Sample

RATE = 100.0
NOISE = {
    'hook_load': 5.0e3,
    'surface_torque': 300.0,
    'top_drive_speed': 0.05,
    'block_position': 0.01,
    'bit_depth': 0.02,
    'hole_depth': 0.03,
}


def sensors(seed: int = 7, **sections) -> RigSensors:
    cfg = replace(load_config(), sensors=sections) if sections else load_config()
    return RigSensors(cfg.sensors, cfg.geometry.length, seed)


def rig_sample(t: float, **changes) -> Sample:
    """A synthetic sample at time t (s) with the rig's fields set."""
    base = syn.sample_at(t, syn.run_info(), syn.TOP_SPEED)
    rig = {'block_position': 0.2 * t, 'block_velocity': 0.2, 'bit_depth': 1600.0 + 0.19 * t}
    return dataclasses.replace(base, hole_depth=1601.0, **(rig | changes))


def test_noise_mean_and_standard_deviation_are_those_configured():
    rig = sensors(noise=NOISE)
    exact = sensors()
    n = 20_000
    errors = []
    for k in range(n):
        s = rig_sample(k / RATE)
        measured, _ = rig.read(s)
        truth, _ = exact.read(s)
        errors.append(np.subtract(measured.values(), truth.values()))
    errors = np.array(errors)
    std = np.array([NOISE[k] for k in NOISE_FIELDS])
    # the mean within 4 standard errors, the standard deviation within 3 % (its own
    # standard error is 1 / sqrt(2 n) = 0.5 %)
    assert np.all(np.abs(errors.mean(axis=0)) < 4.0 * std / math.sqrt(n))
    np.testing.assert_allclose(errors.std(axis=0), std, rtol=0.03)
    # independent channels: correlations at the noise level
    corr = np.corrcoef(errors.T)
    assert np.all(np.abs(corr - np.eye(len(NOISE_FIELDS))) < 0.04)


def test_same_seed_same_bits_and_the_seed_of_the_section_overrides_the_run():
    def readings(rig: RigSensors) -> list[tuple[float, ...]]:
        return [rig.read(rig_sample(k / RATE))[0].values() for k in range(600)]

    first = readings(sensors(seed=3, noise=NOISE))
    assert readings(sensors(seed=3, noise=NOISE)) == first
    assert readings(sensors(seed=4, noise=NOISE)) != first


def test_the_sensor_seed_overrides_the_run_seed():
    cfg = replace(load_config(), sensors={'noise': NOISE, 'seed': 3})
    pinned = RigSensors(cfg.sensors, 1600.0, seed=99)
    from_run = sensors(seed=3, noise=NOISE)
    for k in range(300):
        s = rig_sample(k / RATE)
        assert pinned.read(s)[0] == from_run.read(s)[0]


def test_without_noise_the_rig_reads_the_truth_and_computes_the_depths():
    rig = sensors()
    hole = []
    for k in range(1000):
        t = k / RATE
        # the bit reaches the hole bottom (1601 m) when the block has travelled 1 m (t = 5 s)
        s = rig_sample(t)
        surface, _ = rig.read(s)
        assert surface.hook_load == s.hook_load
        assert surface.surface_torque == s.top_torque
        assert surface.top_drive_speed == s.top_speed
        assert surface.block_position == s.block_position
        # the string length plus the block's travel, not the true bit depth
        assert surface.bit_depth == 1600.0 + s.block_position
        assert k == 0 or surface.bit_depth != s.bit_depth
        hole.append(surface.hole_depth)
    assert hole[0] == 1601.0
    assert hole[499] == 1601.0  # the bit above the bottom
    assert hole[-1] == pytest.approx(1600.0 + 0.2 * 999 / RATE)  # the deepest reached
    assert np.all(np.diff(hole) >= 0.0)


@pytest.mark.parametrize(('period', 'delay'), [(2.0, 0.7), (1.5, 0.0), (0.5, 3.2)])
def test_mwd_reports_come_every_period_and_arrive_their_delay_late(period, delay):
    rig = sensors(mwd={'period': period, 'delay': delay})
    duration = 20.0
    samples = [rig_sample(k / RATE) for k in range(round(duration * RATE) + 1)]
    received = []  # (sample time at reception, report)
    for s in samples:
        _, reports = rig.read(s)
        received.extend((s.time, r) for r in reports)
    ends = [r.end for _, r in received]
    # one report per completed window whose delay has elapsed, in order, one period apart
    expected = math.floor((duration - delay) / period + 1e-9)
    assert len(received) == expected
    np.testing.assert_allclose(ends, period * np.arange(1, expected + 1), atol=1e-12)
    times = np.array([s.time for s in samples])
    for t, r in received:
        assert t == pytest.approx(r.end + delay, abs=1e-9)  # received exactly the delay late
        assert r.received == pytest.approx(r.end + delay, abs=1e-12)
        assert r.window == period
        inside = (times >= r.end - period - 1e-9) & (times < r.end - 1e-9)
        speeds = np.array([s.bit_speed for s in samples])[inside]
        assert inside.sum() == round(period * RATE)
        assert r.bit_speed_mean == pytest.approx(speeds.mean(), rel=1e-12)
        assert (r.bit_speed_min, r.bit_speed_max) == (speeds.min(), speeds.max())
        wob = np.array([s.wob for s in samples])[inside]
        torque = np.array([s.torque for s in samples])[inside]
        assert r.wob == pytest.approx(wob.mean(), rel=1e-12)
        assert r.torque == pytest.approx(torque.mean(), rel=1e-12)


def test_rig_topics_stamp_the_mwd_with_its_window_end():
    info = syn.run_info()  # MWD of 1 s windows, 0.5 s late
    topics = RigTopics.of_run(dataclasses.replace(info, stamp_origin=10**12))
    names = []
    for k in range(1, 152):
        t = k / RATE
        ns = 10**12 + round(t * 1e9)
        for topic, data in topics.messages(ns, rig_sample(t)):
            names.append(topic.name)
            if topic.name == '/rig/mwd':
                sec, nanosec = struct.unpack_from('<iI', data, 4)  # after the encapsulation
                assert sec * 10**9 + nanosec == 10**12 + 10**9
                assert t == pytest.approx(1.5)
    assert names.count('/drawworks/state') == names.count('/rig/surface') == 151
    assert names.count('/rig/mwd') == 1
