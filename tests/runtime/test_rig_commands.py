"""The drawworks' commands in the stepping loop's intake: under hook_load (the real loop, the
paper's case) a block command is refused, counted, recorded and warned about once; under block
(a real Simulator with the travelling block) each goes to set_block_velocity in order, one
beyond the limits is refused with its reason, and every WOB setpoint is refused with one line
saying to command the block or run the autodriller."""

from __future__ import annotations

import logging
import math

import pytest
from test_stepping_loop import Run

from drillstring_ros.config import load_config
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.dynamics.step import state as slot
from drillstring_ros.runtime.accounting import Throttle
from drillstring_ros.runtime.setpoints import SetpointIntake
from drillstring_ros.stream import BlockCommand, WobCommand

LOG = 'test_rig_commands'


def test_under_hook_load_block_commands_are_refused_counted_and_warned_once(caplog):
    run = Run(duration=1.0)
    recorded = []
    run.loop.record = recorded.append
    run.loop.setpoints.record = recorded.append

    def commands() -> None:
        for velocity in (0.01, -0.02, math.nan):
            run.loop.setpoints.block_command(velocity)

    run.time.at(0.5, commands)
    with caplog.at_level(logging.WARNING, logger=run.log.name):
        run.run()
    stats = run.loop.snapshot().stats
    assert (stats.block_accepted, stats.block_rejected) == (0, 3)
    blocks = [e for e in recorded if isinstance(e, BlockCommand)]
    assert [e.accepted for e in blocks] == [False] * 3
    assert blocks[0].velocity == 0.01 and math.isnan(blocks[2].velocity)
    warnings = [r.getMessage() for r in caplog.records if 'block_cmd' in r.getMessage()]
    assert len(warnings) == 1  # throttled
    assert 'hoisting.model block' in warnings[0] and '\n' not in warnings[0]


@pytest.fixture(scope='module')
def block_sim() -> Simulator:
    return Simulator(load_config(overrides={'hoisting': {'model': 'block'}}))


def intake(recorded: list) -> SetpointIntake:
    clock = [0.0]
    return SetpointIntake(
        lambda: 2.5, recorded.append, logging.getLogger(LOG), Throttle(lambda: clock[0])
    )


def test_under_block_commands_go_to_the_simulator_in_order(block_sim, caplog):
    recorded = []
    setpoints = intake(recorded)
    top = block_sim.hoisting.max_block_speed
    velocities = (0.5 * top, 2.0 * top, -0.25 * top, math.inf, 0.0)
    for velocity in velocities:
        setpoints.block_command(velocity)
    with caplog.at_level(logging.WARNING, logger=LOG):
        setpoints.take(block_sim)
    assert block_sim.state.slots[slot.BLOCK_SETPOINT] == 0.0  # the last accepted
    counts = setpoints.counts()
    assert (counts['block_accepted'], counts['block_rejected']) == (3, 2)
    assert [(e.stamp, e.velocity, e.accepted) for e in recorded] == [
        (2.5, v, ok) for v, ok in zip(velocities, (True, False, True, False, True), strict=True)
    ]
    (warning,) = [r.getMessage() for r in caplog.records]
    assert 'max_block_speed' in warning and '1 rejected so far' in warning


def test_under_block_wob_setpoints_are_refused_with_one_line(block_sim, caplog):
    recorded = []
    setpoints = intake(recorded)
    before = block_sim.wob_setpoint
    setpoints.wob_command(120e3)
    setpoints.wob_command(80e3)
    with caplog.at_level(logging.WARNING, logger=LOG):
        setpoints.take(block_sim)
    assert block_sim.wob_setpoint == before
    counts = setpoints.counts()
    assert (counts['wob_accepted'], counts['wob_rejected']) == (0, 2)
    assert [e.accepted for e in recorded if isinstance(e, WobCommand)] == [False, False]
    (warning,) = [r.getMessage() for r in caplog.records]
    assert 'block_cmd' in warning and 'autodriller' in warning and '\n' not in warning
