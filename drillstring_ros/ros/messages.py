"""The node's publishers and subscription: QoS, topic names and message filling."""

from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from drillstring_msgs.msg import (
    BitState,
    DrawworksState,
    LateralDisplacement,
    MwdReport,
    StickSlipMetrics,
    SurfaceMeasurements,
    TopDriveCommand,
    TopDriveState,
)
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from drillstring_ros.analysis.metrics import StickSlipMetrics as Figures
from drillstring_ros.messages import schemas
from drillstring_ros.messages.sample_messages import SampleEncoder, stamp_ns
from drillstring_ros.messages.sensors import RigTopics
from drillstring_ros.ros.clock_guard import ClockGuard
from drillstring_ros.runtime.diagnostics import Status
from drillstring_ros.stream import Sample

DEPTH = 10  # keep-last depth of the topics (docs/node.md)
SERVICE_DEPTH = 1000  # requests queued per service: a storm of calls is never dropped


def reliable(depth: int) -> QoSProfile:
    """Reliable, volatile, keep-last QoS (REP-2003 publishers, the command subscription)."""
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
        history=HistoryPolicy.KEEP_LAST,
    )


def stamp(t: float, origin: int = 0) -> Time:
    """A builtin_interfaces/Time for ``t`` seconds after ``origin`` (ns)."""
    sec, nanosec = divmod(stamp_ns(t, origin), 1_000_000_000)
    return Time(sec=int(sec), nanosec=int(nanosec))


class Publishers:
    """The node's telemetry publishers. Stamps are simulation time after ``origin`` (ns)."""

    def __init__(self, node: Node, origin: int = 0) -> None:
        qos = reliable(DEPTH)
        self.origin = origin
        self.bit = node.create_publisher(BitState, schemas.BIT_STATE.node_name, qos)
        self.top = node.create_publisher(TopDriveState, schemas.TOP_DRIVE_STATE.node_name, qos)
        self.setpoint = node.create_publisher(
            TopDriveCommand, schemas.SETPOINT.node_name, reliable(DEPTH)
        )
        self.lateral = node.create_publisher(LateralDisplacement, schemas.LATERAL.node_name, qos)
        self.clock = ClockGuard(node, qos)
        self.diagnostics = node.create_publisher(
            DiagnosticArray, schemas.DIAGNOSTICS.node_name, qos
        )
        self._name = node.get_fully_qualified_name()
        self._clock_topic = node.resolve_topic_name(schemas.CLOCK.node_name)
        self._encoder = SampleEncoder(origin)
        self.rig_topics: RigTopics | None = None  # set by the node once its run is known
        self.rig = {
            topic.name: node.create_publisher(msgtype, topic.node_name, qos)
            for topic, msgtype in (
                (schemas.DRAWWORKS_STATE, DrawworksState),
                (schemas.SURFACE, SurfaceMeasurements),
                (schemas.MWD, MwdReport),
            )
        }

    def topic_names(self) -> dict[str, str]:
        """The canonical name of each published topic -> its resolved name on the graph."""
        topics = (
            (schemas.BIT_STATE, self.bit),
            (schemas.TOP_DRIVE_STATE, self.top),
            (schemas.SETPOINT, self.setpoint),
            (schemas.LATERAL, self.lateral),
            (schemas.DIAGNOSTICS, self.diagnostics),
        )
        names = {topic.name: publisher.topic_name for topic, publisher in topics}
        names |= {name: publisher.topic_name for name, publisher in self.rig.items()}
        return names | {schemas.CLOCK.name: self._clock_topic}

    def sample(self, sample: Sample, lateral: bool, node_positions: np.ndarray) -> int:
        """bit/state, top_drive/state, /clock (when on), top_drive/setpoint when the
        setpoint changed, with ``lateral`` the profile at ``node_positions`` (m from the top)
        and the rig's topics (``rig_topics``); returns their stamp (ns). The messages go out
        as CDR (:mod:`~drillstring_ros.messages.sample_messages`, the bytes the MCAP recorder
        writes): rclpy converts no field."""
        out = self._encoder.encode(sample, lateral, node_positions, self.clock.on)
        if out.clock is not None:
            self.clock.publish(out.clock)
        self.bit.publish(out.bit)
        self.top.publish(out.top)
        if out.setpoint is not None:
            self.setpoint.publish(out.setpoint)
        if out.lateral is not None:
            self.lateral.publish(out.lateral)
        if self.rig_topics is not None:
            for topic, data in self.rig_topics.messages(out.ns, sample):
                self.rig[topic.name].publish(data)
        return out.ns

    def report(self, t: float, statuses: list[Status]) -> None:
        """One /diagnostics message stamped with simulation time ``t`` (s)."""
        msg = DiagnosticArray()
        msg.header.stamp = stamp(t, self.origin)
        msg.status = [
            DiagnosticStatus(
                level=bytes([s.level]),
                name=schemas.status_name(self._name, s.what),
                message=s.message,
                hardware_id=schemas.hardware_id(self._name),
                values=[KeyValue(key=k, value=v) for k, v in s.values.items()],
            )
            for s in statuses
        ]
        self.diagnostics.publish(msg)

    def flush(self, timeout: float) -> None:
        """Wait up to ``timeout`` s for every subscriber to acknowledge what was published."""
        publishers = (
            self.bit,
            self.top,
            self.setpoint,
            self.lateral,
            self.clock,
            self.diagnostics,
            *self.rig.values(),
        )
        for publisher in publishers:
            publisher.wait_for_all_acked(Duration(seconds=timeout))


class MetricsPublisher:
    """drillstring/metrics: the stick-slip figures of the window, stamped with its last sample
    (simulation time after ``origin``, ns)."""

    def __init__(self, node: Node, origin: int = 0) -> None:
        self.origin = origin
        self.publisher = node.create_publisher(
            StickSlipMetrics, schemas.METRICS.node_name, reliable(DEPTH)
        )

    def __call__(self, figures: Figures) -> None:
        msg = StickSlipMetrics(
            window=figures.window,
            severity=figures.severity,
            stall_fraction=figures.stall_fraction,
            mean_rop=figures.mean_rop,
            mean_wob=figures.mean_wob,
            mean_surface_torque=figures.mean_surface_torque,
            mse=figures.mse,
        )
        msg.header.stamp, msg.header.frame_id = (
            stamp(figures.time, self.origin),
            schemas.FRAME_STRING,
        )
        self.publisher.publish(msg)
