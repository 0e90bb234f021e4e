"""The one time loop: a simulator advanced in control periods, as a stream of samples.

Every consumer (``drillstring simulate``, the node, Monte Carlo, the stick-slip map, the sample
recordings) iterates :func:`evolve`, so that all of them publish the same stream: a sample at
the start and one per control period (1 / ``publish_rate`` s of simulated time), and a lateral
profile with the samples that reach the next multiple of 1 / ``lateral_rate`` s.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING

import numpy as np

from drillstring_ros import __version__
from drillstring_ros.config import config_to_dict
from drillstring_ros.dynamics.summary import RunSummary
from drillstring_ros.stream import RunInfo, Sample

if TYPE_CHECKING:  # the simulator (numba) is imported by whoever builds one
    from drillstring_ros.dynamics.simulator import Simulator

GRID_TOLERANCE = 1e-9  # relative: a control period is a multiple of dt to this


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


def evolve(
    sim: Simulator,
    publish_rate: float,
    lateral_rate: float = 0.0,
    until: float = math.inf,
    setpoint: Callable[[], float | None] | None = None,
    profiles: bool = True,
) -> Iterator[tuple[Sample, bool]]:
    """Yield ``(sample, lateral)``: the current state, then one sample per control period
    until the simulator reaches ``until`` (s, absolute simulated time; inf: for ever).

    ``setpoint``, when given, is called before each period; a value that is not None becomes the
    top-drive speed setpoint (rad/s; ValueError from the simulator when out of range).
    ``profiles`` False leaves the lateral profiles of the samples empty (not computed).
    ValueError at the call (not at the first sample) when the control period is not a positive
    multiple of the simulator's dt.
    """
    control_steps(sim.dt, publish_rate)
    return _samples(
        sim,
        1.0 / publish_rate,
        LateralSchedule(lateral_rate, publish_rate, sim.time),
        until,
        setpoint,
        profiles,
    )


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
    while start + (k + 1) * period <= until + 0.5 * sim.dt:
        k += 1
        speed = setpoint() if setpoint is not None else None
        sample = sim.step(start + k * period, speed, profiles)
        yield sample, lateral(sample.time)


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
    Without sinks the samples carry no lateral profiles (the summary reads none)."""
    sinks = list(sinks)
    start_time = sim.time
    samples = evolve(sim, publish_rate, lateral_rate, start_time + duration, profiles=bool(sinks))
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
