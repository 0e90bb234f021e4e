"""Real-time scheduling of the node's threads (Linux SCHED_FIFO, as ros2_control's
``thread_priority``): while the node paces simulated time against the wall clock, its threads
(stepping, executors, the middleware's) preempt the ordinary processes of the machine, so that
busy clients on few cores delay no control period. Running free (``real_time_factor`` 0) or
behind its schedule, the stepping thread never sleeps; the node then goes back to ordinary
scheduling rather than hold a core."""

from __future__ import annotations

import os
import threading

from drillstring_ros.runtime.accounting import Logger


def process_threads() -> list[int]:
    """Thread ids of this process (Linux /proc)."""
    return [int(tid) for tid in os.listdir('/proc/self/task')]


class ThreadPriority:
    """The scheduling policy of every thread of this process, switched by :meth:`want`; a
    refusal is logged once per asked priority and the threads keep ordinary scheduling."""

    def __init__(self, log: Logger) -> None:
        self.log = log
        self.applied = 0  # the SCHED_FIFO priority in force, 0 = ordinary scheduling
        self._refused: int | None = None  # the last priority the system refused

    def want(self, priority: int) -> None:
        """Run the threads at SCHED_FIFO ``priority`` (1-99), or ordinarily (0)."""
        if priority == self.applied or priority == self._refused:
            return
        if priority > 0:
            policy, param = os.SCHED_FIFO, os.sched_param(priority)
        else:
            policy, param = os.SCHED_OTHER, os.sched_param(0)
        try:
            os.sched_setscheduler(0, policy, param)  # 0: the calling thread
        except OSError as exc:
            self._refused = priority
            self.log.info(
                f'thread_priority {priority} not applied ({exc.strerror}: SCHED_FIFO needs '
                'CAP_SYS_NICE or an rtprio limit, e.g. in /etc/security/limits.conf); the '
                'node runs at ordinary priority'
            )
            return
        caller = threading.get_native_id()
        for tid in process_threads():
            if tid == caller:  # already set
                continue
            try:
                os.sched_setscheduler(tid, policy, param)
            except ProcessLookupError:  # a thread that ended meanwhile
                pass
        self.applied = priority
