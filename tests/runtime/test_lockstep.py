"""The lock-step wait without ROS: answers by stamp, timeouts counted, interruptions."""

from __future__ import annotations

import pytest

from drillstring_ros.runtime.lockstep import COMMAND_TOPICS, Lockstep, topic_list

SPEED, WOB = COMMAND_TOPICS


class FakeClock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now

    def sleep(self, dt: float) -> None:
        self.now += dt


def test_topic_list_takes_the_command_topics_and_refuses_others() -> None:
    assert topic_list(' top_drive/speed_cmd, /drawworks/wob_cmd ,') == (SPEED, WOB)
    assert topic_list('top_drive/speed_cmd,top_drive/speed_cmd') == (SPEED,)
    with pytest.raises(ValueError, match="lockstep_topics: 'bit/state' is not a command topic"):
        topic_list('bit/state')
    with pytest.raises(ValueError, match='name at least one'):
        topic_list(' , ')


def test_a_period_waits_for_every_topic_stamped_at_least_the_state() -> None:
    clock = FakeClock()
    lock = Lockstep((SPEED, WOB), 1.0, clock)
    lock.expect(0.01)
    arrivals = [(SPEED, 0.01), (WOB, 0.0), (WOB, 0.01)]  # one per poll; WOB first answers late

    def poll() -> None:
        if arrivals:
            lock.delivered(*arrivals.pop(0))

    assert lock.hold(poll, clock.sleep, lambda: False) is True
    assert not arrivals and (lock.periods, lock.timeouts) == (1, 0)
    assert lock.missing() == []
    lock.expect(0.02)  # the next state: both answers are missing again
    assert lock.missing() == [SPEED, WOB]


def test_a_stamp_a_nanosecond_short_of_the_state_counts_a_later_one_too() -> None:
    lock = Lockstep((SPEED,), 1.0, FakeClock())
    lock.expect(0.03)
    lock.delivered(SPEED, 0.03 - 1e-9)  # stamps are whole nanoseconds
    assert lock.missing() == []
    lock.expect(0.04)
    lock.delivered(SPEED, 0.05)
    lock.delivered(SPEED, 0.01)  # an older stamp does not take the newest back
    assert lock.missing() == []


def test_no_answer_within_the_timeout_goes_on_and_is_counted() -> None:
    clock = FakeClock()
    lock = Lockstep((SPEED,), 0.5, clock)
    lock.expect(0.01)
    assert lock.hold(lambda: None, clock.sleep, lambda: False) is False
    assert clock.now == pytest.approx(0.5, abs=1e-3) and lock.timeouts == 1
    status = lock.status()
    assert status.level == 1 and status.values['timeouts'] == '1'


def test_an_interruption_ends_the_wait_uncounted() -> None:
    clock = FakeClock()
    lock = Lockstep((SPEED,), 10.0, clock)
    lock.expect(0.01)
    asked = iter([False, False, True])
    assert lock.hold(lambda: None, clock.sleep, lambda: next(asked)) is None
    assert (lock.periods, lock.timeouts) == (0, 0)


def test_a_reset_of_time_forgets_the_stamps_before_it() -> None:
    lock = Lockstep((SPEED,), 1.0, FakeClock())
    lock.expect(5.0)
    lock.delivered(SPEED, 5.0)
    lock.restart()
    lock.expect(0.0)
    assert lock.missing() == [SPEED]
    lock.delivered(SPEED, 0.0)
    assert lock.missing() == []
