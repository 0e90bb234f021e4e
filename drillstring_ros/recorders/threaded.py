"""A recorder on a thread of its own behind a bounded queue, off the stepping thread.

``write`` (``write_many``: one call per sample), ``command`` and ``diagnostics`` add the call
to a batch and return; a batch goes to the queue when it holds ``batch`` calls or its first
call is ``interval`` s (wall) old, and the writer thread makes the calls in order (consecutive
writes in one ``write_many`` of a recorder that has it). Handing over batches wakes the writer
once per batch rather than per call, and the recorder's code runs many calls in a row. Nothing
is dropped: when the queue is full the caller waits for room, so a run as fast as possible
slows down to the pace of its slowest recorder, and at real time a writer that cannot keep up
shows as ``waits`` (batches that found the queue full) and ``backlog``. At real time (100 Hz)
a batch holds 0.05 s of the stream and the queue ``capacity`` batches, so a killed process
loses at most about 0.45 s besides what the recorder itself had not flushed."""

from __future__ import annotations

import itertools
import operator
import queue
import threading
import time
from collections.abc import Callable

from drillstring_ros.stream import (
    DiagnosticValues,
    Header,
    RunInfo,
    Sample,
    Sink,
    write_samples,
)

CAPACITY = 8  # queued batches
BATCH = 32  # calls per batch at most
INTERVAL = 0.05  # s of wall time the first call of a batch waits at most for its hand-over


class ThreadedSink:
    """``sink`` (a started-on-demand Sink) written by a thread of its own; same protocol."""

    def __init__(
        self, sink: Sink, capacity: int = CAPACITY, batch: int = BATCH, interval: float = INTERVAL
    ) -> None:
        self.sink = sink
        self.waits = 0
        self.batch = batch
        self.interval = interval
        self._queue: queue.Queue[list[tuple[Callable, tuple]] | None] = queue.Queue(capacity)
        self._batch: list[tuple[Callable, tuple]] = []
        self._since = 0.0  # wall time of the batch's first call, s
        self._thread: threading.Thread | None = None
        self._closed = False
        self._failure: str | None = None

    @property
    def error(self) -> str | None:
        return self.sink.error or self._failure

    @property
    def backlog(self) -> int:
        """Batches queued and not yet written."""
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

    def write_many(self, items: list[tuple[Sample, bool]]) -> None:
        """As ``write`` for each (sample, lateral) in order, batched as many calls."""
        write = self.sink.write
        self._add([(write, item) for item in items])

    def command(
        self, stamp: float, speed: float, accepted: bool, header: Header | None = None
    ) -> None:
        self._put(self.sink.command, (stamp, speed, accepted, header))

    def wob_command(
        self, stamp: float, wob: float, accepted: bool, header: Header | None = None
    ) -> None:
        self._put(self.sink.wob_command, (stamp, wob, accepted, header))

    def block_command(
        self, stamp: float, velocity: float, accepted: bool, header: Header | None = None
    ) -> None:
        self._put(self.sink.block_command, (stamp, velocity, accepted, header))

    def metrics(self, stamp: float, values: dict[str, float]) -> None:
        self._put(self.sink.metrics, (stamp, values))

    def diagnostics(self, stamp: float, values: DiagnosticValues) -> None:
        self._put(self.sink.diagnostics, (stamp, values))

    def forecast(self, stamp: float, message: dict) -> None:
        self._put(self.sink.forecast, (stamp, message))

    def close(self) -> None:
        """Make every queued call, then close the recorder. Idempotent; never raises."""
        if self._closed:
            return
        if self._thread is not None:
            self._hand_over()
        self._closed = True
        if self._thread is not None:
            self._queue.put(None)
            self._thread.join()
        self.sink.close()

    def _put(self, method: Callable, args: tuple) -> None:
        self._add([(method, args)])

    def _add(self, calls: list[tuple[Callable, tuple]]) -> None:
        """Calls to the batch in progress, which goes over each time it holds ``batch`` calls
        or its first call is ``interval`` s old."""
        if self._closed or self._thread is None:
            return
        start = 0
        while start < len(calls):
            now = time.monotonic()
            if not self._batch:
                self._since = now
            room = self.batch - len(self._batch)
            self._batch += calls[start : start + room]
            start += room
            if len(self._batch) >= self.batch or now - self._since >= self.interval:
                self._hand_over()

    def _hand_over(self) -> None:
        """The batch in progress to the queue (waits while the queue is full)."""
        if not self._batch:
            return
        if self._queue.full():
            self.waits += 1
        batch, self._batch = self._batch, []
        self._queue.put(batch)

    def _run(self) -> None:
        while (batch := self._queue.get()) is not None:
            if self._failure is not None:
                continue  # keep draining: the callers never wait on a dead writer
            try:
                self._make(batch)
            except Exception as exc:  # a recorder that raises is a failed recording
                self._failure = f'{type(exc).__name__}: {exc}'

    def _make(self, batch: list[tuple[Callable, tuple]]) -> None:
        """The calls of a batch in order, consecutive writes as one ``write_samples``."""
        write = self.sink.write
        for method, calls in itertools.groupby(batch, key=operator.itemgetter(0)):
            if method == write:
                write_samples(self.sink, [args for _, args in calls])
            else:
                for _, args in calls:
                    method(*args)


def lag_text(sink: Sink) -> str:
    """'' while a sink's writer keeps up, else how often its queue was full and how much is
    queued (text for the diagnostics)."""
    waits = getattr(sink, 'waits', 0)
    if not waits:
        return ''
    return f' (writer behind: queue full {waits} times, {sink.backlog} batches queued)'
