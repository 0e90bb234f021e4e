"""Lock-step with controllers in other processes, without ROS (parameter ``lockstep``).

The node publishes the state of control period k, stamped t_k, and does not compute period
k+1 until every topic of ``lockstep_topics`` has delivered a message stamped at least t_k (the
command that answers that state), or ``lockstep_timeout`` s of wall time have passed. On a
timeout the node goes on with the commands it has (one log line, throttled; counted on
/diagnostics), so a controller that died or never started slows the run instead of stopping
it. The closed loop is then the same whatever the machine's load or the real-time factor.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable
from typing import Any

from drillstring_ros.messages import schemas
from drillstring_ros.runtime.diagnostics import OK, WARN, Status

# The command topics a controller may drive, as the node subscribes them (relative names).
COMMAND_TOPICS = (schemas.SPEED_CMD.node_name, schemas.WOB_CMD.node_name)
POLL = 0.0002  # s of wall time between looks at the command topics while held
STAMP_TOLERANCE = 1e-7  # s: stamps are whole nanoseconds of simulated time


def topic_list(text: str) -> tuple[str, ...]:
    """The topics of a ``lockstep_topics`` value (comma-separated); ValueError names one that
    is not a command topic of the node."""
    topics = tuple(dict.fromkeys(t.strip().lstrip('/') for t in text.split(',') if t.strip()))
    for topic in topics:
        if topic not in COMMAND_TOPICS:
            raise ValueError(
                f'lockstep_topics: {topic!r} is not a command topic of the node '
                f'({", ".join(COMMAND_TOPICS)})'
            )
    if not topics:
        raise ValueError(f'lockstep_topics: name at least one of {", ".join(COMMAND_TOPICS)}')
    return topics


class Lockstep:
    """The wait of the stepping thread for the answers to the state it published last."""

    def __init__(self, topics: Iterable[str], timeout: float, clock: Callable[[], float]):
        self.topics = tuple(topics)
        self.timeout = timeout  # s of wall time
        self.clock = clock
        self.timeouts = 0  # periods computed without every answer
        self.periods = 0  # periods released by a complete set of answers
        self._lock = threading.Lock()
        self._expected = float('-inf')  # node time of the last state published, s
        self._latest = dict.fromkeys(self.topics, float('-inf'))  # newest stamp per topic, s

    def expect(self, t: float) -> None:
        """The state of node time ``t`` (s) was published: its answers are awaited."""
        with self._lock:
            self._expected = t

    def restart(self) -> None:
        """Node time went back (a reset of time): stamps before it no longer count."""
        with self._lock:
            self._latest = dict.fromkeys(self.topics, float('-inf'))
            self._expected = float('-inf')

    def delivered(self, topic: str, t: float) -> None:
        """A message on ``topic`` stamped at node time ``t`` (s)."""
        with self._lock:
            if topic in self._latest and t > self._latest[topic]:
                self._latest[topic] = t

    def missing(self) -> list[str]:
        """The topics whose answer to the last state has not arrived."""
        with self._lock:
            due = self._expected - STAMP_TOLERANCE
            return [topic for topic, t in self._latest.items() if t < due]

    def hold(
        self,
        poll: Callable[[], None],
        wait: Callable[[float], Any],
        interrupted: Callable[[], bool],
    ) -> bool | None:
        """Poll (``poll`` takes the messages received) until every answer arrived: True; the
        timeout passed: False (counted); ``interrupted()`` (a pause, a reset, the end): None."""
        start = self.clock()
        while True:
            poll()
            if not self.missing():
                self.periods += 1
                return True
            if interrupted():
                return None
            if self.clock() - start >= self.timeout:
                self.timeouts += 1
                return False
            wait(POLL)

    def status(self) -> Status:
        """The ``lockstep`` diagnostic: WARN once a period went on without its answers."""
        values = {
            'topics': ', '.join(self.topics),
            'timeout_s': f'{self.timeout:g}',
            'answered_periods': str(self.periods),
            'timeouts': str(self.timeouts),
        }
        if self.timeouts:
            message = f'{self.timeouts} periods went on without an answer on every topic'
            return Status('lockstep', WARN, message, values)
        return Status('lockstep', OK, f'{self.periods} periods answered', values)
