"""An MCAP recording back into the sink stream (RunInfo + events), for ``drillstring replay``.

Messages are decoded by ``mcap_ros2`` from the schemas in the file. Messages sharing a stamp
form one sample (bit/state + top_drive/state, with drillstring/lateral and drawworks/state when
present). A file
without summary (a killed recorder) is read sequentially up to its last complete record.
Recordings made by other tools (``ros2 bag record``) work too: without our metadata record the
geometry comes from the default configuration and the node positions from the first lateral
message; without ``/top_drive/setpoint`` the setpoint follows the accepted commands.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory

from drillstring_ros.messages import schemas as sc
from drillstring_ros.recorders.mcap.metadata import METADATA_NAME, run_info_from_metadata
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
    speed_refusal,
    wob_refusal,
)
from drillstring_ros.version import __version__

SAMPLE_TOPICS = (
    sc.BIT_STATE.name,
    sc.TOP_DRIVE_STATE.name,
    sc.LATERAL.name,
    sc.DRAWWORKS_STATE.name,
)
# What reading into the cut-off tail of a file without summary raises.
TRUNCATION = (McapError, EOFError, struct.error, ValueError)


class McapSource:
    """Reads one MCAP file. ``info`` is known after construction; ``events()`` streams."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise ValueError(f'{self.path}: no such MCAP file')
        self.truncated = False
        self.complete = self._has_summary()
        metadata = self._metadata()
        if METADATA_NAME in metadata:
            self.info = run_info_from_metadata(metadata[METADATA_NAME])
        else:
            self.info = self._foreign_info()

    # --- reading ---------------------------------------------------------------------------
    def _has_summary(self) -> bool:
        with self.path.open('rb') as f:
            head = f.read(8)
            if head != b'\x89MCAP0\r\n':
                raise ValueError(f'{self.path}: not an MCAP file')
            f.seek(0)
            try:
                return make_reader(f).get_summary() is not None
            except TRUNCATION:
                return False

    def _metadata(self) -> dict[str, dict[str, str]]:
        found: dict[str, dict[str, str]] = {}
        with self.path.open('rb') as f:
            reader = make_reader(f) if self.complete else NonSeekingReader(f)
            try:
                for record in reader.iter_metadata():
                    found[record.name] = dict(record.metadata)
            except TRUNCATION:
                if self.complete:
                    raise
                self.truncated = True
        return found

    def messages(self) -> Iterator[tuple[str, int, object]]:
        """(topic, log time ns, decoded message) in log-time order."""
        with self.path.open('rb') as f:
            factories = [DecoderFactory()]
            if self.complete:
                reader = make_reader(f, decoder_factories=factories)
                decoded = reader.iter_decoded_messages(log_time_order=True)
            else:
                reader = NonSeekingReader(f, decoder_factories=factories)
                decoded = reader.iter_decoded_messages(log_time_order=False)
            try:
                for _, channel, message, ros in decoded:
                    yield channel.topic, message.log_time, ros
            except TRUNCATION:
                if self.complete:
                    raise
                self.truncated = True

    def _foreign_info(self) -> RunInfo:
        from drillstring_ros.config import config_to_dict, load_config

        config = config_to_dict(load_config())
        x = next(
            (np.array(m.x, dtype=float) for t, _, m in self.messages() if t == sc.LATERAL.name),
            np.zeros(0),
        )
        radius = 0.5 * float(config['geometry']['borehole_diameter'])
        return RunInfo(
            config=config,
            seed=int(config['uncertainty']['seed']),
            delta=float(config['uncertainty']['delta']),
            realization=0,
            version=__version__,
            node_x=x,
            gap=radius - outer_radius_at(config, x),
            borehole_radius=radius,
            publish_rate=0.0,
            lateral_rate=0.0,
        )

    # --- the stream ------------------------------------------------------------------------
    def events(self) -> Iterator[Event]:
        """Samples, commands, metrics and diagnostics as the live sinks received them."""
        n = len(self.info.node_x)
        zeros = np.zeros(n)
        setpoint = float(self.info.config.get('operation', {}).get('top_speed', 0.0))
        recorded_setpoint = False
        group: dict[str, object] = {}
        group_ns: int | None = None
        canonical = {name: topic for topic, name in self.info.topic_names.items()}

        def flush() -> Iterator[Event]:
            bit, top = group.get(sc.BIT_STATE.name), group.get(sc.TOP_DRIVE_STATE.name)
            lateral = group.get(sc.LATERAL.name)
            drawworks = group.get(sc.DRAWWORKS_STATE.name)
            if bit is not None and top is not None:
                yield Published(
                    sample(group_ns, (bit, top, lateral), setpoint, zeros, drawworks),
                    lateral is not None,
                )

        operation = self.info.config.get('operation', {})
        limit = float(operation.get('max_top_speed', math.inf))
        max_wob = float(operation.get('max_wob', math.inf))
        for name, log_ns, msg in self.messages():
            topic = canonical.get(name, name)
            ns = log_ns - self.info.stamp_origin
            if group_ns is not None and ns != group_ns:
                yield from flush()
                group = {}
            group_ns = ns
            if topic == sc.SETPOINT.name:
                setpoint = float(msg.speed)
                recorded_setpoint = True
            elif topic == sc.SPEED_CMD.name:
                speed = float(msg.speed)
                frame = msg.header.frame_id
                accepted = frame != sc.FRAME_REJECTED and not speed_refusal(speed, limit)
                if accepted and not recorded_setpoint:
                    setpoint = speed
                sent = Header(msg.header.stamp.sec, msg.header.stamp.nanosec, frame)
                yield Command(ns * 1e-9, speed, accepted, sent)
            elif topic == sc.WOB_CMD.name:
                wob, frame = float(msg.wob), msg.header.frame_id
                accepted = frame != sc.FRAME_WOB_REJECTED and not wob_refusal(
                    wob, max_wob, self.info.buckling_wob
                )
                sent = Header(msg.header.stamp.sec, msg.header.stamp.nanosec, frame)
                yield WobCommand(ns * 1e-9, wob, accepted, sent)
            elif topic == sc.BLOCK_CMD.name:
                frame = msg.header.frame_id
                sent = Header(msg.header.stamp.sec, msg.header.stamp.nanosec, frame)
                accepted = frame != sc.FRAME_WOB_REJECTED
                yield BlockCommand(ns * 1e-9, float(msg.velocity), accepted, sent)
            elif topic == sc.METRICS.name:
                yield Metrics(ns * 1e-9, {k: float(getattr(msg, k)) for k in METRIC_FIELDS})
            elif topic == sc.DIAGNOSTICS.name:
                yield Diagnostics(ns * 1e-9, flat_diagnostics(msg))
            elif topic in SAMPLE_TOPICS:
                group[topic] = msg
        if group_ns is not None:
            yield from flush()


def flat_diagnostics(msg) -> dict[str, float | str]:
    """The flat record (``schemas.split_statuses``) of a DiagnosticArray: a status named
    ``node: what`` under ``what``."""
    values: dict[str, float | str] = {}
    for status in msg.status:
        what = status.name.rpartition(': ')[2] or sc.STATUSES[0]
        level = status.level
        fields = {kv.key: kv.value for kv in status.values}
        fields['level'] = int.from_bytes(level, 'little') if isinstance(level, bytes) else level
        fields['message'] = status.message
        values.update({sc.flat_key(what, k): v for k, v in fields.items()})
    return values


def sample(ns: int, states: tuple, setpoint: float, zeros: np.ndarray, drawworks=None) -> Sample:
    """A Sample from the messages of one stamp: ``states`` bit/state, top_drive/state and
    drillstring/lateral (lateral fields zero without one), the block's from drawworks/state
    (zero without one)."""
    bit, top, lateral = states
    if lateral is not None:
        y, z = np.array(lateral.y, dtype=float), np.array(lateral.z, dtype=float)
        radial, contact = np.array(lateral.radial, dtype=float), np.array(lateral.contact, bool)
    else:
        y = z = radial = zeros
        contact = zeros.astype(bool)
    return Sample(
        time=ns * 1e-9,
        bit_speed=float(bit.speed),
        rop=float(bit.rop),
        wob=float(bit.wob),
        torque=float(bit.torque),
        depth=float(bit.depth),
        on_bottom=bool(bit.on_bottom),
        top_speed=float(top.speed),
        top_setpoint=setpoint,
        top_torque=float(top.torque),
        hook_load=float(top.hook_load),
        lateral_y=y,
        lateral_z=z,
        radial=radial,
        contact=contact,
        iterations=0,
        block_position=0.0 if drawworks is None else float(drawworks.block_position),
        block_velocity=0.0 if drawworks is None else float(drawworks.block_velocity),
    )


def outer_radius_at(config: dict, x: np.ndarray) -> np.ndarray:
    """Outer radius (m) of the section at each position x (m from the top)."""
    ends, radii, top = [], [], 0.0
    for section in config['geometry']['sections']:
        top += float(section['length'])
        ends.append(top)
        radii.append(0.5 * float(section['outer_diameter']))
    index = np.minimum(np.searchsorted(np.array(ends), x, side='left'), len(radii) - 1)
    return np.array(radii)[index]
