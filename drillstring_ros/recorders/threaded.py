"""A recorder on a thread of its own behind a bounded queue, off the stepping thread.

``write``, ``command`` and ``diagnostics`` queue the call and return; the writer thread makes
the calls in order. Nothing is dropped: when the queue is full the caller waits for room, so a
run as fast as possible slows down to the pace of its slowest recorder, and at real time a
writer that cannot keep up shows as ``waits`` (calls that found the queue full) and ``backlog``.
The queue holds at most ``capacity`` calls (0.5 s of the default 100 Hz stream), so a killed
process loses at most that besides what the recorder itself had not flushed.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable

from drillstring_ros.stream import DiagnosticValues, Header, RunInfo, Sample, Sink

CAPACITY = 50  # queued calls


class ThreadedSink:
    """``sink`` (a started-on-demand Sink) written by a thread of its own; same protocol."""

    def __init__(self, sink: Sink, capacity: int = CAPACITY) -> None:
        self.sink = sink
        self.waits = 0
        self._queue: queue.Queue[tuple[Callable, tuple] | None] = queue.Queue(capacity)
        self._thread: threading.Thread | None = None
        self._closed = False
        self._failure: str | None = None

    @property
    def error(self) -> str | None:
        return self.sink.error or self._failure

    @property
    def backlog(self) -> int:
        """Calls queued and not yet made."""
        return self._queue.qsize()

    def open(self) -> None:
        """Claim the recorder's output (see ``GuardedSink.open``); raises when refused."""
        self.sink.open()

    def start(self, info: RunInfo) -> None:
        """Start the recorder in the caller's thread (its failures raise as without the
        queue), then the writer thread. Idempotent."""
        if self._thread is not None or self._closed:
            return
        self.sink.start(info)
        name = f'{type(self.sink).__name__} writer'
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def write(self, sample: Sample, lateral: bool) -> None:
        self._put(self.sink.write, (sample, lateral))

    def command(
        self, stamp: float, speed: float, accepted: bool, header: Header | None = None
    ) -> None:
        self._put(self.sink.command, (stamp, speed, accepted, header))

    def wob_command(
        self, stamp: float, wob: float, accepted: bool, header: Header | None = None
    ) -> None:
        self._put(self.sink.wob_command, (stamp, wob, accepted, header))

    def metrics(self, stamp: float, values: dict[str, float]) -> None:
        self._put(self.sink.metrics, (stamp, values))

    def diagnostics(self, stamp: float, values: DiagnosticValues) -> None:
        self._put(self.sink.diagnostics, (stamp, values))

    def close(self) -> None:
        """Make every queued call, then close the recorder. Idempotent; never raises."""
        if self._closed:
            return
        self._closed = True
        if self._thread is not None:
            self._queue.put(None)
            self._thread.join()
        self.sink.close()

    def _put(self, method: Callable, args: tuple) -> None:
        if self._closed or self._thread is None:
            return
        if self._queue.full():
            self.waits += 1
        self._queue.put((method, args))

    def _run(self) -> None:
        while (item := self._queue.get()) is not None:
            method, args = item
            if self._failure is not None:
                continue  # keep draining: the callers never wait on a dead writer
            try:
                method(*args)
            except Exception as exc:  # a recorder that raises is a failed recording
                self._failure = f'{type(exc).__name__}: {exc}'


def lag_text(sink: Sink) -> str:
    """'' while a sink's writer keeps up, else how often its queue was full and how much is
    queued (text for the diagnostics)."""
    waits = getattr(sink, 'waits', 0)
    if not waits:
        return ''
    return f' (writer behind: queue full {waits} times, {sink.backlog} calls queued)'
