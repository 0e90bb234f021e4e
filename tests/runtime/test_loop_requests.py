"""Requests of other threads to the stepping loop under the fake wall clock: bounded steps at
ordinary priority, resets of time, steps ended by a reset or a cancel, lock-step."""

from __future__ import annotations

import numpy as np
import pytest
from test_stepping_loop import CONFIG, PERIOD, Run, stamps, walls

from drillstring_ros.config import replace
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.runtime.lockstep import COMMAND_TOPICS
from drillstring_ros.runtime.service_requests import MAX_STEP_PERIODS, ResetRequest

SPEED = COMMAND_TOPICS[0]


def test_a_step_beyond_the_bound_is_refused_and_steps_run_at_ordinary_priority():
    run = Run(duration=0.5, start_paused=True, thread_priority=40)
    answers = []
    run.time.at(1.0, lambda: answers.append(run.loop.step(MAX_STEP_PERIODS + 1)))
    run.time.at(2.0, lambda: answers.append(run.loop.step(20)))
    run.time.at(3.0, lambda: run.loop.pause(False))
    run.run()
    too_many, twenty = answers
    assert not too_many.ok and f'at most {MAX_STEP_PERIODS} per request' in too_many.message
    assert twenty.ok and twenty.message == 'stepped to t = 0.200 s'
    # ordinary scheduling while stepping flat out, SCHED_FIFO once paced after the resume
    assert run.priorities == [(0.0, 0), (0.2, 40)]


def test_a_reset_of_time_restarts_node_time_at_zero_and_keeps_the_state():
    run = Run(real_time_factor=1.0)
    answers = []
    run.time.at(0.5, lambda: answers.append(run.loop.request_reset(ResetRequest(False, True))))
    run.time.at(0.8, run.loop.stop.set)
    run.run()
    (reset,) = answers
    assert reset.ok and reset.message.endswith('the state kept, time 0')
    t = stamps(run)
    k = int(np.argmax(np.diff(t) < 0)) + 1  # the first sample after the reset
    assert t[k] == 0.0 and t[k - 1] == pytest.approx(0.5, abs=2 * PERIOD)
    np.testing.assert_allclose(t[k:], PERIOD * np.arange(len(t) - k), atol=1e-12)
    before, after = run.published[k - 1][2], run.published[k][2]
    assert after.bit_speed == before.bit_speed and after.depth == before.depth
    w = walls(run)
    assert w[k + 1] - w[k] == pytest.approx(PERIOD, abs=1e-9)  # paced from the new origin


def test_a_reset_or_a_cancel_ends_a_running_step():
    run = Run(duration=0.5, start_paused=True)
    steps = [run.loop.step(MAX_STEP_PERIODS)]
    run.time.at(1.0, lambda: run.loop.request_reset())
    run.time.at(2.0, lambda: steps.append(run.loop.step(MAX_STEP_PERIODS)))
    run.time.at(3.0, lambda: run.loop.cancel_step(steps[1]))
    run.time.at(4.0, lambda: run.loop.pause(False))

    # every period takes 0.5 s of wall time, in which the other threads' calls come
    run.loop._intake = lambda: run.time.wait(0.5)
    run.run()
    ended, cancelled = steps
    assert not ended.ok and ended.message.startswith('ended by a reset')
    assert not cancelled.ok and cancelled.message.startswith('cancelled at t =')
    assert ended.periods > 0 and cancelled.periods > 0


def test_lockstep_computes_a_period_once_the_last_state_is_answered_or_the_timeout_passed():
    answered = []
    run = Run(
        real_time_factor=0.0,
        duration=0.05,
        lockstep=True,
        lockstep_topics=SPEED,
        lockstep_timeout=0.5,
    )

    def answer() -> None:  # a controller that answers each state but that of t = 0.02 s
        if run.published:
            t = run.published[-1][0]
            if round(t, 6) != 0.02:
                run.loop.lockstep.delivered(SPEED, t)
                answered.append(round(t, 6))

    run.loop._intake = answer
    run.run()
    lock = run.loop.lockstep
    assert (lock.periods, lock.timeouts) == (4, 1)
    np.testing.assert_allclose(stamps(run), PERIOD * np.arange(6), atol=1e-12)
    w = walls(run)
    assert w[3] - w[2] == pytest.approx(0.5, abs=1e-3)  # the timeout, then on
    assert w[2] - w[1] < 1e-3 and w[5] - w[4] < 1e-3


@pytest.mark.parametrize('germ', ['next', 'same'])
def test_a_reset_of_the_state_draws_the_germ_as_reset_germ_says(germ):
    sim = Simulator(replace(CONFIG, uncertainty={'delta': 0.1}))
    run = Run(sim, real_time_factor=1.0, reset_germ=germ, delta=0.1)
    at_reset = []

    def reset() -> None:
        at_reset.append(len(run.published))  # the next sample is the reset state
        run.loop.request_reset()

    run.time.at(0.2, reset)
    run.time.at(0.5, run.loop.stop.set)
    run.run()
    assert run.loop.sim.realization == (0 if germ == 'same' else 1)
    (k,) = at_reset
    first = [p[2].bit_speed for p in run.published[:20]]
    again = [p[2].bit_speed for p in run.published[k : k + 20]]
    assert (again == first) == (germ == 'same')  # the same run again, bit for bit
