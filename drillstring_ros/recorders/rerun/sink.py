"""rerun recorder: plots, the deformed string in the borehole, events, a default blueprint.

rerun is imported only in ``start`` (it is an optional dependency of the node). Everything is
logged on the ``sim_time`` timeline (a duration, s). Scalars and the 3D scene are buffered and
sent in columns (``send_columns``, far less work per sample than ``log``) every ``batch``
samples or ``flush_interval`` s of wall time, the radial profiles too
(:mod:`drillstring_ros.recorders.rerun.columns`); contact events are logged when they happen
and batched by rerun over the same interval.

Mode 'save' writes chunks of 4096 samples or 0.5 s of wall time, no footer when ``footer``
is False (the node's unbounded runs: :mod:`~drillstring_ros.recorders.rerun.loader`). After
each send the .rrd is flushed (a blocking flush, as the MCAP recorder's), so a write failure
(disk full) becomes ``error`` mid-run; a killed process loses at most the last interval. An
existing .rrd is refused unless ``overwrite`` and the file is locked against other processes
until ``close()``: ``open()`` claims it, ``start`` writes the recording (see
:mod:`drillstring_ros.recorders.output`). The blueprint is sent once the output is connected,
so a failed start leaves no buffered data behind (rerun warns when it drops such data).

Entities (see docs/recordings.md): ``bit/{speed,rop,wob,tob,depth}``,
``top_drive/{speed,setpoint,torque,hook_load,command}``, ``drawworks/{command,block_command}``,
``rig/...`` and ``rig/mwd/...`` (:mod:`~drillstring_ros.recorders.rerun.rig`),
``metrics/{severity,stall_fraction,mean_rop,mean_wob,mean_surface_torque,mse,window}``,
``lateral/{radial,gap,max_radial,contacts}``, ``scene/{string,contacts,borehole}`` (3D,
lateral scale exaggerated by ``exaggeration``), ``events/{contact,commands}`` and
``diagnostics/<key>``; blueprint and borehole in :mod:`~drillstring_ros.recorders.rerun.layout`.
"""

from __future__ import annotations

import operator
import subprocess
import time
from pathlib import Path

import numpy as np

from drillstring_ros.recorders.guard import GuardedSink, guarded, opening
from drillstring_ros.recorders.output import OutputFile
from drillstring_ros.recorders.rerun.columns import (
    ArrowBatch,
    duration_ns,
    sim_duration,
    tensor_column,
    tensor_type,
)
from drillstring_ros.recorders.rerun.diagnostics import diagnostic_entities
from drillstring_ros.recorders.rerun.forecast import forecast_entities
from drillstring_ros.recorders.rerun.layout import (
    borehole_lines,
    default_blueprint,
    exaggeration_for,
)
from drillstring_ros.recorders.rerun.loader import import_rerun
from drillstring_ros.recorders.rerun.rig import RigSeries
from drillstring_ros.recorders.rerun.viewer import spawn_viewer
from drillstring_ros.stream import DiagnosticValues, Header, RunInfo, Sample

TIMELINE = 'sim_time'
MODES = ('save', 'spawn', 'connect')
APPLICATION_ID = 'drillstring_ros'
DEFAULT_PORT = 9876
# (batch samples, flush interval s of wall time): large chunks in a file, low latency in a viewer.
SAVE_BATCH, SAVE_INTERVAL = 4096, 0.5
LIVE_BATCH, LIVE_INTERVAL = 256, 0.25
FLUSH_TIMEOUT = 10.0  # s; rerun's file writer may hang instead of failing after a write error
# Streams whose output failed. rerun 0.41 may hang for ever disconnecting, re-targeting or
# dropping a stream whose file writer died (about half the runs after a full disk), so they are
# kept alive until the process ends (the node ends without the interpreter's teardown).
_FAILED: list = []

# Scalar series: entity -> (Sample attribute, legend name, RGB colour).
SERIES = {
    'bit/speed': ('bit_speed', 'bit speed (rad/s)', (230, 80, 40)),
    'bit/rop': ('rop', 'ROP (m/s)', (40, 160, 90)),
    'bit/wob': ('wob', 'WOB (N)', (60, 110, 220)),
    'bit/tob': ('torque', 'TOB (N m)', (200, 60, 160)),
    'bit/depth': ('depth', 'depth drilled (m)', (120, 120, 120)),
    'top_drive/speed': ('top_speed', 'top-drive speed (rad/s)', (40, 120, 220)),
    'top_drive/setpoint': ('top_setpoint', 'top-drive setpoint (rad/s)', (250, 200, 40)),
    'top_drive/torque': ('top_torque', 'top-drive torque (N m)', (240, 160, 30)),
    'top_drive/hook_load': ('hook_load', 'hook load (N)', (100, 60, 180)),
}
# Stick-slip metrics (drillstring/metrics), sent with the scalars: entity -> (legend, RGB).
METRIC_SERIES = {
    'metrics/severity': ('stick-slip severity', (230, 80, 40)),
    'metrics/stall_fraction': ('stall fraction', (40, 120, 220)),
    'metrics/mean_rop': ('mean ROP (m/s)', (40, 160, 90)),
    'metrics/mean_wob': ('mean WOB (N)', (60, 110, 220)),
    'metrics/mean_surface_torque': ('mean surface torque (N m)', (240, 160, 30)),
    'metrics/mse': ('MSE (Pa)', (120, 120, 120)),
    'metrics/window': ('window (s)', (200, 200, 200)),
}
LATERAL_SERIES = {
    'lateral/max_radial': ('max radial displacement (m)', (230, 80, 40)),
    'lateral/contacts': ('nodes in contact', (200, 30, 30)),
}


class RerunSink(GuardedSink):
    """Streams the run to rerun: ``mode`` 'save' (an .rrd at ``path``), 'spawn' (a new local
    viewer, listening on 127.0.0.1) or 'connect' (a running viewer or server at ``addr``, a
    ``rerun+http://`` URL; rerun's default when None). ``overwrite`` allows replacing an
    existing .rrd, ``footer`` False omits its footer; ``open()`` raises when refused."""

    def __init__(
        self,
        mode: str = 'save',
        path: str | Path | None = None,
        addr: str | None = None,
        *,
        overwrite: bool = False,
        footer: bool = True,
        batch: int | None = None,
        flush_interval: float | None = None,
        recording_id: str | None = None,
        port: int = DEFAULT_PORT,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f'rerun mode {mode!r}: expected one of {", ".join(MODES)}')
        if mode == 'save' and not path:
            raise ValueError('rerun mode save needs a path for the .rrd file')
        super().__init__(OutputFile(path, overwrite) if mode == 'save' else None)
        self.mode = mode
        self.path = Path(path) if path else None
        self.addr = addr
        self.port = port
        self.footer = footer
        defaults = (SAVE_BATCH, SAVE_INTERVAL) if mode == 'save' else (LIVE_BATCH, LIVE_INTERVAL)
        self.batch = defaults[0] if batch is None else batch
        self.flush_interval = defaults[1] if flush_interval is None else flush_interval
        self.recording_id = recording_id
        self.label = f'rerun recorder ({mode}{f" {self.path}" if self.path else ""})'
        self.rows: dict[str, int] = {}
        self.exaggeration = 1.0
        self._rr = None
        self._rec = None
        self._viewer: subprocess.Popen | None = None
        self._rows: list[tuple[float, ...]] = []  # buffered samples: time (s), then SERIES
        self._lat_times: list[int] = []  # sim_time of buffered lateral samples, ns
        self._lat_values: dict[str, list[float]] = {k: [] for k in LATERAL_SERIES}
        self._metrics: list[tuple[int, dict[str, float]]] = []  # (sim_time ns, values)
        self._strings: list[np.ndarray] = []  # buffered scene/string points, (n_nodes, 3) each
        self._touching: list[np.ndarray] = []  # buffered scene/contacts points, (k, 3) each
        self._radials: list[np.ndarray] = []  # buffered lateral/radial profiles, (n_nodes,) each
        self._tensor = None  # the arrow type of a bar chart's values
        self._last_send = 0.0
        self._contact: np.ndarray | None = None
        self._x = np.zeros(0)
        self._rig: RigSeries | None = None

    # --- sink protocol ---------------------------------------------------------------------
    def start(self, info: RunInfo) -> None:
        """Open the recording, send the blueprint and the static scene (borehole, gap).

        Raises ImportError when rerun-sdk is not installed (a setup error, not an I/O one) and
        OSError when the output file is refused (``open()``).
        """
        import_rerun()
        self.open()
        self._open(info)

    @opening
    def _open(self, info: RunInfo) -> None:
        import rerun as rr
        import rerun.blueprint as rrb

        self._rr = rr
        self._tensor = tensor_type(rr)
        self._x = np.asarray(info.node_x, dtype=float)
        self.exaggeration = exaggeration_for(info)
        self._rig = RigSeries(info)
        batcher = rr.ChunkBatcherConfig(flush_tick=self.flush_interval, flush_num_bytes=8 << 20)
        rec = rr.RecordingStream(
            APPLICATION_ID,
            recording_id=self.recording_id,
            send_properties=False,
            batcher_config=batcher if self.mode == 'save' else None,
        )
        self._rec = rec
        if self.mode == 'save':
            self.output.truncate()
            rec.save(self.path, write_footer=self.footer)
        elif self.mode == 'spawn':
            self._viewer = spawn_viewer(self.port)
            rec.connect_grpc(f'rerun+http://127.0.0.1:{self.port}/proxy')
        else:
            rec.connect_grpc(self.addr)
        blueprint = default_blueprint(rrb, info, self.exaggeration)
        rec.send_blueprint(blueprint, make_active=False, make_default=True)
        self._log_static(info)

    @guarded
    def write(self, sample: Sample, lateral: bool) -> None:
        """Buffer the scalars of one sample; log the lateral state when ``lateral``."""
        self._write([(sample, lateral)])

    @guarded
    def write_many(self, items: list[tuple[Sample, bool]]) -> None:
        """As one ``write`` per sample (and its lateral flag), in order."""
        self._write(items)

    def _write(self, items: list[tuple[Sample, bool]]) -> None:
        self._rows.extend(_ROW(sample) for sample, _ in items)
        self._rig.add([sample for sample, _ in items])
        for sample, lateral in items:
            if lateral:
                self._log_lateral(sample)

    @guarded
    def command(
        self, stamp: float, speed: float, accepted: bool, header: Header | None = None
    ) -> None:
        """Accepted: a point on ``top_drive/command``; each one an event (header not shown)."""
        self._command(stamp, 'top_drive/command', 'setpoint', speed, 'rad/s', accepted)

    @guarded
    def wob_command(
        self, stamp: float, wob: float, accepted: bool, header: Header | None = None
    ) -> None:
        """As :meth:`command`, on ``drawworks/command``."""
        self._command(stamp, 'drawworks/command', 'WOB setpoint', wob, 'N', accepted)

    @guarded
    def block_command(
        self, stamp: float, velocity: float, accepted: bool, header: Header | None = None
    ) -> None:
        """As :meth:`command`, on ``drawworks/block_command``."""
        self._command(
            stamp, 'drawworks/block_command', 'block velocity', velocity, 'm/s', accepted
        )

    @guarded
    def metrics(self, stamp: float, values: dict[str, float]) -> None:
        """One point on each ``metrics/<field>`` series (buffered, sent with the scalars)."""
        self._metrics.append((round(float(stamp) * 1e9), dict(values)))

    @guarded
    def diagnostics(self, stamp: float, values: DiagnosticValues) -> None:
        """Numbers as ``diagnostics/<key>`` series, texts as text logs; a non-empty
        ``message`` goes to ``diagnostics/message`` (``level`` is not plotted)."""
        self._rec.set_time(TIMELINE, duration=sim_duration(stamp))
        for entity, archetype in diagnostic_entities(self._rr, values):
            self._log(entity, archetype)

    # --- internals -------------------------------------------------------------------------
    @guarded
    def forecast(self, stamp: float, message: dict) -> None:
        """The bands of a forecast's bit speed and ROP (:mod:`.forecast`)."""
        rr = self._rr
        for entity, times, values in forecast_entities(message):
            column = rr.TimeColumn(TIMELINE, duration=duration_ns(times))
            self._send_columns(entity, column, values.size, rr.Scalars.columns(scalars=values))

    def _command(
        self, stamp: float, entity: str, name: str, value: float, unit: str, accepted: bool
    ) -> None:
        rr, rec = self._rr, self._rec
        rec.set_time(TIMELINE, duration=sim_duration(stamp))
        if accepted:
            self._log(entity, rr.Scalars(float(value)))
            self._log('events/commands', rr.TextLog(f'{name} {value:g} {unit}', level='INFO'))
        else:
            self._log('events/commands', rr.TextLog(f'rejected {value!r} {unit}', level='WARN'))

    def _log(self, entity: str, archetype, static: bool = False) -> None:
        self._rec.log(entity, archetype, static=static)
        if not static:
            self.rows[entity] = self.rows.get(entity, 0) + 1

    def _log_static(self, info: RunInfo) -> None:
        rr = self._rr
        for entity, (_, name, color) in SERIES.items():
            self._log(entity, rr.SeriesLines(names=name, colors=[color]), static=True)
        for entity, (name, color) in (LATERAL_SERIES | METRIC_SERIES).items():
            self._log(entity, rr.SeriesLines(names=name, colors=[color]), static=True)
        self._log(
            'drawworks/command',
            rr.SeriesPoints(names='accepted WOB command (N)', colors=[(230, 230, 230)]),
            static=True,
        )
        self._log(
            'top_drive/command',
            rr.SeriesPoints(names='accepted command (rad/s)', colors=[(230, 230, 230)]),
            static=True,
        )
        for entity, style in self._rig.styles(rr):
            self._log(entity, style, static=True)
        self._log('lateral/gap', rr.BarChart(np.asarray(info.gap), abscissa=self._x), static=True)
        self._log('scene', rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log('scene/borehole', borehole_lines(rr, info, self.exaggeration), static=True)

    def _log_lateral(self, sample: Sample) -> None:
        rr = self._rr
        f = self.exaggeration
        points = np.column_stack([f * sample.lateral_y, f * sample.lateral_z, -self._x])
        contact = np.asarray(sample.contact, dtype=bool)
        radial = np.asarray(sample.radial, dtype=float)
        self._radials.append(radial)
        self._lat_times.append(round(float(sample.time) * 1e9))
        self._lat_values['lateral/max_radial'].append(float(radial.max(initial=0.0)))
        self._lat_values['lateral/contacts'].append(float(contact.sum()))
        self._strings.append(points)
        self._touching.append(points[contact])
        if self._contact is None or not np.array_equal(contact, self._contact):
            self._rec.set_time(TIMELINE, duration=sim_duration(sample.time))
            self._log('events/contact', rr.TextLog(contact_text(self._x, contact), level='INFO'))
        self._contact = contact

    def _send(self) -> None:
        """Send the buffered scalars and 3D scene as columns."""
        rr = self._rr
        if self._rows:
            rows = np.array(self._rows, dtype=float)
            times = rr.TimeColumn(TIMELINE, duration=duration_ns(rows[:, 0]))
            for entity, values in zip(SERIES, rows[:, 1:].T, strict=True):
                self._send_columns(entity, times, len(values), rr.Scalars.columns(scalars=values))
            self._rows.clear()
        if self._lat_times:
            stamps = np.asarray(self._lat_times, dtype='timedelta64[ns]')
            times = rr.TimeColumn(TIMELINE, duration=stamps)
            for entity, values in self._lat_values.items():
                self._send_columns(entity, times, len(values), rr.Scalars.columns(scalars=values))
                values.clear()
            self._send_scene(times)
            self._lat_times.clear()
        for key in dict.fromkeys(k for _, values in self._metrics for k in values):
            rows = [(t, float(values[key])) for t, values in self._metrics if key in values]
            stamps = np.array([t for t, _ in rows], dtype='timedelta64[ns]')
            scalars = rr.Scalars.columns(scalars=[v for _, v in rows])
            self._send_columns(
                f'metrics/{key}', rr.TimeColumn(TIMELINE, duration=stamps), len(rows), scalars
            )
        self._metrics.clear()
        for entity, times, rows, columns in self._rig.columns(rr):
            self._send_columns(entity, times, rows, columns)
        self._last_send = time.monotonic()

    def _send_scene(self, times) -> None:
        """The buffered profiles, string and contact points, one row per lateral sample."""
        rr, n, f = self._rr, len(self._strings), self.exaggeration
        bars = [
            rr.ComponentColumn(descriptor, ArrowBatch(tensor_column(rr, rows, self._tensor)))
            for descriptor, rows in (
                (rr.BarChart.descriptor_values(), np.stack(self._radials)),
                (rr.BarChart.descriptor_abscissa(), np.tile(self._x, (n, 1))),
            )
        ]
        self._send_columns('lateral/radial', times, n, bars)
        string = rr.LineStrips3D.columns(strips=self._strings).partition([1] * n)
        style = rr.LineStrips3D.columns(colors=[(90, 90, 90)] * n, labels=[f'lateral x{f:g}'] * n)
        self._send_columns('scene/string', times, n, [*string, *style])
        counts = [len(p) for p in self._touching]
        points = np.concatenate(self._touching) if n else np.zeros((0, 3))
        touching = rr.Points3D.columns(positions=points).partition(counts)
        style = rr.Points3D.columns(colors=[(220, 30, 30)] * n, radii=[0.01 * f] * n)
        self._send_columns('scene/contacts', times, n, [*touching, *style])
        self._strings.clear()
        self._touching.clear()
        self._radials.clear()

    def _send_columns(self, entity: str, times, rows: int, columns) -> None:
        self._rec.send_columns(entity, [times], columns, strict=True)
        self.rows[entity] = self.rows.get(entity, 0) + rows

    def _tick(self) -> None:
        if len(self._rows) >= self.batch or (
            self._rows and time.monotonic() - self._last_send >= self.flush_interval
        ):
            self._send()
            if self.mode == 'save':
                self._rec.flush(timeout_sec=FLUSH_TIMEOUT)  # raises when the writer failed

    def _finish(self) -> None:
        self._send()
        self._rec.flush()

    def _release(self) -> None:
        rec, self._rec = self._rec, None
        if rec is None:
            return
        if self.error is None:
            rec.disconnect()
        else:
            _FAILED.append(rec)


_ROW = operator.attrgetter('time', *(attr for attr, _, _ in SERIES.values()))


def contact_text(x: np.ndarray, contact: np.ndarray) -> str:
    """A one-line description of which nodes touch the wall."""
    if not contact.any():
        return 'no wall contact'
    where = x[contact]
    return f'wall contact at {contact.sum()} nodes, x = {where.min():.0f} to {where.max():.0f} m'
