"""The thread that publishes and records a free-running node's samples while the stepping
thread computes the next ones: the model's compiled call releases the GIL, so on two cores the
two overlap instead of taking turns."""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable

DEPTH = 2  # jobs handed and not done at most: one running, one waiting (bursts of the recorders)


class Emitter:
    """Runs the jobs handed to it one at a time on a thread of its own, in order. ``hand``
    first waits while ``depth`` jobs are handed and not done (a publisher slower than the
    model slows the model and drops nothing), ``settle`` waits for the last; the first
    exception of a job is raised by the next ``hand`` or ``settle``. ``cpu`` is the thread's
    CPU time spent in jobs (s)."""

    def __init__(
        self, name: str, depth: int = DEPTH, cpu_clock: Callable[[], float] = time.thread_time
    ) -> None:
        self.name = name
        self.depth = depth
        self.cpu = 0.0
        self._cpu_clock = cpu_clock
        self._changed = threading.Condition()
        self._jobs: collections.deque[Callable[[], None]] = collections.deque()
        self._running = False
        self._error: BaseException | None = None
        self._closed = False
        self._thread: threading.Thread | None = None

    def hand(self, job: Callable[[], None]) -> None:
        """Run ``job`` on the thread after the jobs handed before it."""
        with self._changed:
            self._wait(lambda: len(self._jobs) + self._running < self.depth)
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
                self._thread.start()
            self._jobs.append(job)
            self._changed.notify_all()

    def settle(self) -> None:
        """Wait until every job handed is done."""
        with self._changed:
            self._wait(self._idle)

    def close(self) -> None:
        """Settle, then end the thread."""
        with self._changed:
            self._wait(self._idle)
            self._closed = True
            self._changed.notify_all()
        if self._thread is not None:
            self._thread.join()

    def _idle(self) -> bool:
        return not self._jobs and not self._running

    def _wait(self, predicate: Callable[[], bool]) -> None:
        """(Holding the condition.) Wait for ``predicate``; raise a job's error, once."""
        self._changed.wait_for(predicate)
        error, self._error = self._error, None
        if error is not None:
            raise error

    def _run(self) -> None:
        while True:
            with self._changed:
                self._changed.wait_for(lambda: self._jobs or self._closed)
                if not self._jobs:
                    return
                job = self._jobs.popleft()
                self._running = True
            start = self._cpu_clock()
            try:
                job()
            except BaseException as exc:  # raised in the stepping thread by hand or settle
                error = exc
            else:
                error = None
            with self._changed:
                self.cpu += self._cpu_clock() - start
                self._running = False
                if self._error is None:
                    self._error = error
                self._changed.notify_all()
