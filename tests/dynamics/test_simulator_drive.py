"""The top drive in the simulator: the kinematic drive gives the samples of the code before the
PI drive existed (values saved from that code), the PI drive's answer converges with dt, and
its samples report the motor torque and the measured (rotor) speed."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from drillstring_ros.config import load_config, replace
from drillstring_ros.dynamics.rig.top_drive import TopDrive
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.dynamics.step import state as slot

# (time s, bit speed rad/s, ROP m/s, WOB N, TOB N m, top speed rad/s, top torque N m, depth m)
# of the paper case at dt = 2 ms with the kinematic drive (setpoint 4 rad/s from t = 0.5 s),
# computed by the simulator before the PI drive and the WOB command were wired into the step
# loop (main at the stall merge), with a single-threaded BLAS.
KINEMATIC_REFERENCE = [
    [0.5, 1.2632617594739108, 0.0007406042184153297, 100509.97681309233, 2382.1942433444324,
     5.215, 954.4134349115193, 0.0007940704261543765],
    [1.0, 1.3371129448279395, 0.0007859548679504316, 99485.42236422462, 2551.430471968135,
     4.21500000000011, 3147.8883788511157, 0.0011107339395786738],
    [1.5, 1.9489278083980803, 0.0012848173065308855, 100196.73703027371, 4091.708380190024,
     4.0, 5025.665348947048, 0.0016728820517453503],
]  # fmt: skip
KINEMATIC_STEPS, KINEMATIC_ITERATIONS = 750, 834
CONTROL_PERIOD = 0.01  # s

KINEMATIC_RUN = """
import json
from drillstring_ros import load_config
from drillstring_ros.config import replace
from drillstring_ros.dynamics.simulator import Simulator
cfg = replace(load_config(), integrator={'dt': 0.002})
assert cfg.top_drive.model == 'kinematic'
sim = Simulator(cfg)
rows = []
for t, speed in ((0.5, None), (1.0, 4.0), (1.5, None)):
    s = sim.step(t, speed)
    rows.append([t, s.bit_speed, s.rop, s.wob, s.torque, s.top_speed, s.top_torque, s.depth])
print(json.dumps({'rows': rows, 'steps': sim.stats.steps, 'iterations': sim.stats.iterations}))
"""


def test_kinematic_drive_matches_the_saved_reference_to_blas_round_off():
    env = os.environ | {'OMP_NUM_THREADS': '1', 'OPENBLAS_NUM_THREADS': '1'}
    out = subprocess.run(
        [sys.executable, '-c', KINEMATIC_RUN], env=env, capture_output=True, text=True, check=True
    )
    got = json.loads(out.stdout)
    # Bit for bit with the OpenBLAS builds of requirements.txt that wrote the reference; other
    # builds sum in another order, and over the 750 steps Ubuntu 24.04's (make test-noble)
    # ends 1.3e-10 relative away (the top torque at 0.5 s; measured). 1e-9 still fails a
    # 1e-6 relative change of E, rho, a2 or the initial WOB (1.6e-6 to 3.2e-6 here) or of
    # the damping alpha (1e-8; measured).
    np.testing.assert_allclose(got['rows'], KINEMATIC_REFERENCE, rtol=1e-9, atol=0.0)
    assert (got['steps'], got['iterations']) == (KINEMATIC_STEPS, KINEMATIC_ITERATIONS)


def pi_run(dt: float, duration: float) -> np.ndarray:
    """Bit speed, top speed and motor torque of the paper case with the PI drive, every
    control period."""
    cfg = replace(load_config(), top_drive={'model': 'pi'}, integrator={'dt': dt})
    sim = Simulator(cfg)
    out = []
    for i in range(1, int(round(duration / CONTROL_PERIOD)) + 1):
        s = sim.step(i * CONTROL_PERIOD, lateral=False)
        out.append((s.bit_speed, s.top_speed, s.top_torque))
    return np.array(out)


def test_pi_drive_and_string_converge_with_dt():
    duration = 6.0
    runs = {dt: pi_run(dt, duration) for dt in (0.002, 0.001, 0.0005)}
    ref = runs[0.0005]
    err = {dt: np.abs(runs[dt] - ref).max(axis=0) for dt in (0.002, 0.001)}
    scale = np.abs(ref).max(axis=0)
    # At the default dt: within 0.2 % of the largest bit speed, top speed and motor torque.
    assert np.all(err[0.002] < 2e-3 * scale)
    # Halving dt divides the error by 2 at least (first order from the lagged string torque,
    # the error against a run at dt / 4 counted).
    assert np.all(err[0.002] > 2.0 * err[0.001])


def test_pi_samples_report_motor_torque_and_rotor_speed():
    cfg = replace(load_config(), top_drive={'model': 'pi'})
    sim = Simulator(cfg)
    s0 = sim.sample(lateral=False)
    # The drive starts in equilibrium: the integral carries the initial string torque.
    rotor = TopDrive(cfg.top_drive, speed=s0.top_speed, string_torque=s0.top_torque)
    string_torque = s0.top_torque
    for k in range(1, 6):
        s = sim.step(k * cfg.integrator.dt, lateral=False)
        # The same rotor fed the string torque the simulator fed it (the lagged multiplier
        # mean) gives the sampled speed and torque.
        assert s.top_speed == rotor.step(cfg.integrator.dt, s0.top_setpoint, string_torque)
        assert s.top_torque == rotor.motor_torque
        string_torque = float(sim.state.slots[slot.TOP_TORQUE])
    assert abs(s.top_speed - s0.top_setpoint) < 0.05


def test_pi_drive_holds_the_mean_speed_at_the_setpoint():
    cfg = replace(load_config(), top_drive={'model': 'pi'})
    sim = Simulator(cfg)
    speeds = []
    for i in range(1, 2001):
        speeds.append(sim.step(i * CONTROL_PERIOD, lateral=False).top_speed)
    tail = np.array(speeds[500:])
    assert tail.mean() == pytest.approx(cfg.operation.top_speed, rel=2e-3)
