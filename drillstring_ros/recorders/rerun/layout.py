"""The rerun recording's layout: the default blueprint, the borehole of the 3D view and its
lateral exaggeration.

``rr`` / ``rrb`` are the ``rerun`` and ``rerun.blueprint`` modules, passed in by the recorder
(rerun is an optional dependency, imported only when a recording starts).
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_ros.stream import RunInfo


def borehole_lines(rr, info: RunInfo, exaggeration: float, rings: int = 9, sides: int = 24):
    """The borehole wall as rings and four generatrices (lateral scale exaggerated)."""
    top, bottom = float(info.node_x[0]), float(info.node_x[-1])
    radius = exaggeration * info.borehole_radius
    angle = np.linspace(0.0, 2.0 * np.pi, sides + 1)
    strips = []
    for depth in np.linspace(top, bottom, rings):
        ring = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
        strips.append(np.column_stack([ring, np.full(sides + 1, -depth)]))
    for a in np.arange(4) * np.pi / 2.0:
        c, s = radius * np.cos(a), radius * np.sin(a)
        strips.append(np.array([[c, s, -top], [c, s, -bottom]]))
    return rr.LineStrips3D(strips, colors=[(150, 170, 200)], radii=0.002 * radius)


def default_blueprint(rrb, exaggeration: float):
    """Plots on the left, the 3D string, the profile along the string and events on the right."""

    def plot(name: str, *entities: str):
        return rrb.TimeSeriesView(name=name, origin='/', contents=list(entities))

    left = rrb.Vertical(
        plot(
            'Speeds (rad/s)',
            'bit/speed',
            'top_drive/speed',
            'top_drive/setpoint',
            'top_drive/command',
            'forecast/bit_speed/**',
        ),
        plot('ROP (m/s)', 'bit/rop', 'forecast/rop/**'),
        plot('WOB (N)', 'bit/wob', 'metrics/mean_wob', 'drawworks/command'),
        plot('Torques (N m)', 'bit/tob', 'top_drive/torque'),
        plot('Hook load (N)', 'top_drive/hook_load'),
        plot(
            'Stick-slip (severity, stall fraction)',
            'metrics/severity',
            'metrics/stall_fraction',
        ),
    )
    right = rrb.Vertical(
        rrb.Spatial3DView(
            name=f'String in the borehole (lateral x{exaggeration:g})',
            origin='scene',
        ),
        rrb.BarChartView(
            name='Radial displacement along the string (m vs x m)',
            origin='/',
            contents=['lateral/radial'],
        ),
        plot('Lateral', 'lateral/max_radial', 'lateral/contacts'),
        rrb.TextLogView(name='Events', origin='events'),
        row_shares=[3, 2, 2, 1],
    )
    return rrb.Blueprint(rrb.Horizontal(left, right, column_shares=[1, 1]), collapse_panels=True)


def nice_factor(value: float) -> float:
    """The largest of 1, 2, 5 x 10^k not above ``value`` (at least 1)."""
    if value <= 1.0:
        return 1.0
    exponent = math.floor(math.log10(value))
    for mantissa in (5.0, 2.0, 1.0):
        if mantissa * 10.0**exponent <= value:
            return mantissa * 10.0**exponent
    return 10.0**exponent


def exaggeration_for(info: RunInfo) -> float:
    """Lateral scale of the 3D view: the borehole diameter drawn at about 1/10 of the length."""
    length = float(info.node_x[-1] - info.node_x[0])
    return nice_factor(length / (10.0 * 2.0 * info.borehole_radius))
