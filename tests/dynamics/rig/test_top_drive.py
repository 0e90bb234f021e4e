"""PI top drive alone: closed-loop step and disturbance responses against the analytic
second-order solutions, zero steady error, the torque limit, and a rotor on a torsional spring
against the exact solution of the linear system."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from drillstring_ros.config import ConfigError, load_config, replace
from drillstring_ros.dynamics.rig.top_drive import TopDrive, damping_ratio, natural_frequency
from drillstring_ros.model.torsion import first_frequency, impedance

DT = 0.002  # s, the simulator's step


@pytest.fixture(scope='module')
def cfg():
    return load_config().top_drive


def loop_figures(cfg):
    wn = natural_frequency(cfg)
    zeta = damping_ratio(cfg)
    return wn, zeta, zeta * wn, wn * math.sqrt(1.0 - zeta**2)


def run(drive, setpoint, load, duration):
    n = int(round(duration / DT))
    return np.array([drive.step(DT, setpoint, load) for _ in range(n)])


def test_default_loop_figures_are_the_documented_ones(cfg):
    wn, zeta, _, _ = loop_figures(cfg)
    assert wn == pytest.approx(math.sqrt(10.0))
    assert zeta == pytest.approx(0.79, abs=0.005)
    assert cfg.model == 'kinematic'


def test_step_response_is_the_analytic_second_order_one(cfg):
    # w / w_sp = (kp s + ki) / (J s^2 + kp s + ki) = 1 - s / (s^2 + 2 sigma s + wn^2) in the
    # step response: w(t) = 1 - exp(-sigma t) (cos wd t - sigma / wd sin wd t).
    _, _, sigma, wd = loop_figures(cfg)
    drive = TopDrive(cfg)
    w = run(drive, 1.0, 0.0, 6.0)
    t = DT * np.arange(1, len(w) + 1)
    exact = 1.0 - np.exp(-sigma * t) * (np.cos(wd * t) - sigma / wd * np.sin(wd * t))
    assert np.max(np.abs(w - exact)) < 2e-4
    # Overshoot: y' = 0 where tan(wd t) = 2 sigma wd / (sigma^2 - wd^2).
    tp = math.atan2(2.0 * sigma * wd, sigma**2 - wd**2) / wd
    overshoot = -math.exp(-sigma * tp) * (math.cos(wd * tp) - sigma / wd * math.sin(wd * tp))
    assert overshoot > 0.05
    assert np.max(w) - 1.0 == pytest.approx(overshoot, abs=2e-4)
    assert t[np.argmax(w)] == pytest.approx(tp, abs=2 * DT)


def test_load_torque_step_leaves_no_steady_error(cfg):
    # A string torque step T on a drive at speed: dw(t) = -T / (J wd) exp(-sigma t) sin(wd t);
    # the integral ends carrying the whole load.
    _, _, sigma, wd = loop_figures(cfg)
    speed, load = 5.0, 12.0e3
    drive = TopDrive(cfg, speed=speed)
    w = run(drive, speed, load, 20.0)
    t = DT * np.arange(1, len(w) + 1)
    exact = speed - load / (cfg.inertia * wd) * np.exp(-sigma * t) * np.sin(wd * t)
    assert np.max(np.abs(w - exact)) < 1e-3 * load / (cfg.inertia * wd)
    assert abs(w[-1] - speed) < 1e-12
    assert drive.motor_torque == pytest.approx(load, rel=1e-12)


def test_motor_torque_limit_bounds_the_acceleration(cfg):
    load = 5.0e3
    drive = TopDrive(cfg, speed=0.0, string_torque=load)
    setpoint = 15.0  # kp * 15 rad/s is far beyond the motor limit
    w = run(drive, setpoint, load, 0.4)  # saturated until kp (15 - w) + I < max_torque
    t = DT * np.arange(1, len(w) + 1)
    np.testing.assert_allclose(w, (cfg.max_torque - load) / cfg.inertia * t, rtol=1e-12)
    assert drive.motor_torque == cfg.max_torque
    run(drive, setpoint, load, 60.0)
    assert drive.speed == pytest.approx(setpoint, abs=1e-9)
    assert abs(drive.motor_torque) <= cfg.max_torque


def test_drive_impedance_seen_by_a_torsional_wave(cfg):
    # A string torque T sin(w t) moves the rotor by T / |Z_d(i w)|, Z_d(s) = J s + kp + ki / s:
    # the impedance that sets the reflection of the waves reaching the top; at the first
    # torsional mode of the paper case it is 33 times the drill pipe's.
    w = first_frequency(load_config())
    amp, speed = 3.0e3, 5.0
    drive = TopDrive(cfg, speed=speed)
    n = int(round(40.0 / DT))
    t = DT * np.arange(1, n + 1)
    dev = np.array([drive.step(DT, speed, amp * math.sin(w * x)) - speed for x in t - DT])
    steady = dev[t > 20.0]
    z_d = complex(cfg.kp, w * cfg.inertia - cfg.ki / w)
    assert 0.5 * (steady.max() - steady.min()) == pytest.approx(amp / abs(z_d), rel=5e-3)
    z = impedance(load_config())
    assert abs(z_d) / z == pytest.approx(33.3, abs=0.05)
    assert abs((z_d - z) / (z_d + z)) == pytest.approx(0.96, abs=0.005)


def spring_run(cfg, k, jl, sp, duration, dt, exact_at):
    """Drive -> spring k -> inertia jl, the drive fed the spring torque of the previous step (as
    the simulator's top torque will be); velocity Verlet for the load. Returns the largest
    speed errors against ``exact_at(t)`` every 0.5 s and the drive."""
    drive = TopDrive(cfg)
    theta_r = theta_l = w_l = 0.0
    acc = 0.0
    worst = 0.0
    per_check = int(round(0.5 / dt))
    for i in range(1, int(round(duration / dt)) + 1):
        spring = k * (theta_r - theta_l)
        w0 = drive.speed
        w_r = drive.step(dt, sp, spring)
        theta_r += 0.5 * dt * (w0 + w_r)
        theta_l += dt * w_l + 0.5 * dt**2 * acc
        new_acc = k * (theta_r - theta_l) / jl
        w_l += 0.5 * dt * (acc + new_acc)
        acc = new_acc
        if i % per_check == 0:
            exact = exact_at(i * dt)
            worst = max(worst, abs(w_r - exact[1]), abs(w_l - exact[4]))
    return worst, drive


def test_rotor_on_a_torsional_spring_matches_the_exact_linear_response(cfg):
    # A one-mode string (collar inertia on the pipe's stiffness) driven from rest to 5 rad/s:
    # x = (theta_r, w_r, I, theta_l, w_l), J w_r' = kp (sp - w_r) + I - k (theta_r - theta_l),
    # solved exactly by the matrix exponential. The lagged string torque makes the coupling
    # first order in dt: the error halves with the step and stays small at the sim's dt.
    J, kp, ki = cfg.inertia, cfg.kp, cfg.ki
    k, jl, sp = 1.0e3, 416.0, 5.0
    a = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [-k / J, -kp / J, 1.0 / J, k / J, 0.0],
            [0.0, -ki, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 1.0],
            [k / jl, 0.0, 0.0, -k / jl, 0.0],
        ]
    )
    aug = np.zeros((6, 6))
    aug[:5, :5], aug[:5, 5] = a, [0.0, kp * sp / J, ki * sp, 0.0, 0.0]
    x0 = np.append(np.zeros(5), 1.0)

    def exact_at(t):
        return (expm(aug * t) @ x0)[:5]

    coarse, drive = spring_run(cfg, k, jl, sp, 30.0, DT, exact_at)
    fine, _ = spring_run(cfg, k, jl, sp, 30.0, DT / 2, exact_at)
    assert coarse < 0.03 * sp
    assert fine == pytest.approx(coarse / 2, rel=0.15)
    assert abs(drive.speed - exact_at(30.0)[1]) < 0.03 * sp


@pytest.mark.parametrize(
    ('key', 'value'),
    [('model', 'hydraulic'), ('inertia', 0.0), ('kp', -1.0), ('ki', 0.0), ('max_torque', 0.0)],
)
def test_bad_top_drive_values_are_rejected(key, value):
    with pytest.raises(ConfigError, match=f'top_drive.{key}'):
        replace(load_config(), top_drive={key: value})
