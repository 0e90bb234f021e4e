"""The rig's instruments: what a rig sees of the simulated string, and its topics.

A rig does not see ``bit/state`` (the ground truth). Its surface sensors read, at the control
rate, the hook load, the surface torque, the top-drive speed and the block position, each with
Gaussian noise of ``sensors.noise`` (SI standard deviations); the bit depth is computed as a rig
does, the string length plus the block's travel (it misses the string's stretch), and the hole
depth is the deepest bit depth reached. Downhole values come up by MWD mud-pulse telemetry: every
``sensors.mwd.period`` s the mean, minimum and maximum bit speed and the mean WOB and torque on
bit of that window, received ``sensors.mwd.delay`` s after its end.

The noise is drawn from a generator seeded by ``sensors.seed`` (-1: the run's seed), one row of
draws per sample in order, so every consumer of the same stream (the node's publishers, each
recorder) computes the same bits.
"""

from __future__ import annotations

import collections
import math
import operator
from dataclasses import dataclass

import numpy as np

from drillstring_ros.config import Sensors, config_from_dict
from drillstring_ros.messages import cdr, schemas
from drillstring_ros.stream import RunInfo, Sample

NOISE_FIELDS = (  # SurfaceMeasurements' fields after the header, each with its noise
    'hook_load',
    'surface_torque',
    'top_drive_speed',
    'block_position',
    'bit_depth',
    'hole_depth',
)
MWD_FIELDS = ('window', 'bit_speed_mean', 'bit_speed_min', 'bit_speed_max', 'wob', 'torque')
NOISE_STREAM = 0x52494753  # mixed with the seed: the noise never repeats the germ's draws
ROWS = 256  # noise rows drawn at once
GRID = 1e-9  # relative tolerance of a sample time on a window boundary


@dataclass(frozen=True)
class Surface:
    """rig/surface at time ``time`` (s): SurfaceMeasurements' fields, SI units."""

    time: float
    hook_load: float
    surface_torque: float
    top_drive_speed: float
    block_position: float
    bit_depth: float
    hole_depth: float

    def values(self) -> tuple[float, ...]:
        """The message's fields after the header, in order."""
        return _SURFACE_VALUES(self)


@dataclass(frozen=True)
class MwdReport:
    """rig/mwd: the window ending at ``end`` (s, the header stamp), received at ``received``
    (s); speeds in rad/s, ``wob`` N, ``torque`` N m."""

    end: float
    received: float
    window: float
    bit_speed_mean: float
    bit_speed_min: float
    bit_speed_max: float
    wob: float
    torque: float

    def values(self) -> tuple[float, ...]:
        """The message's fields after the header, in order."""
        return _MWD_VALUES(self)


_SURFACE_VALUES = operator.attrgetter(*NOISE_FIELDS)
_MWD_VALUES = operator.attrgetter(*MWD_FIELDS)


class _Window:
    """Sums of the samples of one MWD window."""

    def __init__(self, index: int) -> None:
        self.index = index
        self.count = 0
        self.speed = self.wob = self.torque = 0.0
        self.low, self.high = math.inf, -math.inf

    def add(self, s: Sample) -> None:
        self.count += 1
        self.speed += s.bit_speed
        self.wob += s.wob
        self.torque += s.torque
        self.low = min(self.low, s.bit_speed)
        self.high = max(self.high, s.bit_speed)


class RigSensors:
    """The surface sensors and the MWD of one stream of samples (see the module docstring):
    ``settings`` the ``sensors`` section, ``string_length`` (m) the rig's pipe tally, ``seed``
    the run's seed."""

    def __init__(self, settings: Sensors, string_length: float, seed: int) -> None:
        self.settings = settings
        self.string_length = float(string_length)
        self._std = np.array([getattr(settings.noise, k) for k in NOISE_FIELDS])
        self._noisy = bool(self._std.any())
        chosen = seed if settings.seed < 0 else settings.seed
        self._rng = np.random.Generator(np.random.PCG64([NOISE_STREAM, int(chosen)]))
        self._rows = np.zeros((0, len(NOISE_FIELDS)))
        self._row = 0
        self._hole = -math.inf
        self._true_hole = -math.inf
        self._window: _Window | None = None
        self._due: collections.deque[MwdReport] = collections.deque()

    @classmethod
    def of_run(cls, info: RunInfo) -> RigSensors:
        """The sensors of a run: its ``sensors`` section (the defaults when it has none), the
        string's length (its last node, m) and its seed."""
        cfg = config_from_dict({'sensors': info.config.get('sensors', {})})
        return cls(cfg.sensors, float(info.node_x[-1]), info.seed)

    def read(self, sample: Sample) -> tuple[Surface, list[MwdReport]]:
        """What the rig reads at this sample, and the MWD reports received by then."""
        return self._surface(sample), self._mwd(sample)

    def _noise(self) -> np.ndarray | None:
        """The next row of draws (scaled), None without noise."""
        if not self._noisy:
            return None
        if self._row == len(self._rows):
            self._rows = self._rng.standard_normal((ROWS, len(NOISE_FIELDS))) * self._std
            self._row = 0
        self._row += 1
        return self._rows[self._row - 1]

    def _surface(self, s: Sample) -> Surface:
        bit_depth = self.string_length + s.block_position
        if s.hole_depth < self._true_hole:  # a reset: a new hole
            self._hole = -math.inf
        self._true_hole = s.hole_depth
        if self._hole == -math.inf:
            self._hole = s.hole_depth
        self._hole = max(self._hole, bit_depth)
        exact = (s.hook_load, s.top_torque, s.top_speed, s.block_position, bit_depth, self._hole)
        noise = self._noise()
        return Surface(s.time, *(exact if noise is None else np.add(exact, noise).tolist()))

    def _mwd(self, s: Sample) -> list[MwdReport]:
        mwd = self.settings.mwd
        index = math.floor(s.time / mwd.period + GRID)
        if self._window is not None and index != self._window.index:
            self._close(self._window)
            self._window = None
        if self._window is None:
            self._window = _Window(index)
        self._window.add(s)
        received = []
        while self._due and self._due[0].received <= s.time + GRID * mwd.period:
            received.append(self._due.popleft())
        return received

    def _close(self, w: _Window) -> None:
        mwd = self.settings.mwd
        end = (w.index + 1) * mwd.period
        n = w.count
        self._due.append(
            MwdReport(
                end,
                end + mwd.delay,
                mwd.period,
                w.speed / n,
                w.low,
                w.high,
                w.wob / n,
                w.torque / n,
            )
        )


class RigTopics:
    """drawworks/state, rig/surface and rig/mwd of a run's samples as CDR, the bytes the node
    publishes and the MCAP recorder writes; stamps are simulation time after ``origin`` (ns)."""

    def __init__(self, sensors: RigSensors, origin: int = 0) -> None:
        self.sensors = sensors
        self.origin = origin

    @classmethod
    def of_run(cls, info: RunInfo) -> RigTopics:
        """The rig topics of a run (:meth:`RigSensors.of_run`, its stamp origin)."""
        return cls(RigSensors.of_run(info), info.stamp_origin)

    def messages(self, ns: int, sample: Sample) -> list[tuple[schemas.Topic, bytes]]:
        """The rig's messages published with ``sample`` (stamped ``ns``): drawworks/state,
        rig/surface and each MWD report received by then (stamped with its window's end)."""
        surface, reports = self.sensors.read(sample)
        out = [
            (
                schemas.DRAWWORKS_STATE,
                cdr.DRAWWORKS_STATE.encode(
                    ns, sample.block_position, sample.block_velocity, sample.hook_load
                ),
            ),
            (schemas.SURFACE, cdr.SURFACE.encode(ns, *surface.values())),
        ]
        for report in reports:
            end = self.origin + round(report.end * 1e9)
            out.append((schemas.MWD, cdr.MWD.encode(end, *report.values())))
        return out
