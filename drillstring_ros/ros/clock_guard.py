"""The node's ``/clock``: a publisher that exists only while ``publish_clock`` is true, and the
report of any other publisher of the same topic.

Every rig publishes absolute simulated time; two of them on one ``/clock`` make a
``use_sim_time`` node's time jump back and forth. A node that does not publish its clock has
no publisher on the topic, so the graph shows the real owners (docs/node.md, several rigs).
"""

from __future__ import annotations

import threading

from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock

from drillstring_ros.messages import schemas
from drillstring_ros.runtime.diagnostics import OK, WARN, Status

NAME_UNKNOWN = '_NODE_NAME_UNKNOWN_'  # rmw's name of a node not yet discovered
UNKNOWN = '(a node not yet discovered)'


class ClockGuard:
    """The ``/clock`` publisher (while publishing) and the check for other publishers."""

    def __init__(self, node: Node, qos: QoSProfile) -> None:
        self._node = node
        self._qos = qos
        self._topic = node.resolve_topic_name(schemas.CLOCK.node_name)
        self._lock = threading.Lock()
        self._publisher = None
        self._reported = 0  # publishers at the last warning (0: none since the last OK)

    @property
    def on(self) -> bool:
        """Whether the node publishes its clock."""
        return self._publisher is not None

    def set(self, on: bool) -> None:
        """Create (``on``) or destroy the publisher."""
        with self._lock:
            if on and self._publisher is None:
                self._publisher = self._node.create_publisher(
                    Clock, schemas.CLOCK.node_name, self._qos
                )
            elif not on and self._publisher is not None:
                self._node.destroy_publisher(self._publisher)
                self._publisher = None

    def publish(self, msg: Clock | bytes) -> None:
        """Publish ``msg`` (or its CDR) while the clock is on (any thread)."""
        with self._lock:
            if self._publisher is not None:
                self._publisher.publish(msg)

    def wait_for_all_acked(self, timeout: Duration) -> None:
        """Wait up to ``timeout`` for the subscribers to acknowledge what was published."""
        with self._lock:
            publisher = self._publisher
        if publisher is not None:
            publisher.wait_for_all_acked(timeout)

    def others(self) -> list[str]:
        """The other nodes publishing on the clock topic (fully qualified names, sorted; a
        publisher discovered before its node is ``UNKNOWN``)."""
        me = self._node.get_fully_qualified_name()
        names = (
            UNKNOWN
            if info.node_name == NAME_UNKNOWN
            else f'{info.node_namespace.rstrip("/")}/{info.node_name}'
            for info in self._node.get_publishers_info_by_topic(self._topic)
        )
        return sorted(name for name in names if name != me)

    def status(self) -> Status:
        """The ``clock`` status: WARN when the topic has more than one publisher, logged when
        their number grows."""
        others = self.others()
        publishers = ([self._node.get_fully_qualified_name()] if self.on else []) + others
        values = {
            'topic': self._topic,
            'publish_clock': str(self.on),
            'other_publishers': ', '.join(others),
        }
        if len(publishers) < 2:
            self._reported = 0
            message = f'publishing {self._topic}' if self.on else f'not publishing {self._topic}'
            return Status('clock', OK, message, values)
        message = f'{self._topic} has {len(publishers)} publishers: {", ".join(publishers)}'
        if len(publishers) > self._reported:
            self._reported = len(publishers)
            self._node.get_logger().warning(
                f'{message}; use_sim_time nodes see time go back and forth: give all rigs but '
                'one publish_clock:=false, or remap /clock per rig (docs/node.md)'
            )
        return Status('clock', WARN, message, values)
