"""WobCommand and StickSlipMetrics in MCAP: written from the bundled schema texts, read back
by rosbags (a reader that builds its types from msg_defs/msg, not from our schemas)."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip('mcap')
pytest.importorskip('mcap_ros2')
pytest.importorskip('rosbags')

from mcap.writer import Writer  # noqa: E402
from mcap_ros2._dynamic import serialize_dynamic  # noqa: E402
from msg_types import drillstring_typestore  # noqa: E402
from rosbags.rosbag2.storage_mcap import McapReader  # noqa: E402

from drillstring_ros.messages import schemas as sc  # noqa: E402

MESSAGES = {
    sc.WOB_CMD: {
        'header': {'stamp': {'sec': 3, 'nanosec': 5}, 'frame_id': 'drawworks'},
        'wob': 1.5e5,
    },
    sc.METRICS: {
        'header': {'stamp': {'sec': 60, 'nanosec': 0}, 'frame_id': 'drillstring'},
        'window': 8.64,
        'severity': 0.6,
        'stall_fraction': 0.0,
        'mean_rop': 2.5e-3,
        'mean_wob': 1.0e5,
        'mean_surface_torque': 6.1e3,
        'mse': 1.57e8,
    },
}


def test_control_messages_round_trip_through_mcap(tmp_path: Path) -> None:
    path = tmp_path / 'controls.mcap'
    with open(path, 'wb') as f:
        writer = Writer(f)
        writer.start(profile='ros2', library='test')
        for topic, msg in MESSAGES.items():
            text = sc.schema_text(topic.msgtype)
            schema = writer.register_schema(topic.msgtype, 'ros2msg', text.encode())
            channel = writer.register_channel(topic.name, 'cdr', schema)
            data = serialize_dynamic(topic.msgtype, text)[topic.msgtype](msg)
            writer.add_message(channel, log_time=1, data=data, publish_time=1)
        writer.finish()
    store = drillstring_typestore()
    reader = McapReader(path)
    reader.open()
    try:
        got = {
            conn.topic: store.deserialize_cdr(raw, conn.msgtype)
            for conn, _, raw in reader.messages(reader.connections)
        }
    finally:
        reader.close()
    assert set(got) == {t.name for t in sc.CONTROL_TOPICS}
    for topic, msg in MESSAGES.items():
        decoded = got[topic.name]
        assert decoded.header.frame_id == msg['header']['frame_id']
        for field, value in msg.items():
            if field != 'header':
                assert getattr(decoded, field) == value, (topic.name, field)
