"""CDR (little endian, as rosbag2 writes it) of the messages published once per sample.

The generic encoder of ``mcap_ros2`` walks the schema for every message, and rclpy converts
every field of a message object before serializing it; the per-sample messages have a fixed
layout, so each is one precompiled ``struct`` (the header's frame id is constant per topic),
the lateral profile is packed from its arrays and the string's markers are a template of which
the stamps and the displacements change. The bytes are those of the generic encoder (the tests
compare them); the MCAP recorder writes them and the node publishes them as they are.
"""

from __future__ import annotations

import struct

import numpy as np

from drillstring_ros.messages import schemas, views
from drillstring_ros.stream import Sample

ENCAPSULATION = b'\x00\x01\x00\x00'  # CDR_LE, options 0


def _pad(offset: int, size: int) -> int:
    """Bytes that align ``offset`` (from the end of the encapsulation header) to ``size``."""
    return -offset % size


def _header_format(frame_id: str) -> tuple[str, int]:
    """struct format of a std_msgs/Header with this frame id and the offset after it."""
    text = len(frame_id.encode()) + 1
    return f'iII{text}s', 12 + text


class Stamped:
    """Encoder of a stamped message of fixed layout: header with ``frame_id``, then the
    fields of struct codes ``fields`` (``d`` float64, ``?`` bool), each aligned."""

    def __init__(self, frame_id: str, fields: str) -> None:
        fmt, offset = _header_format(frame_id)
        for code in fields:
            size = struct.calcsize(code)
            pad = _pad(offset, size)
            fmt += f'{pad}x{code}' if pad else code
            offset += pad + size
        self._struct = struct.Struct('<4s' + fmt)
        self._frame = frame_id.encode() + b'\x00'
        self._text = len(self._frame)

    def encode(self, ns: int, *values: float | bool) -> bytes:
        """The message at time ``ns`` (header stamp) with ``values`` in field order."""
        sec, nanosec = divmod(ns, 1_000_000_000)
        return self._struct.pack(ENCAPSULATION, sec, nanosec, self._text, self._frame, *values)


_CLOCK = struct.Struct('<4siI')
_STAMP = struct.Struct('<iI')


def clock(ns: int) -> bytes:
    """rosgraph_msgs/Clock at time ``ns``."""
    sec, nanosec = divmod(ns, 1_000_000_000)
    return _CLOCK.pack(ENCAPSULATION, sec, nanosec)


class Lateral:
    """Encoder of drillstring_msgs/LateralDisplacement: header, float64[] x, y, z, radial and
    bool[] contact."""

    def __init__(self, frame_id: str) -> None:
        fmt, self._offset = _header_format(frame_id)
        self._header = struct.Struct('<4s' + fmt)
        self._frame = frame_id.encode() + b'\x00'

    def encode(
        self,
        ns: int,
        x: np.ndarray,
        y: np.ndarray,
        z: np.ndarray,
        radial: np.ndarray,
        contact: np.ndarray,
    ) -> bytes:
        """The message at time ``ns``: the arrays (m; contact as booleans)."""
        sec, nanosec = divmod(ns, 1_000_000_000)
        parts = [self._header.pack(ENCAPSULATION, sec, nanosec, len(self._frame), self._frame)]
        offset = self._offset
        for values in (x, y, z, radial):
            data = np.ascontiguousarray(values, dtype='<f8')
            pad = _pad(offset, 4)
            offset += pad + 4
            pad8 = _pad(offset, 8) if data.size else 0
            parts.append(b'\x00' * pad + struct.pack('<I', data.size) + b'\x00' * pad8)
            parts.append(data.tobytes())
            offset += pad8 + 8 * data.size
        flags = np.ascontiguousarray(contact, dtype=bool)
        pad = _pad(offset, 4)
        parts.append(b'\x00' * pad + struct.pack('<I', flags.size) + flags.tobytes())
        return b''.join(parts)


class _Buffer:
    """A message being written field by field (aligned as CDR asks), for a template."""

    def __init__(self) -> None:
        self.data = bytearray(ENCAPSULATION)

    def pack(self, codes: str, *values: float | int | bool) -> int:
        """Fields of one struct code repeated (``'3d'``, ``'iI'``: aligned to the first);
        returns their offset in the message."""
        fmt = struct.Struct('<' + codes)
        self.data += bytes(_pad(len(self.data) - len(ENCAPSULATION), struct.calcsize(codes[-1])))
        offset = len(self.data)
        self.data += fmt.pack(*values)
        return offset

    def string(self, text: str) -> None:
        encoded = text.encode() + b'\x00'
        self.pack('I', len(encoded))
        self.data += encoded

    def header(self, frame_id: str) -> int:
        """A std_msgs/Header stamped 0; returns the offset of its stamp."""
        offset = self.pack('iI', 0, 0)
        self.string(frame_id)
        return offset


class Markers:
    """Encoder of drillstring/shape (visualization_msgs/MarkerArray), the markers of
    :func:`~drillstring_ros.messages.views.string_shapes` for nodes at ``node_x`` (m) in a
    borehole of ``borehole_radius`` (m): a template of which only the stamps and the string's
    lateral displacements change."""

    def __init__(self, node_x: np.ndarray, borehole_radius: float) -> None:
        n = len(node_x)
        shapes = views.string_shapes(node_x, np.zeros(n), np.zeros(n), borehole_radius)
        buf = _Buffer()
        buf.pack('I', len(shapes))
        self._stamps: list[int] = []
        self._points: list[tuple[int, int]] = []  # offset, count of each line strip's points
        for shape in shapes:
            self._stamps.append(buf.header(schemas.FRAME_STRING))
            buf.string(shape.ns)
            buf.pack('iii', 0, shape.type, 0)  # id 0, action ADD
            buf.pack('7d', shape.position_x, 0.0, 0.0, *shape.orientation)
            buf.pack('3d', *shape.scale)
            buf.pack('4f', *shape.color)
            buf.pack('iI', 0, 0)  # lifetime: for ever
            buf.pack('?', False)  # frame_locked
            buf.pack('I', len(shape.points))
            if len(shape.points):
                offset = buf.pack(f'{shape.points.size}d', *shape.points.ravel().tolist())
                self._points.append((offset, len(shape.points)))
            buf.pack('I', 0)  # colors
            buf.string('')  # texture_resource
            buf.header('')  # texture: sensor_msgs/CompressedImage, empty
            buf.string('')
            buf.pack('I', 0)
            buf.pack('I', 0)  # uv_coordinates
            buf.string('')  # text
            buf.string('')  # mesh_resource
            buf.string('')  # mesh_file: visualization_msgs/MeshFile, empty
            buf.pack('I', 0)
            buf.pack('?', False)  # mesh_use_embedded_materials
        self._template = bytes(buf.data)

    def encode(self, ns: int, y: np.ndarray, z: np.ndarray) -> bytes:
        """The markers at time ``ns`` with the nodes displaced by ``y``, ``z`` (m)."""
        data = bytearray(self._template)
        sec, nanosec = divmod(ns, 1_000_000_000)
        for offset in self._stamps:
            _STAMP.pack_into(data, offset, sec, nanosec)
        for offset, count in self._points:
            points = np.frombuffer(data, '<f8', 3 * count, offset).reshape(count, 3)
            points[:, 1] = y
            points[:, 2] = z
        return bytes(data)


# The per-sample messages of the node and of its recordings.
_BIT_STATE = Stamped(schemas.FRAME_BIT, 'ddddd?')
_TOP_DRIVE_STATE = Stamped(schemas.FRAME_TOP_DRIVE, 'ddd')
SETPOINT = Stamped(schemas.FRAME_TOP_DRIVE, 'd')  # top_drive/setpoint: speed (rad/s)
_LATERAL = Lateral(schemas.FRAME_STRING)
DRAWWORKS_STATE = Stamped(schemas.FRAME_DRAWWORKS, 'ddd')  # position, velocity, hook load
SURFACE = Stamped(schemas.FRAME_RIG, 'dddddd')  # rig/surface: SurfaceMeasurements' fields
MWD = Stamped(schemas.FRAME_BIT, 'dddddd')  # rig/mwd: MwdReport's fields


def bit_state(ns: int, s: Sample) -> bytes:
    """bit/state of sample ``s``, stamped ``ns``."""
    return _BIT_STATE.encode(ns, s.bit_speed, s.rop, s.wob, s.torque, s.depth, bool(s.on_bottom))


def top_drive_state(ns: int, s: Sample) -> bytes:
    """top_drive/state of sample ``s``, stamped ``ns``."""
    return _TOP_DRIVE_STATE.encode(ns, s.top_speed, s.top_torque, s.hook_load)


def lateral(ns: int, node_x: np.ndarray, s: Sample) -> bytes:
    """drillstring/lateral of sample ``s`` (nodes at ``node_x``, m from the top), stamped
    ``ns``."""
    return _LATERAL.encode(ns, node_x, s.lateral_y, s.lateral_z, s.radial, s.contact)
