"""Standard views of the rig on the graph: the static frames on /tf_static and the string's
shape as a visualization_msgs/MarkerArray, for RViz and Foxglove's 3D panel.

The frames and shapes are those of :mod:`drillstring_ros.recorders.views` (which the MCAP
recorder records). /tf_static needs ``tf2_msgs``, which a ROS 2 install has (no wheel on PyPI):
without it the node says so once in its log and publishes no transform.
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point, TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from drillstring_ros.recorders import schemas
from drillstring_ros.recorders.views import Frame, Shape, static_frames, string_shapes
from drillstring_ros.stream import Sample

MARKERS = schemas.SHAPE.node_name
TF_STATIC = schemas.TF_STATIC.node_name


def transform(stamp, frame: Frame) -> TransformStamped:
    """geometry_msgs/TransformStamped of ``frame`` at ``stamp``."""
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, frame.parent, frame.child
    t.transform.translation.x = frame.x
    q = t.transform.rotation
    q.x, q.y, q.z, q.w = frame.rotation
    return t


def static_transforms(stamp, length: float) -> list[TransformStamped]:
    """rig -> drillstring, drillstring -> top_drive and -> bit (``length`` m down the string)."""
    return [transform(stamp, frame) for frame in static_frames(length)]


def marker(stamp, shape: Shape) -> Marker:
    """visualization_msgs/Marker of ``shape`` at ``stamp`` in the ``drillstring`` frame."""
    m = Marker(ns=shape.ns, id=0, type=shape.type, action=Marker.ADD)
    m.header.stamp, m.header.frame_id = stamp, schemas.FRAME_STRING
    m.pose.position.x = shape.position_x
    q = m.pose.orientation
    q.x, q.y, q.z, q.w = shape.orientation
    m.scale.x, m.scale.y, m.scale.z = shape.scale
    m.color = ColorRGBA(r=shape.color[0], g=shape.color[1], b=shape.color[2], a=shape.color[3])
    m.points = [Point(x=x, y=y, z=z) for x, y, z in shape.points.tolist()]
    return m


def string_markers(
    stamp, sample: Sample, node_x: np.ndarray, borehole_radius: float
) -> MarkerArray:
    """The string (line strip through its nodes, m, true scale) and the borehole (a cylinder of
    ``borehole_radius`` m around x) in the ``drillstring`` frame."""
    shapes = string_shapes(node_x, sample.lateral_y, sample.lateral_z, borehole_radius)
    return MarkerArray(markers=[marker(stamp, shape) for shape in shapes])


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
        self.tf = None
        try:
            from tf2_msgs.msg import TFMessage
        except ImportError:
            node.get_logger().info(
                'tf2_msgs is not installed: no /tf_static (the frames rig, drillstring, '
                'top_drive, bit); a ROS 2 install has it'
            )
            return
        self.tf = node.create_publisher(TFMessage, TF_STATIC, qos)
        self.tf.publish(TFMessage(transforms=static_transforms(stamp, length)))

    def topic_names(self) -> dict[str, str]:
        """The canonical name of each published view -> its resolved name."""
        names = {schemas.SHAPE.name: self.markers.topic_name}
        if self.tf is not None:
            names[schemas.TF_STATIC.name] = self.tf.topic_name
        return names

    @property
    def unpublished(self) -> tuple[str, ...]:
        """Canonical names of the views without a publisher (no tf2_msgs: /tf_static)."""
        return () if self.tf is not None else (schemas.TF_STATIC.name,)

    def lateral(self, stamp, sample: Sample, node_x: np.ndarray, borehole_radius: float) -> None:
        """The string's shape at a lateral sample (nodes at ``node_x``, m from the top)."""
        self.markers.publish(string_markers(stamp, sample, node_x, borehole_radius))
