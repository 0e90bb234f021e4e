"""The thread that publishes and records a free-running node's samples while the stepping
thread computes the next ones: the model's compiled call releases the GIL, so on two cores the
two overlap instead of taking turns."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable


class Emitter:
    """Runs the jobs handed to it one at a time on a thread of its own, in order. ``hand``
    first waits for the job before (a queue of one: a publisher slower than the model slows the
    model and drops nothing), ``settle`` waits for the last; an exception of a job is raised by
    the next ``hand`` or ``settle``. ``cpu`` is the thread's CPU time spent in jobs (s)."""

    def __init__(self, name: str, cpu_clock: Callable[[], float] = time.thread_time) -> None:
        self.name = name
        self.cpu = 0.0
        self._cpu_clock = cpu_clock
        self._changed = threading.Condition()
        self._job: Callable[[], None] | None = None
        self._error: BaseException | None = None
        self._closed = False
        self._thread: threading.Thread | None = None

    def hand(self, job: Callable[[], None]) -> None:
        """Run ``job`` on the thread once the job before it is done."""
        with self._changed:
            self._idle()
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
                self._thread.start()
            self._job = job
            self._changed.notify_all()

    def settle(self) -> None:
        """Wait until the job handed last is done."""
        with self._changed:
            self._idle()

    def close(self) -> None:
        """Settle, then end the thread."""
        with self._changed:
            self._idle()
            self._closed = True
            self._changed.notify_all()
        if self._thread is not None:
            self._thread.join()

    def _idle(self) -> None:
        """(Holding the condition.) Wait for no job; raise the error of the last one, once."""
        self._changed.wait_for(lambda: self._job is None)
        error, self._error = self._error, None
        if error is not None:
            raise error

    def _run(self) -> None:
        while True:
            with self._changed:
                self._changed.wait_for(lambda: self._job is not None or self._closed)
                job = self._job
            if job is None:
                return
            start = self._cpu_clock()
            try:
                job()
            except BaseException as exc:  # raised in the stepping thread by hand or settle
                error = exc
            else:
                error = None
            with self._changed:
                self.cpu += self._cpu_clock() - start
                self._job, self._error = None, error
                self._changed.notify_all()
