"""What the node's stepping loop counts and reports: run counters, snapshots for the
diagnostics, the logger protocol and a throttle of repeated messages (no ROS)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Any, Protocol

WARN_PERIOD = 5.0  # s of wall time between repeated warnings of one kind


class Logger(Protocol):
    """What the loop logs to (an rclpy logger or a :mod:`logging` logger)."""

    def info(self, message: str) -> Any: ...

    def warning(self, message: str) -> Any: ...

    def error(self, message: str) -> Any: ...


@dataclasses.dataclass
class RunStats:
    """Counters of the run, written by the stepping thread, read under the loop's lock."""

    node_time: float = 0.0  # s, simulation time of the last sample computed
    steps: int = 0  # control periods computed
    run_sim: float = 0.0  # s of simulated time while paced (warm-up excluded)
    run_wall: float = 0.0  # s of wall time spent on it
    run_cpu: float = 0.0  # s of CPU time of the stepping thread spent on it
    run_step_cpu: float = 0.0  # of which in Simulator.step
    publish_cpu: float = 0.0  # s of CPU time of the emitter thread (free running)
    cost_sum: float = 0.0  # s of wall time in Simulator.step
    cost_max: float = 0.0
    iterations_sum: int = 0
    iterations_max: int = 0
    overruns: int = 0
    accepted: int = 0
    rejected: int = 0
    wob_accepted: int = 0
    wob_rejected: int = 0
    block_accepted: int = 0
    block_rejected: int = 0
    resets: int = 0
    bit_stalled: bool = False  # the last sample's bit is held on the rock (ROP = 0)
    stalled_samples: int = 0  # samples with the bit stalled on the rock

    def account(self, cost: float, iterations: int) -> None:
        """One control period: ``cost`` s of wall time in the simulator, solver iterations."""
        self.steps += 1
        self.cost_sum += cost
        self.cost_max = max(self.cost_max, cost)
        self.iterations_sum += iterations
        self.iterations_max = max(self.iterations_max, iterations)


@dataclasses.dataclass(frozen=True)
class Snapshot:
    """What the diagnostics read: a copy of the counters and the state of the loop."""

    stats: RunStats
    paused: bool
    target: float  # real_time_factor asked
    failure: str | None
    realization: int
    seed: int
    delta: float
    solver: Any  # SolverStats


class Throttle:
    """At most one message of a kind per ``period`` s of ``clock`` time: ask before formatting."""

    def __init__(self, clock: Callable[[], float], period: float = WARN_PERIOD) -> None:
        self.clock = clock
        self.period = period
        self._last: dict[str, float] = {}

    def ready(self, kind: str) -> bool:
        now = self.clock()
        if now - self._last.get(kind, -math.inf) < self.period:
            return False
        self._last[kind] = now
        return True
