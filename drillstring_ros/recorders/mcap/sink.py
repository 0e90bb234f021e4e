"""MCAP recorder: the published stream as a ROS 2 bag (profile ``ros2``, ``ros2msg``, ``cdr``).

With the samples go the standard views the node publishes (:mod:`~drillstring_ros.recorders.
views`): ``/tf_static`` once at the start, the string's MarkerArray with every lateral profile.

Messages are CDR-encoded without rclpy: those of every sample by the fixed-layout encoders of
:mod:`drillstring_ros.messages.cdr`, commands and diagnostics by ``mcap_ros2``'s dynamic
encoder from our own schema texts. Log and publish times are the stamps the node publishes:
simulation time in ns plus the run's ``stamp_origin`` (0, or the wall-clock start). Channels
carry the names the node publishes under (its namespace) and exist only for what it publishes
(``/clock`` only with ``clock``); diagnostics hold the node's statuses as it publishes them;
received commands are recorded with the sender's header. Chunks are zstd-compressed and
flushed to the file at least every ``flush_interval`` s of wall time, so a killed process
leaves a file readable up to its last flush; ``close()`` writes the summary and indexes. Each
flush ends a chunk: the chunk indexes wait for the summary as encoded records (137 bytes per
chunk, :mod:`drillstring_ros.recorders.mcap.index`), so memory stays flat over long runs.

An existing file is refused unless ``overwrite``, and the file is locked against other
processes until ``close()``: ``open()`` claims it, ``start`` truncates it and writes the header
(see :mod:`drillstring_ros.recorders.output`).
"""

from __future__ import annotations

import math
import os
import stat
import time
from pathlib import Path

import yaml
from mcap_ros2._dynamic import serialize_dynamic

from drillstring_ros.messages import cdr, views
from drillstring_ros.messages import schemas as sc
from drillstring_ros.messages.sample_messages import SampleEncoder
from drillstring_ros.messages.sensors import RigTopics
from drillstring_ros.recorders.guard import GuardedSink, guarded, opening
from drillstring_ros.recorders.mcap.index import PackedChunkIndexes
from drillstring_ros.recorders.mcap.metadata import METADATA_NAME, run_metadata
from drillstring_ros.recorders.mcap.writer import ChunkWriter
from drillstring_ros.recorders.output import OutputFile
from drillstring_ros.stream import DiagnosticValues, Header, RunInfo, Sample

# RMW_DURATION_INFINITE as rosbag2 Jazzy writes it.
INFINITE = {'sec': 9223372036, 'nsec': 854775807}


def qos_yaml(topic: sc.Topic) -> str:
    """``offered_qos_profiles`` of a channel, in rosbag2 Jazzy's YAML (metadata version 9).

    As rosbag2 records a publisher found by discovery: history is not exchanged by DDS
    (``unknown``, depth 0), durations are infinite.
    """
    profile = {
        'history': 'unknown',
        'depth': 0,
        'reliability': 'reliable' if topic.reliable else 'best_effort',
        'durability': 'transient_local' if topic.transient_local else 'volatile',
        'deadline': dict(INFINITE),
        'lifespan': dict(INFINITE),
        'liveliness': 'automatic',
        'liveliness_lease_duration': dict(INFINITE),
        'avoid_ros_namespace_conventions': False,
    }
    return yaml.safe_dump([profile], sort_keys=False).rstrip('\n')


def ros_time(ns: int) -> dict:
    """builtin_interfaces/Time of a time in ns."""
    sec, nanosec = divmod(ns, 1_000_000_000)
    return {'sec': sec, 'nanosec': nanosec}


def format_value(value: float | str) -> str:
    """A diagnostic value as the KeyValue string (floats round-trip exactly)."""
    if isinstance(value, float):
        return repr(value)
    return str(value)


class McapSink(GuardedSink):
    """Records bit/top-drive states, lateral displacements, commands, stick-slip metrics, clock
    and diagnostics.

    ``clock`` writes one ``/clock`` message per sample (as the node publishes it).
    ``overwrite`` allows replacing an existing file. ``open()`` raises when the output is
    refused; after ``start`` ``error`` holds the first I/O failure and nothing more is written.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        overwrite: bool = False,
        clock: bool = True,
        flush_interval: float = 0.5,
        chunk_size: int = 1 << 20,
    ) -> None:
        super().__init__(OutputFile(path, overwrite))
        self.path = Path(path)
        self.label = f'MCAP recorder {self.path}'
        self.clock = clock
        self.flush_interval = flush_interval
        self.chunk_size = chunk_size
        self._file = None
        self._writer: ChunkWriter | None = None
        self.chunk_indexes: PackedChunkIndexes | None = None
        self._channels: dict[str, int] = {}
        self._encoders: dict[str, object] = {}
        self._last_flush = 0.0
        self._encoder = SampleEncoder()
        self._info: RunInfo | None = None
        self._markers: cdr.Markers | None = None
        self._rig: RigTopics | None = None
        self._rotations = views.Rotations()

    @property
    def counts(self) -> dict[str, int]:
        """Messages recorded so far per topic (canonical name)."""
        return {
            t.name: self._writer.count(self._channels[t.name]) if t.name in self._channels else 0
            for t in sc.TOPICS
        }

    # --- sink protocol ---------------------------------------------------------------------
    def start(self, info: RunInfo) -> None:
        """Claim the file (``open()``; raises OSError when refused), truncate it and write
        schemas, channels and the run metadata."""
        self.open()
        self._start(info)

    @opening
    def _start(self, info: RunInfo) -> None:
        self._info = info
        self._encoder = SampleEncoder(info.stamp_origin)
        self._markers = cdr.Markers(info.node_x, info.borehole_radius)
        self._rig = RigTopics.of_run(info)
        self.output.truncate()
        # unbuffered: the writer knows which records reached the file (closed in close())
        self._file = os.fdopen(os.dup(self.output.fd), 'wb', buffering=0)
        self._writer = ChunkWriter(self._file, self.chunk_size, 'zstd')
        self.chunk_indexes = self._writer.chunk_indexes
        self._writer.start(profile='ros2', library=f'drillstring_ros {info.version}')
        for topic in self._topics():
            text = sc.schema_text(topic.msgtype)
            schema_id = self._writer.register_schema(topic.msgtype, 'ros2msg', text.encode())
            self._encoders[topic.name] = serialize_dynamic(topic.msgtype, text)[topic.msgtype]
            self._channels[topic.name] = self._writer.register_channel(
                topic.resolved(info.topic_names),
                'cdr',
                schema_id,
                {'offered_qos_profiles': qos_yaml(topic)},
            )
        self._writer.add_metadata(METADATA_NAME, run_metadata(info))
        if sc.TF_STATIC.name in self._channels:  # latched: once, at the node's time 0
            ns = self._ns(0.0)
            frames = views.static_frames(info.node_x[-1])
            self._encode(sc.TF_STATIC, ns, views.tf_message(ros_time(ns), frames))
        self._flush()

    @guarded
    def write(self, sample: Sample, lateral: bool) -> None:
        """Record one published sample: its messages (:mod:`~drillstring_ros.messages.
        sample_messages`), with a lateral profile the string's shape and the dynamic frames,
        and the rig's topics."""
        out = self._encoder.encode(sample, lateral, self._info.node_x, self.clock)
        ns = out.ns
        self._put(sc.BIT_STATE, ns, out.bit)
        self._put(sc.TOP_DRIVE_STATE, ns, out.top)
        self._rotations.add(sample)
        if out.lateral is not None:
            self._put(sc.LATERAL, ns, out.lateral)
            if sc.TF.name in self._channels:
                frames = self._rotations.frames(sample)
                self._encode(sc.TF, ns, views.tf_message(ros_time(ns), frames))
            if sc.SHAPE.name in self._channels:
                shape = self._markers.encode(ns, sample.lateral_y, sample.lateral_z)
                self._put(sc.SHAPE, ns, shape)
        if out.setpoint is not None:
            self._put(sc.SETPOINT, ns, out.setpoint)
        for topic, data in self._rig.messages(ns, sample):
            self._put(topic, ns, data)
        if out.clock is not None:
            self._put(sc.CLOCK, ns, out.clock)

    @guarded
    def command(
        self, stamp: float, speed: float, accepted: bool, header: Header | None = None
    ) -> None:
        """Record a top-drive command received at simulation time ``stamp`` (s): with the
        sender's ``header`` as it was sent; without (a scripted command), stamped ``stamp`` in
        frame ``top_drive`` (``top_drive/rejected`` when refused)."""
        ns = self._ns(stamp)
        value = float(speed) if isinstance(speed, int | float) else math.nan
        frame = sc.FRAME_TOP_DRIVE if accepted else sc.FRAME_REJECTED
        self._encode(sc.SPEED_CMD, ns, {'header': sent_header(ns, frame, header), 'speed': value})

    @guarded
    def wob_command(
        self, stamp: float, wob: float, accepted: bool, header: Header | None = None
    ) -> None:
        """Record a WOB command (N, accepted or not) received at simulation time ``stamp``
        (s): with the sender's ``header``; without, in frame ``drawworks``
        (``drawworks/rejected`` when refused)."""
        ns = self._ns(stamp)
        frame = sc.FRAME_DRAWWORKS if accepted else sc.FRAME_WOB_REJECTED
        self._encode(sc.WOB_CMD, ns, {'header': sent_header(ns, frame, header), 'wob': float(wob)})

    @guarded
    def block_command(
        self, stamp: float, velocity: float, accepted: bool, header: Header | None = None
    ) -> None:
        """Record a block velocity command (m/s) as :meth:`wob_command` records a WOB."""
        ns = self._ns(stamp)
        frame = sc.FRAME_DRAWWORKS if accepted else sc.FRAME_WOB_REJECTED
        message = {'header': sent_header(ns, frame, header), 'velocity': float(velocity)}
        self._encode(sc.BLOCK_CMD, ns, message)

    @guarded
    def metrics(self, stamp: float, values: dict[str, float]) -> None:
        """Record one drillstring/metrics message (``values``: its fields but the header)."""
        ns = self._ns(stamp)
        message = {k: float(v) for k, v in values.items()}
        self._encode(sc.METRICS, ns, {'header': std_header(ns, sc.FRAME_STRING), **message})

    @guarded
    def diagnostics(self, stamp: float, values: DiagnosticValues) -> None:
        """Record one /diagnostics array. ``level`` (0..3) and ``message`` set the status."""
        ns = self._ns(stamp)
        self._encode(sc.DIAGNOSTICS, ns, diagnostic_array(ns, values, self._info.node_name))

    @guarded
    def forecast(self, stamp: float, message: dict) -> None:
        """Record one drillstring/forecast result of a forecast forked at ``stamp`` (s)."""
        self._encode(sc.FORECAST, self._ns(stamp), message)

    def _finish(self) -> None:
        """The rosbag2 metadata record, then summary and indexes."""
        self._writer.flush()
        self._writer.add_metadata('rosbag2', self._rosbag2_metadata())
        self._writer.finish()
        self._file.flush()

    def _release(self) -> None:
        if self._file is not None:
            if self.error is not None and self._writer is not None:
                self._salvage()
            try:
                self._file.close()
            except OSError:
                pass  # the failure that caused this was recorded already

    def _salvage(self) -> None:
        """After a write failure (disk full): the file cut back to its last whole record, the
        lost chunk written again in small chunks as far as they fit, then summary and footer
        if they fit (else the file stays readable in order up to its last whole chunk)."""
        if not stat.S_ISREG(os.fstat(self._file.fileno()).st_mode):
            return  # a device (/dev/full): nothing to cut back
        self._writer.salvage()
        while True:
            try:
                self._finish()
                return
            except OSError:  # no room for the summary: give back a chunk
                if not self._writer.drop_last_chunk():
                    self._writer.salvage()  # readable in order up to its last whole chunk
                    return

    def _tick(self) -> None:
        if time.monotonic() - self._last_flush >= self.flush_interval:
            self._flush()

    # --- internals -------------------------------------------------------------------------
    def _topics(self) -> list[sc.Topic]:
        """The channels of this recording: what the publisher has."""
        absent = set(self._info.unpublished) | (set() if self.clock else {sc.CLOCK.name})
        return [t for t in sc.TOPICS if t.name not in absent]

    def _ns(self, t: float) -> int:
        """The stamp (ns) of simulation time ``t`` (s)."""
        return self._encoder.ns(t)

    def _encode(self, topic: sc.Topic, ns: int, message: dict) -> None:
        self._put(topic, ns, self._encoders[topic.name](message))

    def _put(self, topic: sc.Topic, ns: int, data: bytes) -> None:
        self._writer.add_message(self._channels[topic.name], ns, data)

    def _flush(self) -> None:
        self._writer.flush()
        self._last_flush = time.monotonic()

    def _rosbag2_metadata(self) -> dict[str, str]:
        total = self._writer.message_count
        first = self._writer.start_time
        duration = self._writer.end_time - first
        info = self._info
        bag = {
            'rosbag2_bagfile_information': {
                'version': 9,
                'storage_identifier': 'mcap',
                'duration': {'nanoseconds': duration},
                'starting_time': {'nanoseconds_since_epoch': first},
                'message_count': total,
                'topics_with_message_count': [
                    {
                        'topic_metadata': {
                            'name': t.resolved(info.topic_names),
                            'type': t.msgtype,
                            'serialization_format': 'cdr',
                            'offered_qos_profiles': yaml.safe_load(qos_yaml(t)),
                            'type_description_hash': '',
                        },
                        'message_count': self.counts[t.name],
                    }
                    for t in self._topics()
                ],
                'compression_format': '',
                'compression_mode': '',
                'relative_file_paths': [self.path.name],
                'files': [
                    {
                        'path': self.path.name,
                        'starting_time': {'nanoseconds_since_epoch': first},
                        'duration': {'nanoseconds': duration},
                        'message_count': total,
                    }
                ],
                'custom_data': {
                    'seed': str(info.seed),
                    'delta': repr(float(info.delta)),
                    'version': info.version,
                },
                'ros_distro': 'jazzy',
            }
        }
        return {'serialized_metadata': yaml.safe_dump(bag, sort_keys=False)}


def std_header(ns: int, frame_id: str) -> dict:
    """std_msgs/Header at time ``ns``."""
    return {'stamp': ros_time(ns), 'frame_id': frame_id}


def sent_header(ns: int, frame_id: str, header: Header | None) -> dict:
    """The std_msgs/Header of a received command: the sender's ``header`` as it was sent;
    without one (a scripted command), time ``ns`` in ``frame_id``."""
    if header is None:
        return std_header(ns, frame_id)
    return {'stamp': {'sec': header.sec, 'nanosec': header.nanosec}, 'frame_id': header.frame_id}


def diagnostic_array(ns: int, values: DiagnosticValues, node: str) -> dict:
    """diagnostic_msgs/DiagnosticArray of the node ``node`` (fully qualified name) from the
    flat ``values`` (:func:`~drillstring_ros.messages.schemas.split_statuses`), as it
    publishes it."""
    statuses = [
        {
            'level': int(fields.pop('level', 0)),
            'name': sc.status_name(node, what),
            'message': str(fields.pop('message', '')),
            'hardware_id': sc.hardware_id(node),
            'values': [{'key': str(k), 'value': format_value(v)} for k, v in fields.items()],
        }
        for what, fields in sc.split_statuses(values).items()
    ]
    return {'header': std_header(ns, ''), 'status': statuses}
