"""The one sample -> message mapping: the messages of a sample are mcap_ros2's generic encoding
of its fields, the setpoint goes out when it changed, and the MCAP recorder writes exactly the
mapping's messages (read back by mcap's own reader)."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip('mcap_ros2')

import synthetic as syn  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2._dynamic import serialize_dynamic  # noqa: E402

from drillstring_ros.messages import schemas as sc  # noqa: E402
from drillstring_ros.messages.sample_messages import SampleEncoder  # noqa: E402
from drillstring_ros.recorders.mcap.sink import McapSink  # noqa: E402
from drillstring_ros.stream import Published, play  # noqa: E402

ORIGIN = 7 * 10**9 + 3  # ns


def generic(topic: sc.Topic):
    return serialize_dynamic(topic.msgtype, sc.schema_text(topic.msgtype))[topic.msgtype]


def header(ns: int, frame: str) -> dict:
    return {'stamp': {'sec': ns // 10**9, 'nanosec': ns % 10**9}, 'frame_id': frame}


def published(duration: float = 3.0):
    info = syn.run_info(n_nodes=23)
    events = list(syn.stream(info, duration))
    return info, events, [e for e in events if isinstance(e, Published)]


def test_the_messages_of_a_sample_are_the_generic_encoding_of_its_fields():
    bit, top, lateral, setpoint, clock = (
        generic(t) for t in (sc.BIT_STATE, sc.TOP_DRIVE_STATE, sc.LATERAL, sc.SETPOINT, sc.CLOCK)
    )
    info, _, samples = published()
    encoder = SampleEncoder(ORIGIN)
    last = None
    setpoints = 0
    for k, p in enumerate(samples):
        s = p.sample
        out = encoder.encode(s, p.lateral, info.node_x, clock=k % 2 == 0)
        ns = ORIGIN + round(s.time * 1e9)
        assert out.ns == ns
        fields = {'speed': s.bit_speed, 'rop': s.rop, 'wob': s.wob, 'torque': s.torque}
        expected = {'header': header(ns, sc.FRAME_BIT), **fields, 'depth': s.depth}
        assert out.bit == bit({**expected, 'on_bottom': s.on_bottom})
        expected = {'speed': s.top_speed, 'torque': s.top_torque, 'hook_load': s.hook_load}
        assert out.top == top({'header': header(ns, sc.FRAME_TOP_DRIVE), **expected})
        if p.lateral:
            profile = {
                'x': info.node_x.tolist(),
                'y': s.lateral_y.tolist(),
                'z': s.lateral_z.tolist(),
                'radial': s.radial.tolist(),
                'contact': s.contact.tolist(),
            }
            assert out.lateral == lateral({'header': header(ns, sc.FRAME_STRING), **profile})
        else:
            assert out.lateral is None
        if s.top_setpoint != last:
            message = {'header': header(ns, sc.FRAME_TOP_DRIVE), 'speed': s.top_setpoint}
            assert out.setpoint == setpoint(message)
            setpoints += 1
        else:
            assert out.setpoint is None
        last = s.top_setpoint
        assert out.clock == (clock({'clock': header(ns, '')['stamp']}) if k % 2 == 0 else None)
    assert setpoints == 2  # the first sample and the new setpoint at half time


def test_the_mcap_recorder_writes_the_messages_of_the_mapping(tmp_path: Path):
    info, events, samples = published()
    sink = McapSink(tmp_path / 'run.mcap', clock=True)
    sink.start(info)
    play([sink], events)
    sink.close()
    names = {
        sc.BIT_STATE.name: 'bit',
        sc.TOP_DRIVE_STATE.name: 'top',
        sc.LATERAL.name: 'lateral',
        sc.SETPOINT.name: 'setpoint',
        sc.CLOCK.name: 'clock',
    }
    recorded: dict[str, list[tuple[int, bytes]]] = {field: [] for field in names.values()}
    with open(tmp_path / 'run.mcap', 'rb') as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            if channel.topic in names:
                recorded[names[channel.topic]].append((message.log_time, message.data))
    encoder = SampleEncoder(info.stamp_origin)
    expected: dict[str, list[tuple[int, bytes]]] = {field: [] for field in names.values()}
    for p in samples:
        out = encoder.encode(p.sample, p.lateral, info.node_x, clock=True)
        for field in names.values():
            data = getattr(out, field)
            if data is not None:
                expected[field].append((out.ns, data))
    assert recorded == expected
    assert len(recorded['bit']) == len(samples) and len(recorded['setpoint']) == 2
