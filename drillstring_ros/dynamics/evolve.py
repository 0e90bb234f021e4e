"""The one time loop: a simulator advanced in control periods, as a stream of samples.

Every consumer of a single run (``drillstring simulate``, the stick-slip map, the sample
recordings) iterates :func:`evolve`, and the node advances its :class:`SampleStream` (several
periods per compiled call when free running), so that all of them publish the same stream: a
sample at the start and one per control period (1 / ``publish_rate`` s of simulated time), and
a lateral profile with the samples that reach the next multiple of 1 / ``lateral_rate`` s.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING

import numpy as np

from drillstring_ros.analysis.summary import RunSummary
from drillstring_ros.config import config_to_dict
from drillstring_ros.stream import RunInfo, Sample
from drillstring_ros.version import __version__

if TYPE_CHECKING:  # the simulator (numba) is imported by whoever builds one
    from drillstring_ros.dynamics.simulator import Simulator

GRID_TOLERANCE = 1e-9  # relative: a control period is a multiple of dt to this
AHEAD_PERIODS = 100  # control periods a run ahead of its consumer advances per compiled call


def control_steps(dt: float, publish_rate: float) -> int:
    """Integrator steps per control period; ValueError unless 1 / publish_rate is a positive
    multiple of ``dt`` (s): the rule every caller of :func:`evolve` obeys."""
    if not (math.isfinite(publish_rate) and publish_rate > 0.0):
        raise ValueError(f'publish_rate must be a positive number of Hz, got {publish_rate}')
    ratio = 1.0 / (publish_rate * dt)
    steps = round(ratio)
    if steps < 1 or abs(ratio - steps) > GRID_TOLERANCE * max(ratio, 1.0):
        raise ValueError(
            f'the control period 1/publish_rate = {1.0 / publish_rate:.6g} s must be a multiple '
            f'of dt = {dt:.6g} s (and at least dt)'
        )
    return steps


class LateralSchedule:
    """Which samples carry a lateral profile: those that reach the next multiple of
    1 / ``lateral_rate`` s (none when the rate is 0). Times in s."""

    def __init__(self, lateral_rate: float, publish_rate: float, start: float) -> None:
        self.period = 1.0 / lateral_rate if lateral_rate > 0.0 else math.inf
        self.slack = 0.25 / publish_rate
        self.due = start

    def __call__(self, t: float) -> bool:
        """Whether the sample at ``t`` carries the profile (advances the schedule if so)."""
        if self.period == math.inf or t < self.due - self.slack:
            return False
        self.due = max(self.due + self.period, t)
        return True

    def upcoming(self, t: float, period: float, n: int) -> list[bool]:
        """Whether each of the samples at ``t`` + k ``period`` (s), k = 1..n, will carry the
        profile, without advancing the schedule (the calls that do, at those times, agree)."""
        due, flags = self.due, []
        for k in range(1, n + 1):
            at = t + k * period
            flags.append(self.period != math.inf and at >= due - self.slack)
            if flags[-1]:
                due = max(due + self.period, at)
        return flags


class SampleStream:
    """The stream of :func:`evolve` for a consumer that asks for several control periods at a
    time: :meth:`advance` computes up to ``most`` of them in one compiled call
    (``Simulator.periods``), the lateral profiles of the samples that carry one included (only
    with ``profiles``). ``setpoint`` is called before each call of :meth:`advance` (see
    :func:`evolve`)."""

    def __init__(
        self,
        sim: Simulator,
        publish_rate: float,
        lateral_rate: float = 0.0,
        setpoint: Callable[[], float | None] | None = None,
        profiles: bool = True,
    ) -> None:
        self.sim = sim
        self.steps = control_steps(sim.dt, publish_rate)
        self.period = 1.0 / publish_rate
        self.lateral = LateralSchedule(lateral_rate, publish_rate, sim.time)
        self.setpoint = setpoint
        self.profiles = profiles

    def current(self) -> tuple[Sample, bool]:
        """The sample of the current state (the first of the stream)."""
        lateral = self.lateral(self.sim.time)
        return self.sim.sample(self.profiles and lateral), lateral

    def advance(self, most: int = 1) -> tuple[list[tuple[Sample, bool]], Exception | None]:
        """The ``(sample, lateral)`` of each of up to ``most`` (>= 1) periods advanced, and
        the SolverError that stopped the simulator (after those samples), else None.
        ValueError, before any step, when the simulator refuses the setpoint."""
        sim = self.sim
        speed = self.setpoint() if self.setpoint is not None else None
        if speed is not None:
            sim.set_setpoint(speed)
        start = sim.time
        lateral = self.lateral.upcoming(start, self.period, most) if self.profiles else None
        samples, error = sim.periods(most, self.steps, lateral)
        times = [start + k * self.period for k in range(1, len(samples) + 1)]
        return [(sample, self.lateral(t)) for sample, t in zip(samples, times, strict=True)], error

    def periods_until(self, until: float) -> int:
        """Control periods from now whose end is at or before ``until`` (s, finite) to half a
        step."""
        sim = self.sim
        end = until + 0.5 * sim.dt
        start = sim.time
        k = max(0, math.floor((end - start) / self.period))
        while start + (k + 1) * self.period <= end:
            k += 1
        while k > 0 and start + k * self.period > end:
            k -= 1
        return k


def evolve(
    sim: Simulator,
    publish_rate: float,
    lateral_rate: float = 0.0,
    until: float = math.inf,
    setpoint: Callable[[], float | None] | None = None,
    profiles: bool = True,
    ahead: bool = False,
) -> Iterator[tuple[Sample, bool]]:
    """Yield ``(sample, lateral)``: the current state, then one sample per control period
    until the simulator reaches ``until`` (s, absolute simulated time; inf: for ever).

    ``setpoint``, when given, is called before each period; a value that is not None becomes the
    top-drive speed setpoint (rad/s; ValueError from the simulator when out of range).
    ``profiles`` False leaves the lateral profiles of the samples empty (not computed).
    ``ahead`` lets the simulator run up to ``AHEAD_PERIODS`` periods (never past ``until``)
    ahead of the sample yielded, in one compiled call (the lateral profiles computed in it):
    the same samples, for a consumer that reads nothing else of the simulator; it needs a
    finite ``until`` and no ``setpoint``. ValueError at the call (not at the first sample) when
    the control period is not a positive multiple of the simulator's dt, or ``ahead`` is given
    without them.
    """
    if ahead:
        if setpoint is not None or not math.isfinite(until):
            raise ValueError('ahead needs a finite until and no setpoint')
        return _samples_ahead(
            SampleStream(sim, publish_rate, lateral_rate, profiles=profiles), until
        )
    control_steps(sim.dt, publish_rate)
    lateral = LateralSchedule(lateral_rate, publish_rate, sim.time)
    return _samples(sim, 1.0 / publish_rate, lateral, until, setpoint, profiles)


def _samples(
    sim: Simulator,
    period: float,
    lateral: LateralSchedule,
    until: float,
    setpoint: Callable[[], float | None] | None,
    profiles: bool,
) -> Iterator[tuple[Sample, bool]]:
    start = sim.time
    sample = sim.sample(profiles)
    yield sample, lateral(sample.time)
    k = 0
    while start + (k + 1) * period <= until + 0.5 * sim.dt:  # (until may be inf)
        k += 1
        speed = setpoint() if setpoint is not None else None
        sample = sim.step(start + k * period, speed, profiles)
        yield sample, lateral(sample.time)


def _samples_ahead(stream: SampleStream, until: float) -> Iterator[tuple[Sample, bool]]:
    yield stream.current()
    left = stream.periods_until(until)
    while left > 0:
        samples, error = stream.advance(min(left, AHEAD_PERIODS))
        yield from samples
        if error is not None:
            raise error
        left -= len(samples)


def single_thread_blas() -> None:
    """One BLAS thread for this process: the model's products (at most 167 x 167) gain nothing
    from threads, and idle BLAS threads competing with the node's executor threads cost up to a
    third of the speed on a 2-core machine (measured: real-time factor 14.5 -> 21)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api='blas')


def run_info(sim: Simulator, publish_rate: float, lateral_rate: float) -> RunInfo:
    """What the recorders need to know about a simulator's run."""
    cfg = sim.config
    return RunInfo(
        config=config_to_dict(cfg),
        seed=sim.seed,
        delta=cfg.uncertainty.delta,
        realization=sim.realization,
        version=__version__,
        node_x=sim.node_positions.copy(),
        gap=np.asarray(sim.gap, dtype=float).copy(),
        borehole_radius=cfg.geometry.borehole_diameter / 2.0,
        publish_rate=float(publish_rate),
        lateral_rate=float(lateral_rate),
        buckling_wob=float(sim.buckling_wob),
    )


def run_offline(
    sim: Simulator,
    duration: float,
    sinks: Iterable = (),
    publish_rate: float = 100.0,
    lateral_rate: float = 10.0,
    transient: float = 0.0,
) -> dict:
    """Run ``duration`` s as fast as possible, streaming into ``sinks``; returns the summary.
    The simulator runs ahead of the sinks (``evolve``'s ``ahead``: the recorders' writer
    threads work while a compiled call runs); without sinks the samples carry no lateral
    profiles (the summary reads none)."""
    sinks = list(sinks)
    start_time = sim.time
    until = start_time + duration
    samples = evolve(sim, publish_rate, lateral_rate, until, profiles=bool(sinks), ahead=True)
    info = run_info(sim, publish_rate, lateral_rate)
    for sink in sinks:
        sink.start(info)
    summary = RunSummary(transient)
    wall = time.perf_counter()
    cpu = time.thread_time()
    try:
        for sample, lateral in samples:
            summary.add(sample)
            for sink in sinks:
                sink.write(sample, lateral)
    finally:
        wall = time.perf_counter() - wall
        cpu = time.thread_time() - cpu
        for sink in sinks:
            sink.close()
    return summary.result(wall, sim.time - start_time, cpu)
