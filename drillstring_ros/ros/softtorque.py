"""The ``softtorque`` example node: torque-feedback stick-slip mitigation on the ROS graph.

On every ``top_drive/state`` message (speed, torque; header.stamp = simulated time) it
publishes on ``top_drive/speed_cmd`` the setpoint ``nominal - HP(T_s) / Z`` of
:class:`drillstring_ros.controllers.softtorque.SoftTorque`, stamped with the state's stamp; the
high-pass advances by the stamp difference of successive states. ``T_s`` is the string torque:
the state's torque with the kinematic drive; with ``top_drive.model: pi`` in ``config``, whose
state reports the motor torque, the torque less the rotor's inertia torque ``J dw/dt`` (J =
``top_drive.inertia``, dw/dt the speed's difference between successive states). A repeated
stamp repeats the last command; a stamp that goes back (a simulator reset) restarts the filter.

Parameters (SI units):
- ``config`` (string): the simulator's configuration file ('' = the defaults), from which the
  drill pipe's impedance Z, the first torsional frequency, the speed limit and the top drive
  (model, inertia) are derived: give the file the simulator runs;
- ``nominal`` (double, rad/s): the mean speed setpoint (default operation.top_speed);
- ``corner`` (double, rad/s): corner of the high-pass (0 = the default, a third of the first
  torsional frequency);
- ``enabled`` (bool, default true): false publishes ``nominal`` unchanged and stops the
  filter; switchable at run time (switching on restarts the filter from zero, so the
  correction starts from zero).
"""

from __future__ import annotations

import math

from drillstring_msgs.msg import TopDriveCommand, TopDriveState
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from drillstring_ros.config import ConfigError, load_config
from drillstring_ros.controllers.softtorque import SoftTorque, StampedSoftTorque
from drillstring_ros.messages import schemas
from drillstring_ros.ros.controller import StartupError, command_qos, run_node, seconds
from drillstring_ros.runtime.usage import controller_usage
from drillstring_ros.stream import speed_refusal

NODE_NAME = 'softtorque'


class SoftTorqueNode(Node):
    """The SoftTorque law between ``top_drive/state`` and ``top_drive/speed_cmd``."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        path = self.declare_parameter(
            'config', '', ParameterDescriptor(description='configuration file', read_only=True)
        ).value
        try:
            cfg = load_config(path or None)
        except ConfigError as exc:
            raise StartupError(str(exc)) from None
        self.config = cfg
        nominal = self.declare_parameter('nominal', cfg.operation.top_speed).value
        corner = self.declare_parameter(
            'corner', 0.0, ParameterDescriptor(description='rad/s, 0 = derived', read_only=True)
        ).value
        enabled = bool(self.declare_parameter('enabled', True).value)
        problem = self._check_nominal(nominal)
        if problem:
            raise StartupError(problem)
        if not (math.isfinite(corner) and corner >= 0.0):
            raise StartupError(f'parameter corner: must be finite and >= 0 rad/s, got {corner}')
        self.law = StampedSoftTorque(SoftTorque.from_config(cfg, corner or None), nominal, enabled)
        self.add_on_set_parameters_callback(self._on_parameters)
        self._cmd = self.create_publisher(TopDriveCommand, 'top_drive/speed_cmd', command_qos())
        self.create_subscription(TopDriveState, 'top_drive/state', self._on_state, command_qos())
        law = self.law.law
        self.get_logger().info(
            f'softtorque: Z = {law.impedance:.1f} N m s/rad, corner '
            f'{law.corner:.4f} rad/s, {cfg.top_drive.model} drive (inertia torque of '
            f'{law.string_torque.inertia:g} kg m^2 removed), nominal {self.law.nominal} rad/s, '
            f'{"enabled" if enabled else "disabled"}'
        )

    def _check_nominal(self, value) -> str:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return f'parameter nominal: expected a number of rad/s, got {value!r}'
        reason = speed_refusal(value, self.config.operation.max_top_speed)
        return f'parameter nominal: {reason}' if reason else ''

    def _on_parameters(self, params: list[Parameter]) -> SetParametersResult:
        for p in params:
            if p.name == 'nominal':
                problem = self._check_nominal(p.value)
                if problem:
                    return SetParametersResult(successful=False, reason=problem)
            if p.name == 'enabled' and p.type_ != Parameter.Type.BOOL:
                return SetParametersResult(successful=False, reason='enabled: expected a bool')
        for p in params:
            if p.name == 'nominal':
                self.law.nominal = float(p.value)
            elif p.name == 'enabled':
                self.law.enable(p.value)
        return SetParametersResult(successful=True)

    def _on_state(self, msg: TopDriveState) -> None:
        speed = self.law.command(seconds(msg.header.stamp), msg.torque, msg.speed)
        cmd = TopDriveCommand(speed=speed)
        cmd.header.stamp = msg.header.stamp
        cmd.header.frame_id = schemas.FRAME_TOP_DRIVE
        self._cmd.publish(cmd)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``softtorque`` / ``drillstring-softtorque``."""
    return run_node(SoftTorqueNode, argv, controller_usage('drillstring-softtorque', __doc__))


if __name__ == '__main__':
    raise SystemExit(main())
