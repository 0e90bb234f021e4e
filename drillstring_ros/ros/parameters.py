"""The node's ROS parameters: the table of :mod:`drillstring_ros.runtime.options` declared
on a node, with descriptors (type, range, read-only) and the callbacks that check every set."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from drillstring_ros.config import ConfigError
from drillstring_ros.runtime.options import (
    BY_NAME,
    RESET,
    SPECS,
    ParamSpec,
    build_config,
    check,
    check_one,
    coerce,
    config_defaults,
)

KINDS = {
    float: ParameterType.PARAMETER_DOUBLE,
    int: ParameterType.PARAMETER_INTEGER,
    bool: ParameterType.PARAMETER_BOOL,
    str: ParameterType.PARAMETER_STRING,
}
# Declared by rclpy itself on every node.
RCLPY_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})
# The node is the clock: it runs on the wall clock, never on /clock.
WALL_CLOCK = (
    'use_sim_time: the simulator publishes /clock and runs on the wall clock; it is false '
    'and fixed'
)


class StartupError(Exception):
    """The node cannot start (bad parameter, configuration or recorder); one-line message."""


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The ROS descriptor of a parameter: type, description, range, read-only."""
    text = spec.description
    if spec.applies == RESET:
        text += ' Takes effect at the next ~/reset.'
    d = ParameterDescriptor(
        name=spec.name, type=KINDS[spec.kind], description=text, read_only=spec.read_only
    )
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    if spec.kind is float and spec.low is not None:
        d.floating_point_range = [
            FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high), step=0.0)
        ]
    if spec.kind is int and spec.low is not None:
        d.integer_range = [IntegerRange(from_value=spec.low, to_value=spec.high, step=0)]
    return d


class ParameterTable:
    """The parameters of ``node``: declared from the table, the overrides of the command line
    and params files coerced and checked first; every later set is checked as a whole and
    handed to ``on_change`` (a dict of the new values) once accepted."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.on_change: Callable[[dict[str, Any]], None] = lambda values: None
        self.values = self._declare_all()
        try:
            check(self.values)
        except ValueError as exc:
            raise StartupError(f'parameter {exc}') from None
        node.add_pre_set_parameters_callback(self._pre_set)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def _declare_all(self) -> dict[str, Any]:
        overrides = self.node._parameter_overrides  # rclpy keeps the --ros-args values here
        if 'use_sim_time' in overrides and overrides['use_sim_time'].value is not False:
            raise StartupError(f'parameter {WALL_CLOCK}')
        unknown = sorted(set(overrides) - set(BY_NAME) - RCLPY_PARAMETERS)
        if unknown:
            self.node.get_logger().warning(
                f'unknown parameter{"s" if len(unknown) > 1 else ""} {", ".join(unknown)} '
                f'ignored; the parameters are: {", ".join(BY_NAME)}'
            )
        for spec in SPECS:
            if spec.name in overrides:
                try:
                    value = coerce(spec, overrides[spec.name].value)
                    check_one(spec, value)
                except ValueError as exc:
                    raise StartupError(f'parameter {exc}') from None
                overrides[spec.name] = Parameter(spec.name, value=value)
        values: dict[str, Any] = {}
        config_file = SPECS[0]
        values[config_file.name] = self._declare(config_file, config_file.default)
        try:
            base = build_config({'config_file': values['config_file']})
        except ConfigError as exc:
            raise StartupError(f'configuration error: {exc}') from None
        from_config = config_defaults(base)
        for spec in SPECS[1:]:
            default = from_config[spec.name] if spec.default is None else spec.default
            values[spec.name] = self._declare(spec, default)
        return values

    def _declare(self, spec: ParamSpec, default: Any) -> Any:
        try:
            return self.node.declare_parameter(spec.name, default, descriptor(spec)).value
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            raise StartupError(f'parameter {spec.name}: {exc}') from None

    def _pre_set(self, params: list[Parameter]) -> list[Parameter]:
        out = []
        for p in params:
            spec = BY_NAME.get(p.name)
            if spec is not None:
                try:
                    p = Parameter(p.name, value=coerce(spec, p.value))
                except ValueError:
                    pass  # the type check of the descriptor refuses it with its reason
            out.append(p)
        return out

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        if any(p.name == 'use_sim_time' for p in params):
            return SetParametersResult(successful=False, reason=WALL_CLOCK)
        values = dict(self.values)
        mine = [p for p in params if p.name in BY_NAME]
        for p in mine:
            values[p.name] = p.value
        configured = any(BY_NAME[p.name].config_key is not None for p in mine)
        try:
            check(values, config=configured)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _post_set(self, params: list[Parameter]) -> None:
        changed = {p.name: p.value for p in params if p.name in BY_NAME}
        self.values.update(changed)
        for name, value in changed.items():
            if BY_NAME[name].applies == RESET:
                self.node.get_logger().info(f'{name} = {value}: applies at the next reset')
        self.on_change(changed)
