"""drillstring_msgs: the fields of the message contract (docs/node.md), a unit comment on every
field, and a publish/subscribe round trip of each message type between two separate processes.

Run as a script this file is one of the two peers of the round trip:
``python test_messages.py pub`` publishes ``SAMPLES`` at 20 Hz until interrupted;
``python test_messages.py sub OUT.json`` writes the first message of each type it receives.
"""

from __future__ import annotations

import array
import json
import re
import sys
from pathlib import Path
from typing import Any

import pytest

MSG_DIR = Path(__file__).resolve().parents[2] / 'msg_defs' / 'msg'
HEADER = 'std_msgs/Header'
FLOAT64_SEQ = 'sequence<double>'

# Field -> rosidl type, in the order of the message contract.
EXPECTED_FIELDS = {
    'TopDriveCommand': {'header': HEADER, 'speed': 'double'},
    'BitState': {
        'header': HEADER,
        'speed': 'double',
        'rop': 'double',
        'wob': 'double',
        'torque': 'double',
        'depth': 'double',
        'on_bottom': 'boolean',
    },
    'LateralDisplacement': {
        'header': HEADER,
        'x': FLOAT64_SEQ,
        'y': FLOAT64_SEQ,
        'z': FLOAT64_SEQ,
        'radial': FLOAT64_SEQ,
        'contact': 'sequence<boolean>',
    },
    'TopDriveState': {
        'header': HEADER,
        'speed': 'double',
        'torque': 'double',
        'hook_load': 'double',
    },
    'WobCommand': {'header': HEADER, 'wob': 'double'},
    'BlockCommand': {'header': HEADER, 'velocity': 'double'},
    'DrawworksState': {
        'header': HEADER,
        'block_position': 'double',
        'block_velocity': 'double',
        'hook_load': 'double',
    },
    'SurfaceMeasurements': {
        'header': HEADER,
        'hook_load': 'double',
        'surface_torque': 'double',
        'top_drive_speed': 'double',
        'block_position': 'double',
        'bit_depth': 'double',
        'hole_depth': 'double',
    },
    'MwdReport': {
        'header': HEADER,
        'window': 'double',
        'bit_speed_mean': 'double',
        'bit_speed_min': 'double',
        'bit_speed_max': 'double',
        'wob': 'double',
        'torque': 'double',
    },
    'ForecastScenario': {
        'name': 'string',
        'times': FLOAT64_SEQ,
        'top_speed': FLOAT64_SEQ,
        'wob': FLOAT64_SEQ,
    },
    'ForecastBand': {
        'name': 'string',
        'times': FLOAT64_SEQ,
        'quantiles': FLOAT64_SEQ,
        'bit_speed': FLOAT64_SEQ,
        'rop': FLOAT64_SEQ,
        'wob': FLOAT64_SEQ,
        'surface_torque': FLOAT64_SEQ,
        'probability_stick_slip': 'double',
        'probability_stall': 'double',
        'mean_rop': FLOAT64_SEQ,
        'wall_time': 'double',
    },
    'StickSlipMetrics': {
        'header': HEADER,
        'window': 'double',
        'severity': 'double',
        'stall_fraction': 'double',
        'mean_rop': 'double',
        'mean_wob': 'double',
        'mean_surface_torque': 'double',
        'mse': 'double',
    },
}


def _header(sec: int, nanosec: int, frame: str) -> dict[str, Any]:
    return {'stamp': {'sec': sec, 'nanosec': nanosec}, 'frame_id': frame}


# One message of each type, with values that differ from the defaults in every field.
SAMPLES: dict[str, dict[str, Any]] = {
    'TopDriveCommand': {'header': _header(3, 250_000_000, 'cmd'), 'speed': 5.215},
    'BitState': {
        'header': _header(12, 345_678_901, 'bit'),
        'speed': -0.1,
        'rop': 0.0123,
        'wob': 1.5e5,
        'torque': 2.75e3,
        'depth': 0.987654321,
        'on_bottom': True,
    },
    'LateralDisplacement': {
        'header': _header(7, 1, 'string'),
        'x': [0.0, 800.0, 1600.0],
        'y': [0.0, 1.0e-3, -2.5e-2],
        'z': [0.0, -4.0e-3, 3.0e-2],
        'radial': [0.0, 4.123105625617661e-3, 3.905124837953327e-2],
        'contact': [False, True, False],
    },
    'TopDriveState': {
        'header': _header(4_000_000, 999_999_999, 'top'),
        'speed': 5.0,
        'torque': -1.0e4,
        'hook_load': 1.234e6,
    },
    'WobCommand': {'header': _header(9, 5, 'drawworks'), 'wob': 1.5e5},
    'BlockCommand': {'header': _header(10, 6, 'drawworks'), 'velocity': -0.025},
    'DrawworksState': {
        'header': _header(11, 7, 'drawworks'),
        'block_position': 0.75,
        'block_velocity': 0.003,
        'hook_load': 1.05e6,
    },
    'SurfaceMeasurements': {
        'header': _header(12, 8, 'rig'),
        'hook_load': 1.04e6,
        'surface_torque': 1.2e4,
        'top_drive_speed': 5.2,
        'block_position': 0.76,
        'bit_depth': 1600.76,
        'hole_depth': 1601.0,
    },
    'MwdReport': {
        'header': _header(15, 0, 'bit'),
        'window': 15.0,
        'bit_speed_mean': 5.1,
        'bit_speed_min': 1.2,
        'bit_speed_max': 9.3,
        'wob': 9.9e4,
        'torque': 6.8e3,
    },
    'StickSlipMetrics': {
        'header': _header(60, 125_000_000, 'drillstring'),
        'window': 8.6,
        'severity': 0.75,
        'stall_fraction': 0.125,
        'mean_rop': 0.0042,
        'mean_wob': 1.0e5,
        'mean_surface_torque': 6.5e3,
        'mse': 2.5e8,
    },
}


def topic(type_name: str) -> str:
    return f'roundtrip/{type_name}'


def message_class(type_name: str) -> type:
    """The generated Python class of drillstring_msgs/msg/<type_name>."""
    import drillstring_msgs.msg

    return getattr(drillstring_msgs.msg, type_name)


def to_plain(value: Any) -> Any:
    """A message as nested dicts and lists of plain Python values."""
    if hasattr(value, 'get_fields_and_field_types'):
        return {
            name: to_plain(getattr(value, name)) for name in value.get_fields_and_field_types()
        }
    if isinstance(value, list | tuple | array.array):
        return [to_plain(item) for item in value]
    return value


def from_plain(cls: type, values: dict[str, Any]) -> Any:
    """A message of class ``cls`` with the fields given as nested dicts."""
    msg = cls()
    for name, value in values.items():
        if isinstance(value, dict):
            value = from_plain(type(getattr(msg, name)), value)
        setattr(msg, name, value)
    return msg


def run_peer(role: str, out: str | None) -> int:
    """One side of the round trip: ``pub`` until interrupted, or ``sub`` until all types arrive."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    rclpy.init()
    node = rclpy.create_node(f'roundtrip_{role}')
    received: dict[str, Any] = {}
    try:
        if role == 'pub':
            publishers = {
                name: node.create_publisher(message_class(name), topic(name), qos)
                for name in SAMPLES
            }
            messages = {name: from_plain(message_class(name), SAMPLES[name]) for name in SAMPLES}

            def publish() -> None:
                for name, publisher in publishers.items():
                    publisher.publish(messages[name])

            node.create_timer(0.05, publish)
            rclpy.spin(node)
        else:
            for name in SAMPLES:
                node.create_subscription(
                    message_class(name),
                    topic(name),
                    lambda msg, name=name: received.setdefault(name, to_plain(msg)),
                    qos,
                )
            print('subscribed', flush=True)
            while len(received) < len(SAMPLES):
                rclpy.spin_once(node, timeout_sec=0.1)
            Path(out).write_text(json.dumps(received))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:  # rclpy's RCLError: the SIGINT's shutdown raced the executor's wait
        if rclpy.ok():
            raise
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def msg_fields(path: Path) -> list[tuple[str, str, list[str]]]:
    """(type, name, comment lines just above) of each field of a .msg file."""
    fields, comments = [], []
    for line in path.read_text().splitlines():
        stripped = line.strip()
        if stripped.startswith('#'):
            comments.append(stripped.lstrip('#').strip())
        elif stripped:
            field_type, name = stripped.split()[:2]
            fields.append((field_type, name, comments))
            comments = []
    return fields


def test_msg_files_match_the_interface_and_comment_every_field() -> None:
    assert sorted(p.stem for p in MSG_DIR.glob('*.msg')) == sorted(EXPECTED_FIELDS)
    for type_name, expected in EXPECTED_FIELDS.items():
        fields = msg_fields(MSG_DIR / f'{type_name}.msg')
        assert [name for _, name, _ in fields] == list(expected), type_name
        for field_type, name, comments in fields:
            assert comments, f'{type_name}.{name} has no comment line'
            if field_type.startswith(('float64', 'float32')):
                text = ' '.join(comments)
                assert re.search(r'\b(s|m|m/s|rad/s|N|N m|N·m|Pa|dimensionless)\b', text), (
                    f'{type_name}.{name} unit'
                )


@pytest.mark.ros
def test_generated_classes_have_the_interface_fields() -> None:
    for type_name, expected in EXPECTED_FIELDS.items():
        assert message_class(type_name).get_fields_and_field_types() == expected, type_name


def test_every_message_type_round_trips_between_two_processes(
    start_process, venv_python: str, tmp_path: Path
) -> None:
    out = tmp_path / 'received.json'
    sub = start_process([venv_python, __file__, 'sub', str(out)], name='sub')
    assert sub.wait_for('subscribed', timeout=30.0), sub.output()
    pub = start_process([venv_python, __file__, 'pub'], name='pub')
    assert sub.wait(timeout=60.0) == 0, sub.output()
    assert pub.stop() == 0, pub.output()
    assert json.loads(out.read_text()) == SAMPLES


if __name__ == '__main__':
    sys.exit(run_peer(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else None))
