"""The standard views of the rig as values, without ROS: the static frames of /tf_static, the
moving ones of /tf, the string's shape on drillstring/shape, and the frames as a message in
mapping form (for the MCAP encoder; the shape's CDR is
:class:`drillstring_ros.messages.cdr.Markers`). The node builds its messages from the same values.

Frames: ``rig`` is z up with its origin at the top of the string; ``drillstring`` (x down
along the string, the frame of the lateral profile) is ``rig`` turned +90 degrees about y;
``top_drive`` is ``drillstring``; ``bit`` is ``drillstring`` moved to the bit (x = the string's
length). On /tf (at the lateral rate) two frames move: ``top_drive_rotor`` in ``top_drive``
turned about x by the top drive's angle, and ``bit_rotor`` in ``bit`` moved down x by the
depth drilled and turned by the bit's angle; the angles are the speeds integrated over the
samples (trapezoids) and restart at a reset. The shape is a visualization_msgs/MarkerArray in
the ``drillstring`` frame, true scale: the string as a line strip through its nodes and the
borehole as a cylinder around x.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillstring_ros.messages import schemas
from drillstring_ros.stream import Sample

FRAME_RIG = 'rig'
STRING_WIDTH = 0.1  # m, line width of the string's line strip
STRING_COLOR = (0.9, 0.6, 0.1, 1.0)  # r, g, b, a
BOREHOLE_COLOR = (0.5, 0.5, 0.6, 0.25)
# x down: the rig frame (z up) turned +90 degrees about its y axis.
DOWN = (0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4))  # quaternion x, y, z, w
IDENTITY = (0.0, 0.0, 0.0, 1.0)
TAU = 2.0 * math.pi
# visualization_msgs/Marker types.
CYLINDER, LINE_STRIP = 3, 4

Quaternion = tuple[float, float, float, float]


@dataclass(frozen=True)
class Frame:
    """A static transform: ``child`` in ``parent``, moved by ``x`` (m) along the parent's x and
    turned by the unit quaternion ``rotation`` (x, y, z, w)."""

    parent: str
    child: str
    x: float
    rotation: Quaternion


@dataclass(frozen=True)
class Shape:
    """One marker (action ADD, id 0) in the ``drillstring`` frame: its pose (``position_x`` m
    along x, ``orientation``), ``scale`` (m), ``color`` (r, g, b, a) and ``points`` ((n, 3) m,
    empty but for a line strip)."""

    ns: str
    type: int
    position_x: float
    orientation: Quaternion
    scale: tuple[float, float, float]
    color: tuple[float, float, float, float]
    points: np.ndarray


def static_frames(length: float) -> list[Frame]:
    """rig -> drillstring, drillstring -> top_drive and -> bit (``length`` m down the string)."""
    return [
        Frame(FRAME_RIG, schemas.FRAME_STRING, 0.0, DOWN),
        Frame(schemas.FRAME_STRING, schemas.FRAME_TOP_DRIVE, 0.0, IDENTITY),
        Frame(schemas.FRAME_STRING, schemas.FRAME_BIT, float(length), IDENTITY),
    ]


FRAME_TOP_ROTOR = 'top_drive_rotor'
FRAME_BIT_ROTOR = 'bit_rotor'


def about_x(angle: float) -> Quaternion:
    """The unit quaternion of a turn by ``angle`` (rad) about x."""
    return (math.sin(angle / 2.0), 0.0, 0.0, math.cos(angle / 2.0))


class Rotations:
    """The top drive's and the bit's angles (rad), integrated from the speeds of successive
    samples; a sample earlier than the last one (a reset) starts them again from 0."""

    def __init__(self) -> None:
        self.top = 0.0
        self.bit = 0.0
        self._last: Sample | None = None

    def add(self, sample: Sample) -> None:
        """Advance the angles to ``sample``."""
        last, self._last = self._last, sample
        if last is None or sample.time < last.time:
            self.top = self.bit = 0.0
            return
        dt = sample.time - last.time
        self.top = math.remainder(self.top + 0.5 * (last.top_speed + sample.top_speed) * dt, TAU)
        self.bit = math.remainder(self.bit + 0.5 * (last.bit_speed + sample.bit_speed) * dt, TAU)

    def frames(self, sample: Sample) -> list[Frame]:
        """The moving frames at ``sample`` (the last one added)."""
        return [
            Frame(schemas.FRAME_TOP_DRIVE, FRAME_TOP_ROTOR, 0.0, about_x(self.top)),
            Frame(schemas.FRAME_BIT, FRAME_BIT_ROTOR, float(sample.depth), about_x(self.bit)),
        ]


def string_shapes(
    node_x: np.ndarray, y: np.ndarray, z: np.ndarray, borehole_radius: float
) -> list[Shape]:
    """The string through its nodes (at ``node_x`` m from the top, displaced ``y``, ``z`` m) and
    the borehole (a cylinder of ``borehole_radius`` m along the string, its axis z along x)."""
    length = float(node_x[-1])
    points = np.column_stack([node_x, y, z]).astype(float)
    width = (STRING_WIDTH, 0.0, 0.0)
    diameter = 2.0 * borehole_radius
    return [
        Shape('drillstring', LINE_STRIP, 0.0, IDENTITY, width, STRING_COLOR, points),
        Shape(
            'borehole',
            CYLINDER,
            0.5 * length,
            DOWN,
            (diameter, diameter, length),
            BOREHOLE_COLOR,
            np.zeros((0, 3)),
        ),
    ]


def _quaternion(q: Quaternion) -> dict:
    return dict(zip('xyzw', q, strict=True))


def tf_message(stamp: dict, frames: list[Frame]) -> dict:
    """tf2_msgs/TFMessage of ``frames`` stamped ``stamp`` (builtin_interfaces/Time)."""
    return {
        'transforms': [
            {
                'header': {'stamp': stamp, 'frame_id': f.parent},
                'child_frame_id': f.child,
                'transform': {
                    'translation': {'x': f.x, 'y': 0.0, 'z': 0.0},
                    'rotation': _quaternion(f.rotation),
                },
            }
            for f in frames
        ]
    }
