"""The ``autodriller`` node: the rig's auto-driller on the ROS graph.

On every ``rig/surface`` message (what the rig's sensors read; header.stamp = simulated time)
it publishes on ``drawworks/block_cmd`` the block velocity of
:class:`drillstring_ros.controllers.autodriller.AutoDriller`, stamped with the measurement's
stamp: from off bottom it tares the weight indicator, lowers the block, tags the bottom (the
hook load drops) and then holds its setpoint. It never reads ``bit/state`` (the ground truth)
nor MWD. A stamp that goes back (a simulator reset) starts the sequence again; a repeated stamp
repeats the last command. Its time is the simulation's (the stamps), whatever ``use_sim_time``.

Parameters (SI units):
- ``config`` (string, read-only): the simulator's configuration file ('' = the defaults), from
  which the gains are tuned (the string's and the drill line's axial stiffness, the bit-rock
  law at the top speed; see the law's module);
- ``mode`` (``wob`` | ``rop`` | ``torque``), ``setpoint`` (N | m/s | N m, default 100 kN),
  ``max_rop`` (m/s, default 0.01): changeable at run time (a refused value leaves the running
  ones and says why in one line);
- ``approach_speed`` (m/s, 0.05), ``approach_time`` (s, 4: the ramp to it), ``tag_wob`` (N,
  10 kN), ``tare_time`` (s, 1), read-only.
"""

from __future__ import annotations

import math

from drillstring_msgs.msg import BlockCommand, SurfaceMeasurements
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from drillstring_ros.config import ConfigError, load_config
from drillstring_ros.controllers.autodriller import (
    AutoDriller,
    Settings,
    line_stiffness,
    settings_problem,
    tuned_settings,
)
from drillstring_ros.messages import schemas
from drillstring_ros.ros.controller import StartupError, command_qos, run_node, seconds

NODE_NAME = 'autodriller'
LIVE = ('mode', 'setpoint', 'max_rop')  # the parameters changeable at run time
FIXED = ('approach_speed', 'approach_time', 'tag_wob', 'tare_time')


class AutoDrillerNode(Node):
    """The auto-driller between ``rig/surface`` and ``drawworks/block_cmd``."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        read_only = ParameterDescriptor(read_only=True)
        path = self.declare_parameter('config', '', read_only).value
        try:
            self.config = load_config(path or None)
        except ConfigError as exc:
            raise StartupError(str(exc)) from None
        defaults = Settings(kp=0.0, ki=0.0)
        values = {
            name: self.declare_parameter(name, getattr(defaults, name)).value for name in LIVE
        }
        for name in FIXED:
            values[name] = self.declare_parameter(name, getattr(defaults, name), read_only).value
        try:
            settings = self._tuned(values)
        except (TypeError, ValueError) as exc:
            raise StartupError(f'parameter {exc}') from None
        self.law = AutoDriller(settings)
        self._last_stamp: float | None = None
        self.add_on_set_parameters_callback(self._on_parameters)
        self._cmd = self.create_publisher(BlockCommand, schemas.BLOCK_CMD.node_name, command_qos())
        self.create_subscription(
            SurfaceMeasurements, schemas.SURFACE.node_name, self._on_surface, command_qos()
        )
        self.get_logger().info(
            f'autodriller: mode {settings.mode}, setpoint {settings.setpoint:g}, max_rop '
            f'{settings.max_rop:g} m/s, kp {settings.kp:.3g}, ki {settings.ki:.3g}'
        )

    def _tuned(self, values: dict) -> Settings:
        """Settings of ``values`` with the gains of their mode; ValueError naming the bad one."""
        for name, value in values.items():
            if name != 'mode' and (isinstance(value, bool) or not isinstance(value, int | float)):
                raise ValueError(f'{name}: expected a number, got {value!r}')
        values = {k: (v if k == 'mode' else float(v)) for k, v in values.items()}
        settings = tuned_settings(self.config, line_stiffness(self.config), **values)
        problem = settings_problem(settings)
        if problem is not None:
            raise ValueError(problem)
        return settings

    def _on_parameters(self, params: list[Parameter]) -> SetParametersResult:
        changed = {p.name: p.value for p in params if p.name in LIVE}
        if not changed:
            return SetParametersResult(successful=True)
        current = {name: getattr(self.law.settings, name) for name in LIVE + FIXED}
        try:
            settings = self._tuned(current | changed)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.law.change(**{name: getattr(settings, name) for name in ('kp', 'ki', *LIVE)})
        return SetParametersResult(successful=True)

    def _on_surface(self, msg: SurfaceMeasurements) -> None:
        t = seconds(msg.header.stamp)
        velocity = self.law.command(t, msg.hook_load, msg.surface_torque)
        if not math.isfinite(velocity):
            return
        cmd = BlockCommand(velocity=float(velocity))
        cmd.header.stamp = msg.header.stamp
        cmd.header.frame_id = schemas.FRAME_DRAWWORKS
        self._cmd.publish(cmd)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``autodriller`` / ``drillstring-autodriller``."""
    return run_node(AutoDrillerNode, argv)


if __name__ == '__main__':
    raise SystemExit(main())
