"""Subscriptions that the stepping thread takes from itself, once per control period.

The command topics are in a callback group that no executor serves, so no executor wakes, takes
or dispatches per message: :meth:`Intake.poll` takes what the middleware holds (at most the
subscription's keep-last depth, the newest messages) at the start of every control period and
hands each message, in order of arrival, to its handler. The cost of the commands is then bounded
by depth x publish_rate whatever the clients send, and it is paid in the stepping thread, which
never waits on another thread for the interpreter lock to take them.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.subscription import Subscription


class Intake:
    """The polled subscriptions of a node (see the module docstring)."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self.group = MutuallyExclusiveCallbackGroup()
        self._taken: list[tuple[Subscription, Callable[[Any], None], int]] = []

    def subscribe(
        self, msg_type: Any, topic: str, handler: Callable[[Any], None], qos: QoSProfile
    ) -> Subscription:
        """A subscription whose messages go to ``handler`` when :meth:`poll` takes them."""
        sub = self._node.create_subscription(
            msg_type, topic, handler, qos, callback_group=self.group
        )
        self._taken.append((sub, handler, qos.depth))
        return sub

    def poll(self) -> None:
        """Take every message held (at most the depth of each subscription) and handle it."""
        for sub, handler, depth in self._taken:
            for _ in range(depth):
                try:
                    with sub.handle:
                        taken = sub.handle.take_message(sub.msg_type, sub.raw)
                except InvalidHandle:  # the node is being destroyed
                    return
                if taken is None:
                    break
                handler(taken[0])
