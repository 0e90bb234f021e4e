"""``ros2msg`` schema texts (with every dependency) and the topics the recorders write.

The schema of a type is its .msg text followed, for each dependency not yet included (depth
first, sorted by name as rosbag2 does), by a line of 80 ``=``, a line ``MSG: pkg/Type`` and the
dependency's .msg text. The .msg texts come from :mod:`drillstring_ros.messages.definitions`.
"""

from __future__ import annotations

from dataclasses import dataclass

from drillstring_ros.messages.definitions import MSG_TEXTS

PRIMITIVES = frozenset(
    'bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 '
    'string wstring'.split()
)
DELIMITER = '=' * 80


def full_name(name: str, package: str) -> str:
    """``pkg/msg/Type`` for a field type written ``Type``, ``pkg/Type`` or ``pkg/msg/Type``."""
    parts = name.split('/')
    if len(parts) == 1:
        return f'{package}/msg/{name}'
    if len(parts) == 2:
        return f'{parts[0]}/msg/{parts[1]}'
    return name


def dependencies(text: str, package: str) -> list[str]:
    """Sorted non-primitive field types of a .msg text, as written (``pkg/Type``)."""
    found = set()
    for line in text.splitlines():
        code = line.split('#', 1)[0].split()
        if len(code) < 2:
            continue
        base = code[0].split('[', 1)[0]
        if base.split('<', 1)[0] in PRIMITIVES:
            continue
        found.add(base if '/' in base else f'{package}/{base}')
    return sorted(found)


def schema_text(msgtype: str) -> str:
    """The ``ros2msg`` schema of ``pkg/msg/Type`` with every nested type included."""
    seen: set[str] = set()

    def expand(name: str) -> str:
        package = name.split('/')[0]
        text = MSG_TEXTS[name]
        for dep in dependencies(text, package):
            dep_full = full_name(dep, package)
            if dep_full in seen:
                continue
            seen.add(dep_full)
            text += f'\n{DELIMITER}\nMSG: {dep}\n' + expand(dep_full)
        return text

    return expand(msgtype)


@dataclass(frozen=True)
class Topic:
    """A recorded channel: absolute topic name, message type and the QoS its publisher offers."""

    name: str
    msgtype: str
    reliable: bool = True
    transient_local: bool = False
    global_name: bool = False  # published under this name whatever the node's namespace

    @property
    def node_name(self) -> str:
        """The name the node uses: relative (under its namespace) unless ``global_name``."""
        return self.name if self.global_name else self.name.lstrip('/')

    def resolved(self, names: dict[str, str]) -> str:
        """The name published under: ``names[self.name]`` (a node's resolved names) or this."""
        return names.get(self.name, self.name)


BIT_STATE = Topic('/bit/state', 'drillstring_msgs/msg/BitState')
TOP_DRIVE_STATE = Topic('/top_drive/state', 'drillstring_msgs/msg/TopDriveState')
LATERAL = Topic('/drillstring/lateral', 'drillstring_msgs/msg/LateralDisplacement')
SPEED_CMD = Topic('/top_drive/speed_cmd', 'drillstring_msgs/msg/TopDriveCommand')
SETPOINT = Topic('/top_drive/setpoint', 'drillstring_msgs/msg/TopDriveCommand')
WOB_CMD = Topic('/drawworks/wob_cmd', 'drillstring_msgs/msg/WobCommand')
METRICS = Topic('/drillstring/metrics', 'drillstring_msgs/msg/StickSlipMetrics')
# The rig's I/O: the block command, the drawworks' state, what the rig's sensors read.
BLOCK_CMD = Topic('/drawworks/block_cmd', 'drillstring_msgs/msg/BlockCommand')
DRAWWORKS_STATE = Topic('/drawworks/state', 'drillstring_msgs/msg/DrawworksState')
SURFACE = Topic('/rig/surface', 'drillstring_msgs/msg/SurfaceMeasurements')
MWD = Topic('/rig/mwd', 'drillstring_msgs/msg/MwdReport')
# The result of each ~/forecast goal, for viewers (the action's result type).
FORECAST = Topic('/drillstring/forecast', 'drillstring_msgs/action/Forecast_Result')
CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock', global_name=True)
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', global_name=True)
# The standard views, latched (transient local): /tf_static once, the shape at the lateral rate.
SHAPE = Topic('/drillstring/shape', 'visualization_msgs/msg/MarkerArray', transient_local=True)
TF_STATIC = Topic('/tf_static', 'tf2_msgs/msg/TFMessage', transient_local=True, global_name=True)
TF = Topic('/tf', 'tf2_msgs/msg/TFMessage', global_name=True)  # the moving frames, lateral rate
TOPICS = (
    BIT_STATE,
    TOP_DRIVE_STATE,
    LATERAL,
    SPEED_CMD,
    SETPOINT,
    WOB_CMD,
    METRICS,
    BLOCK_CMD,
    DRAWWORKS_STATE,
    SURFACE,
    MWD,
    CLOCK,
    DIAGNOSTICS,
    SHAPE,
    TF_STATIC,
    TF,
    FORECAST,
)
# Channels of the controls testbed (WOB command, stick-slip metrics).
CONTROL_TOPICS = (WOB_CMD, METRICS)


def hardware_id(node: str) -> str:
    """The diagnostics hardware_id of a node's fully qualified name: it without the leading
    ``/`` (``rig1/sim_a``; ``drillstring_sim`` in the root namespace)."""
    return node.lstrip('/')


def status_name(node: str, what: str) -> str:
    """The name of a node's diagnostic status about ``what``: ``rig1/sim_a: simulation``."""
    return f'{hardware_id(node)}: {what}'


# The statuses of the node's /diagnostics. In their flat record (DiagnosticValues) the first
# one's keys stand as they are, the others' are prefixed with the status and '_'; each has its
# 'level' and 'message'.
STATUSES = ('simulation', 'recording', 'clock')


def split_statuses(values: dict) -> dict[str, dict]:
    """The statuses (``what`` -> their keys and values) of a flat diagnostics record; a status
    without any key is left out."""
    first, *others = STATUSES
    split: dict[str, dict] = {what: {} for what in STATUSES}
    for key, value in values.items():
        what = next((o for o in others if key.startswith(f'{o}_')), first)
        split[what][key if what == first else key[len(what) + 1 :]] = value
    return {what: fields for what, fields in split.items() if fields}


def flat_key(what: str, key: str) -> str:
    """The key of a status' ``key`` in the flat record."""
    return key if what == STATUSES[0] else f'{what}_{key}'


# header.frame_id of each stamped message.
FRAME_BIT = 'bit'
FRAME_TOP_DRIVE = 'top_drive'
FRAME_STRING = 'drillstring'
FRAME_DRAWWORKS = 'drawworks'
FRAME_RIG = 'rig'  # rig/surface: the rig's surface sensors
# frame_id of a recorded command the node rejected (accepted ones carry FRAME_TOP_DRIVE).
FRAME_REJECTED = 'top_drive/rejected'
# frame_id of a recorded WOB or block command the node rejected (accepted ones carry
# FRAME_DRAWWORKS).
FRAME_WOB_REJECTED = 'drawworks/rejected'
