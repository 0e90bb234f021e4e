"""The SoftTorque law against closed forms: torque step, sinusoidal torque, speed limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring_ros.config import load_config, replace
from drillstring_ros.controllers.softtorque import (
    CORNER_FRACTION,
    SoftTorque,
    StampedSoftTorque,
    StringTorque,
    default_corner,
)
from drillstring_ros.dynamics.rig.top_drive import TopDrive
from drillstring_ros.model.torsion import first_frequency, impedance

DT = 0.01  # s


@pytest.fixture(scope='module')
def cfg():
    return load_config()


def test_gains_come_from_the_configuration(cfg):
    law = SoftTorque.from_config(cfg)
    assert law.impedance == impedance(cfg)
    assert law.corner == default_corner(cfg) == pytest.approx(first_frequency(cfg) / 3)
    assert CORNER_FRACTION == pytest.approx(1 / 3)
    assert law.max_speed == cfg.operation.max_top_speed
    assert law.string_torque.inertia == 0.0  # the kinematic drive reports the string torque
    pi = replace(cfg, top_drive={'model': 'pi'})
    assert SoftTorque.from_config(pi).string_torque.inertia == pi.top_drive.inertia


def test_string_torque_is_the_motor_torque_less_the_rotor_inertia_torque(cfg):
    # A PI drive against a known string torque oscillating at the first torsional frequency:
    # from the drive's reported (motor torque, speed) the estimate recovers that string
    # torque. The drive's step is trapezoidal with the string torque held over the step, so
    # J (w1 - w0) / dt = (T_m0 + T_m1) / 2 - T_s, so T_m1 - J dw/dt exceeds T_s by exactly
    # (T_m1 - T_m0) / 2, the half-step lag of the finite difference (O(dt)).
    pi = replace(cfg, top_drive={'model': 'pi'})
    drive = TopDrive(pi.top_drive, speed=5.0, string_torque=6.0e3)
    estimate = StringTorque.from_config(pi)
    w = first_frequency(cfg)
    dt = 1e-3
    assert estimate(drive.motor_torque, drive.speed, dt) == drive.motor_torque  # no history
    errors, motor_minus_string = [], []
    for k in range(1, 20001):
        t_s = 6.0e3 + 2.0e3 * math.sin(w * k * dt)
        last_motor = drive.motor_torque
        drive.step(dt, 5.0, t_s)
        got = estimate(drive.motor_torque, drive.speed, dt)
        errors.append(got - t_s - 0.5 * (drive.motor_torque - last_motor))
        motor_minus_string.append(drive.motor_torque - t_s)
    assert max(abs(e) for e in errors) < 1e-6 * 2.0e3
    # the inertia torque removed is not small: the motor torque is not the string torque
    assert max(abs(d) for d in motor_minus_string[1000:]) > 0.05 * 2.0e3
    assert StringTorque(0.0)(1.0e3, 7.0, dt) == 1.0e3
    with pytest.raises(ValueError, match='inertia'):
        StringTorque(-1.0)


def test_torque_step_gives_a_correction_decaying_at_the_corner(cfg):
    # HP of a step dT: dT exp(-wc t), exactly at the samples (exact pole): the mean drilling
    # torque leaves the setpoint at its nominal value.
    law = SoftTorque.from_config(cfg)
    nominal, t0, step = 5.0, 6.0e3, 1.0e3
    assert law.command(nominal, t0, DT) == nominal
    got = np.array([law.command(nominal, t0 + step, DT) for _ in range(2000)])
    t = DT * np.arange(1, 2001)
    expected = nominal - step / law.impedance * np.exp(-law.corner * t)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_sinusoidal_torque_gives_the_high_pass_gain_over_z(cfg):
    law = SoftTorque.from_config(cfg)
    w = first_frequency(cfg)
    amp = 2.0e3
    n = int(round(200.0 / DT))
    t = DT * np.arange(n)
    corr = np.array([law.correction(6.0e3 + amp * math.sin(w * x), DT) for x in t])
    steady = corr[t > 150.0]
    gain = w / math.hypot(w, law.corner)  # |s / (s + wc)| at s = i w
    assert 0.5 * (steady.max() - steady.min()) == pytest.approx(
        amp / law.impedance * gain, rel=0.01
    )
    assert gain == pytest.approx(1 / math.sqrt(1 + CORNER_FRACTION**2))


def test_commands_stay_within_the_accepted_setpoints(cfg):
    law = SoftTorque(impedance(cfg), default_corner(cfg), max_speed=10.0)
    law.command(5.0, 0.0, DT)
    assert law.command(5.0, 1.0e5, DT) == 0.0  # -HP / Z far below zero
    law.reset()
    law.command(5.0, 0.0, DT)
    assert law.command(5.0, -1.0e5, DT) == 10.0


def test_bad_law_parameters_are_rejected():
    with pytest.raises(ValueError, match='positive'):
        SoftTorque(0.0, 1.0)


def test_stamped_states_repeat_restart_and_pass_the_nominal(cfg):
    torques = [6.0e3 + 3.0e3 * math.sin(0.7 * k) for k in range(40)]
    nominal = cfg.operation.top_speed
    stamped = StampedSoftTorque(SoftTorque.from_config(cfg), nominal)
    law = SoftTorque.from_config(cfg)
    for k, torque in enumerate(torques):
        expected = law.state_command(nominal, torque, nominal, 0.0 if k == 0 else DT)
        assert stamped.command(k * DT, torque, nominal) == expected
        assert stamped.command(k * DT, torque + 1e3, nominal) == expected  # same stamp
    fresh = SoftTorque.from_config(cfg)  # a stamp that goes back: a new filter
    assert stamped.command(0.0, torques[5], nominal) == fresh.state_command(
        nominal, torques[5], nominal, 0.0
    )
    stamped.enable(False)
    assert stamped.command(DT, torques[9], nominal) == nominal
    stamped.enable(True)  # restarts from zero: the first torque gives no correction
    assert stamped.command(2 * DT, torques[3], nominal) == pytest.approx(nominal, abs=1e-12)
