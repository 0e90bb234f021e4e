"""What the example controller nodes (driller, softtorque) share: QoS, stamps, the process.

A controller runs on the simulation's time: it reacts to each ``top_drive/state`` message
(header.stamp = simulated time) and stamps its commands with the state's stamp, so that it
follows the simulator whatever the real-time factor, and a recording shows which state each
command answers.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import rclpy
from builtin_interfaces.msg import Time
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from drillstring_ros.runtime.usage import EXIT_OK, EXIT_STARTUP, wants_help


class StartupError(RuntimeError):
    """A parameter or file a controller needs is not acceptable; the message says which."""


def command_qos() -> QoSProfile:
    """Reliable, volatile, keep-last 10: the QoS of the simulator's publishers and commands."""
    return QoSProfile(
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
        history=HistoryPolicy.KEEP_LAST,
    )


def seconds(stamp: Time) -> float:
    """A builtin_interfaces/Time as seconds."""
    return stamp.sec + 1e-9 * stamp.nanosec


def run_node(make: Callable[[], Node], argv: list[str] | None = None, usage: str = '') -> int:
    """Init rclpy with ``argv``, spin the node ``make()`` returns until SIGINT/SIGTERM; returns
    the exit code (EXIT_STARTUP with a message when the node cannot start). With ``-h`` or
    ``--help`` it prints ``usage`` and returns 0 without starting anything."""
    args = sys.argv if argv is None else argv
    if wants_help(args):
        print(usage, end='')
        return EXIT_OK
    rclpy.init(args=args)
    node = None
    try:
        try:
            node = make()
        except StartupError as exc:
            print(f'error: {exc}', file=sys.stderr, flush=True)
            return EXIT_STARTUP
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):  # the signal, at any point
        pass
    except RuntimeError:  # rclpy's RCLError: the signal's shutdown raced the executor's wait
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK
