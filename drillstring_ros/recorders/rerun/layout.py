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


def default_blueprint(rrb, info: RunInfo, exaggeration: float):
    """Plots on the left (the rig's sensors and MWD points with the truth), the 3D string, the
    profile along the string and events on the right.

    The colours of the series are drawn on rerun's dark background (none near black). The
    speeds plot opens on -0.2 to 2 times the initial top speed (the stick-slip range, with
    its tick labels; zoom and pan stay free). The 3D view looks at the middle of the string
    from 1.3 string lengths away, so the whole string and borehole are in the frame.
    """

    def plot(name: str, *entities: str, axis_y=None):
        return rrb.TimeSeriesView(name=name, origin='/', contents=list(entities), axis_y=axis_y)

    speed = max(float(info.config.get('operation', {}).get('top_speed', 0.0)), 1.0)
    left = rrb.Vertical(
        plot(
            'Speeds (rad/s)',
            'bit/speed',
            'top_drive/speed',
            'top_drive/setpoint',
            'top_drive/command',
            'rig/mwd/bit_speed_mean',
            'rig/mwd/bit_speed_min',
            'rig/mwd/bit_speed_max',
            'forecast/bit_speed/**',
            axis_y=rrb.ScalarAxis(range=(-0.2 * speed, 2.0 * speed), zoom_lock=False),
        ),
        plot('ROP (m/s)', 'bit/rop', 'forecast/rop/**'),
        plot('WOB (N)', 'bit/wob', 'metrics/mean_wob', 'drawworks/command', 'rig/mwd/wob'),
        plot('Torques (N m)', 'bit/tob', 'top_drive/torque', 'rig/mwd/torque'),
        plot('Hook load (N)', 'top_drive/hook_load', 'rig/hook_load'),
        plot('Block (m)', 'drawworks/block_position', 'rig/block_position'),
        plot('Depths (m)', 'rig/bit_depth', 'rig/hole_depth'),
        plot(
            'Stick-slip (severity, stall fraction)',
            'metrics/severity',
            'metrics/stall_fraction',
        ),
        row_shares=[2, 1, 1, 1, 1, 1, 1, 1],
    )
    length = float(info.node_x[-1] - info.node_x[0])
    middle = (0.0, 0.0, -float(info.node_x[0]) - length / 2.0)
    distance = 1.3 * length
    eye = rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital,
        position=(distance * math.cos(0.5), distance * math.sin(0.5), middle[2]),
        look_target=middle,
        eye_up=(0.0, 0.0, 1.0),
    )
    right = rrb.Vertical(
        rrb.Spatial3DView(
            name=f'String in the borehole (lateral x{exaggeration:g})',
            origin='scene',
            eye_controls=eye,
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
