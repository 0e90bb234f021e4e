"""ros.emitter.Emitter: jobs run one at a time on its own thread, in the order handed; hand waits
for the job before, settle for the last; a job's exception reaches the stepping thread."""

from __future__ import annotations

import threading

import pytest

from drillstring_ros.ros.emitter import Emitter


def test_jobs_run_in_order_on_one_thread_and_settle_waits_for_the_last():
    emitter = Emitter('test_emitter')
    seen: list[tuple[int, str]] = []
    for k in range(50):
        emitter.hand(lambda k=k: seen.append((k, threading.current_thread().name)))
    emitter.settle()
    assert [k for k, _ in seen] == list(range(50))
    assert {name for _, name in seen} == {'test_emitter'}
    emitter.close()


def test_hand_waits_for_the_job_before():
    emitter = Emitter('test_emitter')
    started, release = threading.Event(), threading.Event()
    running: list[int] = []
    emitter.hand(lambda: (running.append(1), started.set(), release.wait()))
    started.wait()
    second = threading.Thread(target=lambda: emitter.hand(lambda: running.append(2)))
    second.start()
    second.join(0.2)  # whatever the speed: it cannot return while the first job runs
    assert second.is_alive() and running == [1]
    release.set()
    second.join()
    emitter.settle()
    assert running == [1, 2]
    emitter.close()


def test_an_error_of_a_job_is_raised_once_by_the_next_hand_or_settle():
    emitter = Emitter('test_emitter')
    emitter.hand(lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        emitter.settle()
    emitter.settle()  # raised once
    emitter.hand(lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        emitter.hand(lambda: None)
    done: list[bool] = []
    emitter.hand(lambda: done.append(True))
    emitter.close()
    assert done == [True]


def test_close_without_a_job_and_the_cpu_time_of_the_jobs():
    Emitter('idle').close()  # never started a thread
    ticks = iter(range(0, 100, 3))
    emitter = Emitter('test_emitter', cpu_clock=lambda: float(next(ticks)))
    emitter.hand(lambda: None)
    emitter.hand(lambda: None)
    emitter.close()
    assert emitter.cpu == 6.0
