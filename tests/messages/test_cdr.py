"""The fixed-layout CDR encoders give the bytes of mcap_ros2's generic (schema-walking) one."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip('mcap_ros2')

import synthetic as syn  # noqa: E402
from mcap_ros2._dynamic import serialize_dynamic  # noqa: E402

from drillstring_ros.messages import (
    cdr,
    views,  # noqa: E402
)
from drillstring_ros.messages import schemas as sc  # noqa: E402
from drillstring_ros.stream import Published  # noqa: E402


def generic(topic: sc.Topic):
    return serialize_dynamic(topic.msgtype, sc.schema_text(topic.msgtype))[topic.msgtype]


def header(ns: int, frame: str) -> dict:
    return {'stamp': {'sec': ns // 10**9, 'nanosec': ns % 10**9}, 'frame_id': frame}


def samples():
    info = syn.run_info(n_nodes=23)
    for event in syn.stream(info, 2.0):
        if isinstance(event, Published):
            yield info, event.sample, round(event.sample.time * 1e9) + 7 * 10**9


def test_stamped_states_and_clock_equal_the_generic_encoder():
    bit, top, setpoint, clock = (
        generic(t) for t in (sc.BIT_STATE, sc.TOP_DRIVE_STATE, sc.SETPOINT, sc.CLOCK)
    )
    fast_bit = cdr.Stamped(sc.FRAME_BIT, 'ddddd?')
    fast_top = cdr.Stamped(sc.FRAME_TOP_DRIVE, 'ddd')
    fast_setpoint = cdr.Stamped(sc.FRAME_REJECTED, 'd')
    for _, s, ns in samples():
        values = [s.bit_speed, s.rop, s.wob, s.torque, s.depth]
        fields = dict(zip(('speed', 'rop', 'wob', 'torque', 'depth'), values, strict=True))
        expected = bit({'header': header(ns, sc.FRAME_BIT), **fields, 'on_bottom': s.on_bottom})
        assert fast_bit.encode(ns, *values, s.on_bottom) == expected
        expected = top(
            {
                'header': header(ns, sc.FRAME_TOP_DRIVE),
                'speed': s.top_speed,
                'torque': s.top_torque,
                'hook_load': s.hook_load,
            }
        )
        assert fast_top.encode(ns, s.top_speed, s.top_torque, s.hook_load) == expected
        expected = setpoint({'header': header(ns, sc.FRAME_REJECTED), 'speed': s.top_setpoint})
        assert fast_setpoint.encode(ns, s.top_setpoint) == expected
        assert cdr.clock(ns) == clock({'clock': header(ns, '')['stamp']})


@pytest.mark.parametrize('frame', [sc.FRAME_STRING, '', 'abc'])
def test_lateral_equals_the_generic_encoder_for_any_length(frame):
    encode = generic(sc.LATERAL)
    fast = cdr.Lateral(frame)
    cases = [
        (s.lateral_y, s.lateral_z, s.radial, s.contact, info.node_x) for info, s, _ in samples()
    ]
    cases += [
        (np.zeros(n), np.ones(n), np.full(n, 0.5), np.arange(n) % 2 == 0, np.arange(n) * 1.0)
        for n in (0, 1, 2, 3)
    ]
    for y, z, radial, contact, x in cases:
        expected = encode(
            {
                'header': header(123_456_789_012, frame),
                'x': x.tolist(),
                'y': y.tolist(),
                'z': z.tolist(),
                'radial': radial.tolist(),
                'contact': contact.tolist(),
            }
        )
        assert fast.encode(123_456_789_012, x, y, z, radial, contact) == expected


def marker_array(stamp: dict, shapes: list[views.Shape]) -> dict:
    """visualization_msgs/MarkerArray of ``shapes`` in mapping form, the other fields default."""
    return {
        'markers': [
            {
                'header': {'stamp': stamp, 'frame_id': sc.FRAME_STRING},
                'ns': s.ns,
                'id': 0,
                'type': s.type,
                'action': 0,
                'pose': {
                    'position': {'x': s.position_x, 'y': 0.0, 'z': 0.0},
                    'orientation': dict(zip('xyzw', s.orientation, strict=True)),
                },
                'scale': dict(zip('xyz', s.scale, strict=True)),
                'color': dict(zip('rgba', s.color, strict=True)),
                'points': [{'x': x, 'y': y, 'z': z} for x, y, z in s.points.tolist()],
            }
            for s in shapes
        ]
    }


@pytest.mark.parametrize('n_nodes', [1, 2, 23])
def test_markers_equal_the_generic_encoder(n_nodes):
    """The template of the string's shape, stamped and displaced, for any number of nodes."""
    encode = generic(sc.SHAPE)
    rng = np.random.default_rng(n_nodes)
    x = np.sort(rng.uniform(0.0, 1000.0, n_nodes))
    fast = cdr.Markers(x, 0.108)
    for ns in (0, 123_456_789_012, 2_000_000_000 * 10**9 + 999_999_999):
        y, z = rng.normal(0.0, 0.01, (2, n_nodes))
        shapes = views.string_shapes(x, y, z, 0.108)
        expected = encode(marker_array(header(ns, '')['stamp'], shapes))
        assert fast.encode(ns, y, z) == expected
