"""The SoftTorque law closing the loop on the simulator through the Python API."""

from __future__ import annotations

import numpy as np
import pytest

from drillstring_ros.config import load_config
from drillstring_ros.controllers.softtorque import SoftTorque
from drillstring_ros.dynamics.evolve import evolve
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.studies.controls import run_with_law, stick_slip_figures

RATE = 100.0  # Hz


@pytest.fixture(scope='module')
def cfg():
    return load_config()


def test_plain_loop_is_the_time_loop_of_every_consumer(cfg):
    loop = run_with_law(cfg, 2.0, RATE, None)
    reference = [s for s, _ in evolve(Simulator(cfg), RATE, until=2.0)][1:]
    assert [s.time for s in loop] == [s.time for s in reference]
    np.testing.assert_array_equal([s.bit_speed for s in loop], [s.bit_speed for s in reference])


def test_softtorque_removes_the_paper_case_stick_slip(cfg):
    duration, transient = 30.0, 20.0
    plain = stick_slip_figures(cfg, run_with_law(cfg, duration, RATE, None), RATE, transient)
    law = SoftTorque.from_config(cfg)
    soft = stick_slip_figures(cfg, run_with_law(cfg, duration, RATE, law), RATE, transient)
    assert plain['severity'] > 0.5  # the paper case sticks and slips: 2.1 .. 8.4 rad/s
    assert plain['bit_min'] < 2.5 and plain['bit_max'] > 8.0
    assert soft['severity'] < 0.1 * plain['severity']
    assert 5.0 < soft['bit_min'] and soft['bit_max'] < 5.5
    assert soft['mean_rop'] > plain['mean_rop']
