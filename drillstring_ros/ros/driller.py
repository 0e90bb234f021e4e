"""The ``driller`` example node: plays a schedule of top-speed, WOB and block setpoints
(:mod:`drillstring_ros.controllers.driller` holds the schedule file's format and its values).

On every ``top_drive/state`` message the node publishes the schedule's values at the message's
stamp on ``top_drive/speed_cmd`` (TopDriveCommand), ``drawworks/wob_cmd`` (WobCommand) and
``drawworks/block_cmd`` (BlockCommand, m/s, positive lowers), stamped with the state's stamp.

Parameters: ``schedule`` (path of the YAML file, required).
"""

from __future__ import annotations

from drillstring_msgs.msg import BlockCommand, TopDriveCommand, TopDriveState, WobCommand
from rclpy.node import Node

from drillstring_ros.controllers.driller import ScheduleError, load_schedule
from drillstring_ros.messages import schemas
from drillstring_ros.ros.controller import StartupError, command_qos, run_node, seconds
from drillstring_ros.runtime.usage import controller_usage

NODE_NAME = 'driller'


class Driller(Node):
    """Publishes the schedule's setpoints at the stamp of every top-drive state."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        path = self.declare_parameter('schedule', '').value
        if not path:
            raise StartupError('parameter schedule: the path of a schedule YAML file is needed')
        try:
            self.schedule = load_schedule(path)
        except ScheduleError as exc:
            raise StartupError(str(exc)) from None
        self._speed = self.create_publisher(TopDriveCommand, 'top_drive/speed_cmd', command_qos())
        self._wob = self.create_publisher(WobCommand, 'drawworks/wob_cmd', command_qos())
        self._block = self.create_publisher(BlockCommand, 'drawworks/block_cmd', command_qos())
        self.create_subscription(TopDriveState, 'top_drive/state', self._on_state, command_qos())
        self.get_logger().info(f'driller: playing {path} ({self.schedule.steps} steps)')

    def _on_state(self, msg: TopDriveState) -> None:
        values = self.schedule.at(seconds(msg.header.stamp))
        if 'top_speed' in values:
            cmd = TopDriveCommand(speed=values['top_speed'])
            cmd.header.stamp = msg.header.stamp
            cmd.header.frame_id = schemas.FRAME_TOP_DRIVE
            self._speed.publish(cmd)
        if 'wob' in values:
            wob = WobCommand(wob=values['wob'])
            wob.header.stamp = msg.header.stamp
            wob.header.frame_id = schemas.FRAME_DRAWWORKS
            self._wob.publish(wob)
        if 'block_velocity' in values:
            block = BlockCommand(velocity=values['block_velocity'])
            block.header.stamp = msg.header.stamp
            block.header.frame_id = schemas.FRAME_DRAWWORKS
            self._block.publish(block)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``driller`` / ``drillstring-driller``."""
    return run_node(Driller, argv, controller_usage('drillstring-driller', __doc__))


if __name__ == '__main__':
    raise SystemExit(main())
