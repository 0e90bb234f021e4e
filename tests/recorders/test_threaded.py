"""The threaded recorder: every call made in order on the writer thread, none dropped, a full
queue holds the caller back and shows in the lag text."""

from __future__ import annotations

import threading

import synthetic as syn

from drillstring_ros.recorders.threaded import ThreadedSink, lag_text
from drillstring_ros.stream import (
    BlockCommand,
    Command,
    Diagnostics,
    Metrics,
    Published,
    WobCommand,
    play,
)


class Recording:
    """A sink that keeps what it is given, and the thread that gave it; ``gate`` holds writes."""

    def __init__(self) -> None:
        self.error = None
        self.calls: list[tuple] = []
        self.threads: set[str] = set()
        self.gate = threading.Event()
        self.gate.set()
        self.entered = threading.Event()

    def open(self) -> None:
        self.calls.append(('open',))

    def start(self, info) -> None:
        self.calls.append(('start',))

    def write(self, sample, lateral) -> None:
        self.entered.set()
        self.gate.wait()
        self.threads.add(threading.current_thread().name)
        self.calls.append(('write', sample.time, lateral))

    def command(self, stamp, speed, accepted, header=None) -> None:
        self.calls.append(('command', stamp, speed, accepted))

    def wob_command(self, stamp, wob, accepted, header=None) -> None:
        self.calls.append(('wob_command', stamp, wob, accepted))

    def block_command(self, stamp, velocity, accepted, header=None) -> None:
        self.calls.append(('block_command', stamp, velocity, accepted))

    def metrics(self, stamp, values) -> None:
        self.calls.append(('metrics', stamp, values['severity']))

    def diagnostics(self, stamp, values) -> None:
        self.calls.append(('diagnostics', stamp, values['real_time_factor']))

    def close(self) -> None:
        self.calls.append(('close',))


def expected_calls(events) -> list[tuple]:
    calls = []
    for e in events:
        if isinstance(e, Published):
            calls.append(('write', e.sample.time, e.lateral))
        elif isinstance(e, Command):
            calls.append(('command', e.stamp, e.speed, e.accepted))
        elif isinstance(e, WobCommand):
            calls.append(('wob_command', e.stamp, e.wob, e.accepted))
        elif isinstance(e, BlockCommand):
            calls.append(('block_command', e.stamp, e.velocity, e.accepted))
        elif isinstance(e, Metrics):
            calls.append(('metrics', e.stamp, e.values['severity']))
        else:
            assert isinstance(e, Diagnostics)
            calls.append(('diagnostics', e.stamp, e.values['real_time_factor']))
    return calls


def test_every_call_is_made_in_order_on_the_writer_thread():
    info = syn.run_info()
    events = list(syn.stream(info, 5.0))
    inner = Recording()
    sink = ThreadedSink(inner, capacity=3)
    sink.write(syn.sample_at(0.0, info, syn.TOP_SPEED), False)  # before start: skipped
    sink.open()
    sink.start(info)
    sink.start(info)
    assert play([sink], events) == 500
    sink.close()
    sink.close()
    sink.write(syn.sample_at(9.0, info, syn.TOP_SPEED), False)  # after close: skipped
    assert inner.calls == [('open',), ('start',), *expected_calls(events), ('close',)]
    assert inner.threads == {'Recording writer'}
    assert sink.backlog == 0 and sink.error is None


class Grouping(Recording):
    """A recorder that takes consecutive samples in one call."""

    def __init__(self) -> None:
        super().__init__()
        self.groups: list[int] = []

    def write_many(self, items) -> None:
        self.groups.append(len(items))
        for sample, lateral in items:
            self.write(sample, lateral)


def test_consecutive_writes_reach_a_recorder_with_write_many_together():
    """Fed by write_many (play) or write, in batches of 32 calls: the writer thread hands each
    run of consecutive writes to write_many, in order, nothing lost."""
    info = syn.run_info()
    events = list(syn.stream(info, 5.0))
    inner = Grouping()
    sink = ThreadedSink(inner, batch=32, interval=3600.0)
    sink.start(info)
    assert play([sink], events) == 500
    for k in range(1, 40):
        sink.write(syn.sample_at(5.0 + 0.01 * k, info, syn.TOP_SPEED), False)
    sink.close()
    writes = [('write', 5.0 + 0.01 * k, False) for k in range(1, 40)]
    assert inner.calls == [('start',), *expected_calls(events), *writes, ('close',)]
    assert sum(inner.groups) == 539 and max(inner.groups) == 32 and len(inner.groups) < 60


def test_a_full_queue_holds_the_caller_back_and_loses_nothing():
    info = syn.run_info()
    samples = [syn.sample_at(0.01 * k, info, syn.TOP_SPEED) for k in range(1, 8)]
    inner = Recording()
    inner.gate.clear()
    sink = ThreadedSink(inner, capacity=2, batch=1)
    sink.start(info)
    sink.write(samples[0], False)
    inner.entered.wait()  # the writer holds samples[0]; the queue is empty
    for sample in samples[1:3]:
        sink.write(sample, False)
    assert sink.backlog == 2 and sink.waits == 0 and lag_text(sink) == ''
    caller = threading.Thread(target=lambda: [sink.write(s, False) for s in samples[3:]])
    caller.start()
    while not sink.waits:  # the caller found the queue full
        caller.join(0.01)
    assert caller.is_alive()
    assert 'queue full' in lag_text(sink)
    inner.gate.set()
    caller.join()
    sink.close()
    assert [c[1] for c in inner.calls if c[0] == 'write'] == [s.time for s in samples]


def test_calls_go_over_in_batches_of_a_size_or_an_age():
    info = syn.run_info()
    samples = [syn.sample_at(0.01 * k, info, syn.TOP_SPEED) for k in range(1, 9)]
    inner = Recording()
    sink = ThreadedSink(inner, batch=4, interval=3600.0)
    sink.start(info)
    for sample in samples[:3]:
        sink.write(sample, False)
    assert sink.backlog == 0 and not inner.entered.is_set()  # still with the caller
    inner.gate.clear()
    sink.write(samples[3], False)
    inner.entered.wait()  # a full batch went over
    sink.interval = 0.0  # from now on every call is old enough to go at once
    sink.write(samples[4], False)
    assert sink.backlog == 1
    inner.gate.set()
    for sample in samples[5:]:
        sink.write(sample, False)
    sink.close()
    assert [c[1] for c in inner.calls if c[0] == 'write'] == [s.time for s in samples]


class Broken(Recording):
    """A recorder with a bug: every write raises."""

    def write(self, sample, lateral) -> None:
        raise RuntimeError('broken recorder')


def test_a_recorder_that_raises_is_a_failed_recording_and_never_blocks_the_caller():
    info = syn.run_info()
    sink = ThreadedSink(Broken(), capacity=2)
    sink.start(info)
    events = list(syn.stream(info, 1.0))  # far more calls than the queue holds
    play([sink], events)
    sink.close()
    assert sink.error == 'RuntimeError: broken recorder'
