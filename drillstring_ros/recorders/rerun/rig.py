"""The rig's series of the rerun recording: what its sensors read and the MWD reports.

``rig/{hook_load,surface_torque,top_drive_speed,block_position,bit_depth,hole_depth}`` are
rig/surface at every sample (with the sensors' noise), ``drawworks/block_position`` the
block's true position, and ``rig/mwd/{bit_speed_mean,bit_speed_min,bit_speed_max,wob,torque}``
points at the time each report is received (its window ended ``sensors.mwd.delay`` s before).
"""

from __future__ import annotations

import numpy as np

from drillstring_ros.messages.sensors import MwdReport, RigSensors, Surface
from drillstring_ros.recorders.rerun.columns import duration_ns
from drillstring_ros.stream import RunInfo, Sample

TIMELINE = 'sim_time'
# entity -> (Surface attribute, legend, RGB)
SURFACE_SERIES = {
    'rig/hook_load': ('hook_load', 'hook load, measured (N)', (100, 60, 180)),
    'rig/surface_torque': ('surface_torque', 'surface torque, measured (N m)', (240, 160, 30)),
    'rig/top_drive_speed': (
        'top_drive_speed',
        'top-drive speed, measured (rad/s)',
        (40, 120, 220),
    ),
    'rig/block_position': ('block_position', 'block position, measured (m)', (60, 60, 60)),
    'rig/bit_depth': ('bit_depth', 'bit depth, rig (m)', (60, 110, 220)),
    'rig/hole_depth': ('hole_depth', 'hole depth, rig (m)', (120, 120, 120)),
}
# entity -> (MwdReport attribute, legend, RGB)
MWD_SERIES = {
    'rig/mwd/bit_speed_mean': ('bit_speed_mean', 'MWD mean bit speed (rad/s)', (230, 80, 40)),
    'rig/mwd/bit_speed_min': ('bit_speed_min', 'MWD min bit speed (rad/s)', (150, 50, 20)),
    'rig/mwd/bit_speed_max': ('bit_speed_max', 'MWD max bit speed (rad/s)', (250, 150, 90)),
    'rig/mwd/wob': ('wob', 'MWD WOB (N)', (60, 110, 220)),
    'rig/mwd/torque': ('torque', 'MWD TOB (N m)', (200, 60, 160)),
}
BLOCK = 'drawworks/block_position'


class RigSeries:
    """The rig's series of one run, buffered until :meth:`columns`."""

    def __init__(self, info: RunInfo) -> None:
        self.sensors = RigSensors.of_run(info)
        self._surface: list[Surface] = []
        self._block: list[float] = []
        self._mwd: list[MwdReport] = []

    def styles(self, rr) -> list[tuple[str, object]]:
        """The static style of each series: lines for the sensors, points for the MWD."""
        lines = [
            (entity, rr.SeriesLines(names=name, colors=[color]))
            for entity, (_, name, color) in SURFACE_SERIES.items()
        ]
        lines.append((BLOCK, rr.SeriesLines(names='block position (m)', colors=[(20, 20, 20)])))
        points = [
            (entity, rr.SeriesPoints(names=name, colors=[color]))
            for entity, (_, name, color) in MWD_SERIES.items()
        ]
        return lines + points

    def add(self, samples: list[Sample]) -> None:
        """Read the samples through the rig's sensors."""
        for sample in samples:
            surface, reports = self.sensors.read(sample)
            self._surface.append(surface)
            self._block.append(sample.block_position)
            self._mwd.extend(reports)

    def columns(self, rr) -> list[tuple[str, object, int, object]]:
        """(entity, time column, rows, scalar columns) of what was buffered; clears it."""
        out = []
        for rows, series, stamp in (
            (self._surface, SURFACE_SERIES, 'time'),
            (self._mwd, MWD_SERIES, 'received'),
        ):
            if not rows:
                continue
            times = rr.TimeColumn(
                TIMELINE, duration=duration_ns([getattr(r, stamp) for r in rows])
            )
            for entity, (attr, _, _) in series.items():
                values = np.array([getattr(r, attr) for r in rows])
                out.append((entity, times, len(rows), rr.Scalars.columns(scalars=values)))
            if series is SURFACE_SERIES:
                block = rr.Scalars.columns(scalars=np.array(self._block))
                out.append((BLOCK, times, len(rows), block))
        self._surface.clear()
        self._block.clear()
        self._mwd.clear()
        return out
