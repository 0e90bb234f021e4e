"""ros.emitter.Emitter: jobs run one at a time on its own thread, in the order handed; hand waits
while ``depth`` jobs are not done, settle for the last; a job's exception reaches the stepping
thread."""

from __future__ import annotations

import threading

import pytest

from drillstring_ros.runtime.emitter import Emitter


def test_jobs_run_in_order_on_one_thread_and_settle_waits_for_the_last():
    emitter = Emitter('test_emitter')
    seen: list[tuple[int, str]] = []
    for k in range(50):
        emitter.hand(lambda k=k: seen.append((k, threading.current_thread().name)))
    emitter.settle()
    assert [k for k, _ in seen] == list(range(50))
    assert {name for _, name in seen} == {'test_emitter'}
    emitter.close()


@pytest.mark.parametrize('depth', [1, 2, 3])
def test_hand_waits_while_depth_jobs_are_not_done(depth):
    emitter = Emitter('test_emitter', depth=depth)
    started, release = threading.Event(), threading.Event()
    running: list[int] = []
    emitter.hand(lambda: (running.append(0), started.set(), release.wait()))
    started.wait()
    for k in range(1, depth):  # queued behind the running job: hand returns
        emitter.hand(lambda k=k: running.append(k))
    last = threading.Thread(target=lambda: emitter.hand(lambda: running.append(depth)))
    last.start()
    last.join(0.2)  # whatever the speed: it cannot return while depth jobs are not done
    assert last.is_alive() and running == [0]
    release.set()
    last.join()
    emitter.settle()
    assert running == list(range(depth + 1))
    emitter.close()


def test_an_error_of_a_job_is_raised_once_by_the_next_hand_or_settle():
    emitter = Emitter('test_emitter')
    emitter.hand(lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        emitter.settle()
    emitter.settle()  # raised once
    release = threading.Event()
    emitter.hand(lambda: (release.wait(), 1 / 0))
    emitter.hand(lambda: [][1])  # queued behind it (depth 2); its error comes second: dropped
    release.set()
    with pytest.raises(ZeroDivisionError):
        emitter.settle()
    emitter.close()
    single = Emitter('test_emitter', depth=1)
    single.hand(lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        single.hand(lambda: None)  # waits for the failed job, raises and hands nothing
    done: list[bool] = []
    single.hand(lambda: done.append(True))
    single.close()
    assert done == [True]


def test_close_without_a_job_and_the_cpu_time_of_the_jobs():
    Emitter('idle').close()  # never started a thread
    ticks = iter(range(0, 100, 3))
    emitter = Emitter('test_emitter', cpu_clock=lambda: float(next(ticks)))
    emitter.hand(lambda: None)
    emitter.hand(lambda: None)
    emitter.close()
    assert emitter.cpu == 6.0
