"""Standard views of the rig on the graph: the static frames on /tf_static, the moving ones
(top-drive and bit rotation, bit depth) on /tf and the string's shape as a
visualization_msgs/MarkerArray, for RViz and Foxglove's 3D panel.

The frames and shapes are those of :mod:`drillstring_ros.messages.views` (which the MCAP
recorder records). /tf_static and /tf need ``tf2_msgs``, which a ROS 2 install has (no wheel on
PyPI): without it the node says so once in its log and publishes no transform.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import MarkerArray

from drillstring_ros.messages import cdr, schemas
from drillstring_ros.messages.views import Frame, Rotations, static_frames
from drillstring_ros.ros.messages import DEPTH, reliable, stamp
from drillstring_ros.stream import Sample

MARKERS = schemas.SHAPE.node_name
TF_STATIC = schemas.TF_STATIC.node_name
TF = schemas.TF.node_name


def transform(stamp, frame: Frame) -> TransformStamped:
    """geometry_msgs/TransformStamped of ``frame`` at ``stamp``."""
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, frame.parent, frame.child
    t.transform.translation.x = float(frame.x)
    q = t.transform.rotation
    q.x, q.y, q.z, q.w = frame.rotation
    return t


def static_transforms(stamp, length: float) -> list[TransformStamped]:
    """rig -> drillstring, drillstring -> top_drive and -> bit (``length`` m down the string)."""
    return [transform(stamp, frame) for frame in static_frames(length)]


class Views:
    """The /tf_static and marker publishers of a node; ``length`` (m) places the bit."""

    def __init__(self, node: Node, stamp, length: float) -> None:
        qos = QoSProfile(
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
            history=HistoryPolicy.KEEP_LAST,
        )
        self.markers = node.create_publisher(MarkerArray, MARKERS, qos)
        self._markers: cdr.Markers | None = None
        self._geometry: tuple[np.ndarray, float] | None = None
        self.tf = None
        self.moving = None
        self.rotations = Rotations()
        try:
            from tf2_msgs.msg import TFMessage
        except ImportError:
            node.get_logger().info(
                'tf2_msgs is not installed: no /tf_static nor /tf (the frames rig, drillstring, '
                'top_drive, bit and their rotors); a ROS 2 install has it'
            )
            return
        self._message = TFMessage
        self.tf = node.create_publisher(TFMessage, TF_STATIC, qos)
        self.tf.publish(TFMessage(transforms=static_transforms(stamp, length)))
        self.moving = node.create_publisher(TFMessage, TF, reliable(DEPTH))

    def topic_names(self) -> dict[str, str]:
        """The canonical name of each published view -> its resolved name."""
        names = {schemas.SHAPE.name: self.markers.topic_name}
        if self.tf is not None:
            names[schemas.TF_STATIC.name] = self.tf.topic_name
            names[schemas.TF.name] = self.moving.topic_name
        return names

    @property
    def unpublished(self) -> tuple[str, ...]:
        """Canonical names of the views without a publisher (no tf2_msgs: /tf_static)."""
        return () if self.tf is not None else (schemas.TF_STATIC.name, schemas.TF.name)

    def sample(self, ns: int, sample: Sample, lateral: bool) -> None:
        """Every published sample (stamped ``ns``): the rotors' angles advance; at a lateral
        sample their frames go out on /tf."""
        self.rotations.add(sample)
        if lateral and self.moving is not None:
            at = stamp(0.0, ns)
            frames = self.rotations.frames(sample)
            self.moving.publish(self._message(transforms=[transform(at, f) for f in frames]))

    def lateral(self, ns: int, sample: Sample, node_x: np.ndarray, borehole_radius: float) -> None:
        """The string's shape at a lateral sample stamped ``ns`` (nodes at ``node_x``, m from
        the top), as the CDR of :class:`~drillstring_ros.messages.cdr.Markers` (the messages
        of :func:`~drillstring_ros.messages.views.string_shapes`; a new template when the string
        or the borehole changed)."""
        kept = self._geometry
        if kept is None or kept[0] is not node_x or kept[1] != borehole_radius:
            self._markers = cdr.Markers(node_x, borehole_radius)
            self._geometry = (node_x, borehole_radius)
        self.markers.publish(self._markers.encode(ns, sample.lateral_y, sample.lateral_z))
