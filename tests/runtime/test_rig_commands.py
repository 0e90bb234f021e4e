"""The drawworks' commands in the stepping loop: under hook_load (the real loop, the paper's
case) a block command is refused, counted, recorded and warned about once; under block (a fake
of the Simulator's block API, as the contract gives it) each goes to set_block_velocity in
order, a ValueError refuses it with its reason, and every WOB setpoint is refused with one line
saying to command the block or run the autodriller."""

from __future__ import annotations

import logging
import math
import threading
import types

from test_stepping_loop import Run

from drillstring_ros.runtime import testbed as bed
from drillstring_ros.runtime.accounting import Throttle
from drillstring_ros.runtime.rig_commands import (
    BLOCK_UNDER_HOOK_LOAD,
    WOB_UNDER_BLOCK,
    BlockIntake,
    hoisting_model,
)
from drillstring_ros.stream import BlockCommand, WobCommand


def test_under_hook_load_block_commands_are_refused_counted_and_warned_once(caplog):
    run = Run(duration=1.0)
    assert hoisting_model(run.loop.config) == 'hook_load'
    recorded = []
    run.loop.record = recorded.append

    def commands() -> None:
        for velocity in (0.01, -0.02, math.nan):
            run.loop.testbed.block.command(velocity)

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
    assert BLOCK_UNDER_HOOK_LOAD in warnings[0] and '\n' not in warnings[0]


class FakeBlockSim:
    """The Simulator's block API of the contract: refuses non-finite or too fast velocities."""

    max_block_speed = 0.5

    def __init__(self) -> None:
        self.velocities: list[float] = []
        self.wobs: list[float] = []

    def set_block_velocity(self, velocity: float) -> None:
        if not math.isfinite(velocity):
            raise ValueError(f'block velocity {velocity!r} m/s is not finite')
        if abs(velocity) > self.max_block_speed:
            raise ValueError(f'block velocity {velocity!r} m/s beyond {self.max_block_speed}')
        self.velocities.append(velocity)

    def set_wob_setpoint(self, wob: float) -> None:
        self.wobs.append(wob)


def fake_loop(model: str):
    clock = [0.0]
    recorded = []
    loop = types.SimpleNamespace(
        config=types.SimpleNamespace(hoisting=types.SimpleNamespace(model=model)),
        sim=FakeBlockSim(),
        _lock=threading.Lock(),
        _stats=types.SimpleNamespace(
            node_time=2.5, wob_accepted=0, wob_rejected=0, block_accepted=0, block_rejected=0
        ),
        record=recorded.append,
        throttle=Throttle(lambda: clock[0]),
        log=logging.getLogger('test_rig_commands'),
    )
    return loop, recorded


def test_under_block_commands_go_to_the_simulator_in_order(caplog):
    loop, recorded = fake_loop('block')
    intake = BlockIntake(loop)
    for velocity in (0.1, 2.0, -0.2, math.inf, 0.0):
        intake.command(velocity)
    assert loop.sim.velocities == []  # applied before the next period only
    with caplog.at_level(logging.WARNING, logger='test_rig_commands'):
        intake.before_period()
    assert loop.sim.velocities == [0.1, -0.2, 0.0]
    assert (loop._stats.block_accepted, loop._stats.block_rejected) == (3, 2)
    assert [(e.stamp, e.velocity, e.accepted) for e in recorded] == [
        (2.5, 0.1, True),
        (2.5, 2.0, False),
        (2.5, -0.2, True),
        (2.5, math.inf, False),
        (2.5, 0.0, True),
    ]
    (warning,) = [r.getMessage() for r in caplog.records]
    assert 'beyond 0.5' in warning and '1 rejected so far' in warning


def test_under_block_wob_setpoints_are_refused_with_one_line(caplog):
    loop, recorded = fake_loop('block')
    testbed = bed.Testbed(loop)
    testbed.wob_command(120e3)
    testbed.wob_command(80e3)
    with caplog.at_level(logging.WARNING, logger='test_rig_commands'):
        testbed.before_period()
    assert loop.sim.wobs == []
    assert (loop._stats.wob_accepted, loop._stats.wob_rejected) == (0, 2)
    assert [e.accepted for e in recorded if isinstance(e, WobCommand)] == [False, False]
    (warning,) = [r.getMessage() for r in caplog.records]
    assert WOB_UNDER_BLOCK in warning and 'autodriller' in warning


def test_under_hook_load_wob_setpoints_still_go_to_the_simulator():
    loop, _ = fake_loop('hook_load')
    testbed = bed.Testbed(loop)
    testbed.wob_command(120e3)
    testbed.before_period()
    assert loop.sim.wobs == [120e3]
