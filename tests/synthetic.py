"""A synthetic, physically shaped sample stream (stick-slip, whirl with wall contact).

For tests and benchmarks of the recorders when no simulation is wanted: the shapes and
magnitudes are those of the paper's case, the values are closed-form, not simulated.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from drillstring_ros.stream import (
    METRIC_FIELDS,
    BlockCommand,
    Command,
    Diagnostics,
    Event,
    Header,
    Metrics,
    Published,
    RunInfo,
    Sample,
    WobCommand,
)
from drillstring_ros.version import __version__

LENGTH = 1600.0  # m, drill pipe + collars
BOREHOLE_RADIUS = 0.15  # m
COLLAR_RADIUS = 0.1143  # m
TOP_SPEED = 5.215  # rad/s
SENT_WOB = Header(42, 7, 'driller')  # the header of the received WOB command


def run_info(
    n_nodes: int = 57, publish_rate: float = 100.0, lateral_rate: float = 10.0
) -> RunInfo:
    """RunInfo of the synthetic rig: nodes evenly spaced, collars over the last 200 m."""
    x = np.linspace(0.0, LENGTH, n_nodes)
    outer = np.where(x > LENGTH - 200.0, COLLAR_RADIUS, 0.0635)
    return RunInfo(
        config={
            'uncertainty': {'delta': 0.0, 'seed': 0},
            'sensors': {'mwd': {'period': 1.0, 'delay': 0.5}},
            'synthetic': True,
        },
        seed=0,
        delta=0.0,
        realization=0,
        version=__version__,
        node_x=x,
        gap=BOREHOLE_RADIUS - outer,
        borehole_radius=BOREHOLE_RADIUS,
        publish_rate=publish_rate,
        lateral_rate=lateral_rate,
    )


def sample_at(t: float, info: RunInfo, setpoint: float) -> Sample:
    """The synthetic rig at time t (s) under a top-drive setpoint (rad/s)."""
    x = info.node_x
    phase = 2.0 * np.pi * 0.2 * t  # stick-slip at 0.2 Hz
    bit_speed = max(0.0, setpoint * (1.0 + 0.9 * np.sin(phase)))
    whirl = 2.0 * np.pi * 1.5 * t
    breathing = 0.95 + 0.1 * np.sin(2.0 * np.pi * 0.5 * t)  # contact comes and goes
    amplitude = breathing * info.gap * np.sin(np.pi * x / x[-1]) ** 2
    y = amplitude * np.cos(whirl + x / 200.0)
    z = amplitude * np.sin(whirl + x / 200.0)
    radial = np.hypot(y, z)
    return Sample(
        time=t,
        bit_speed=float(bit_speed),
        rop=0.004 + 0.002 * np.sin(phase),
        wob=1.0e5 + 2.0e4 * np.cos(phase),
        torque=5.0e3 + 1.0e3 * np.sin(phase),
        depth=0.004 * t,
        on_bottom=True,
        top_speed=setpoint * (1.0 - np.exp(-t)),
        top_setpoint=setpoint,
        top_torque=8.0e3 + 1.5e3 * np.sin(phase),
        hook_load=1.2e6 - 1.0e5,
        lateral_y=y,
        lateral_z=z,
        radial=radial,
        contact=radial >= info.gap,
        iterations=3,
    )


def stream(info: RunInfo, duration: float) -> Iterator[Event]:
    """Samples at ``info.publish_rate`` (lateral every publish_rate/lateral_rate samples),
    diagnostics and stick-slip metrics every simulated second and, at duration/2, two speed
    commands (an accepted new setpoint and a rejected NaN), two WOB commands (an accepted
    150 kN and a rejected negative one) and two block commands (an accepted 0.01 m/s and a
    rejected infinite one). MWD: a report of each 1 s window, 0.5 s late."""
    n = int(round(duration * info.publish_rate))
    every = max(1, int(round(info.publish_rate / info.lateral_rate)))
    setpoint = TOP_SPEED
    half = n // 2
    for k in range(1, n + 1):
        t = k / info.publish_rate
        if k == half:
            setpoint = 1.2 * TOP_SPEED
            yield Command(t, setpoint, True)
            yield Command(t, float('nan'), False)
            yield WobCommand(t, 1.5e5, True, SENT_WOB)
            yield WobCommand(t, -1.0, False)
            yield BlockCommand(t, 0.01, True, SENT_WOB)
            yield BlockCommand(t, float('inf'), False)
        yield Published(sample_at(t, info, setpoint), k % every == 0)
        if k % int(round(info.publish_rate)) == 0:
            yield Metrics(t, {f: 0.5 + i + k / n for i, f in enumerate(METRIC_FIELDS)})
            yield Diagnostics(
                t,
                {
                    'real_time_factor': 1.0 + 0.01 * k / n,
                    'iterations': 3.0,
                    'rejected_commands': float(k > half),
                    'logging': 'ok',
                    'paused': False,
                    'control_periods': k,
                },
            )
