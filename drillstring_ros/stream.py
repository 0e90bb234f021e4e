"""What flows between the simulator and its consumers (node, CLI, recorders, studies).

- ``Sample``: one published state of the rig (SI units).
- ``RunInfo``: what a recording needs to know before the first sample.
- ``Sink``: the protocol of a consumer of the stream: ``start(info)``, then
  ``write(sample, lateral)``, ``command(stamp, speed, accepted[, header])``,
  ``wob_command(stamp, wob, accepted[, header])``, ``block_command(stamp, velocity,
  accepted[, header])``, ``metrics(stamp, values)`` and
  ``diagnostics(stamp, values)`` in any interleaving, and ``close()`` (idempotent). After
  ``start`` a sink never raises on I/O failure: it records the reason in ``error``, stops
  writing and keeps what it already wrote.
- ``Published``, ``Command``, ``WobCommand``, ``BlockCommand``, ``Metrics``, ``Diagnostics``: the
  stream as values
  (``Event``), and ``play``.
- ``speed_refusal``, ``wob_refusal``: the one acceptance rule of each command.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class Sample:
    """The rig at simulation time ``time`` (s). SI units; signs as in the message definitions."""

    time: float
    bit_speed: float  # rad/s
    rop: float  # m/s, axial bit speed, positive downward
    wob: float  # N, compressive positive, >= 0
    torque: float  # N m, torque on bit (resisting), TOB
    depth: float  # m drilled since the start
    on_bottom: bool
    top_speed: float  # rad/s
    top_setpoint: float  # rad/s
    top_torque: float  # N m applied by the top drive
    hook_load: float  # N, tension positive
    lateral_y: np.ndarray  # (n_nodes,) m
    lateral_z: np.ndarray  # (n_nodes,) m
    radial: np.ndarray  # (n_nodes,) m
    contact: np.ndarray  # (n_nodes,) bool
    iterations: int  # fixed-point iterations of the last step
    stalled: bool = False  # bit held on the rock at ROP = 0: the law has no root with ROP > 0
    block_position: float = 0.0  # m, travelling block below its start position (positive down)
    block_velocity: float = 0.0  # m/s, positive lowering the string
    bit_depth: float = 0.0  # m, measured depth of the bit along the string
    hole_depth: float = 0.0  # m, measured depth of the hole bottom
    layer: str = ''  # the formation layer the bit is in ('' without formation layers)


DiagnosticValues = dict[str, float | str]


@dataclass(frozen=True)
class RunInfo:
    """What a recording needs to know about the run before the first sample.

    ``config`` is the effective configuration as a plain mapping, ``node_x`` (n_nodes,) the node
    positions (m from the top), ``gap`` (n_nodes,) the radial clearance to the wall (m),
    ``borehole_radius`` in m, ``publish_rate`` and ``lateral_rate`` in Hz. ``topic_names`` maps
    a topic's canonical name (``/bit/state``) to the name it is published under (``/rig1/bit/
    state`` in a namespace; absent: the canonical name), ``node_name`` is the publisher's fully
    qualified name and ``stamp_origin`` (ns) is added to simulation time in every stamp.
    ``buckling_wob`` (N) is the helical buckling load that bounds a WOB command.
    ``unpublished`` holds the canonical names of topics the publisher does not have (a node
    without ``tf2_msgs`` has no ``/tf_static``): they are not recorded.
    """

    config: dict
    seed: int
    delta: float
    realization: int
    version: str
    node_x: np.ndarray
    gap: np.ndarray
    borehole_radius: float
    publish_rate: float
    lateral_rate: float
    topic_names: dict[str, str] = field(default_factory=dict)
    node_name: str = '/drillstring_sim'
    stamp_origin: int = 0
    buckling_wob: float = math.inf
    unpublished: tuple[str, ...] = ()


@runtime_checkable
class Sink(Protocol):
    """A consumer of the published stream (see the module docstring)."""

    error: str | None

    def start(self, info: RunInfo) -> None: ...

    def write(self, sample: Sample, lateral: bool) -> None: ...

    def command(
        self, stamp: float, speed: float, accepted: bool, header: Header | None = None
    ) -> None: ...

    def wob_command(
        self, stamp: float, wob: float, accepted: bool, header: Header | None = None
    ) -> None: ...

    def block_command(
        self, stamp: float, velocity: float, accepted: bool, header: Header | None = None
    ) -> None: ...

    def metrics(self, stamp: float, values: dict[str, float]) -> None: ...

    def diagnostics(self, stamp: float, values: DiagnosticValues) -> None: ...

    def forecast(self, stamp: float, message: dict) -> None: ...

    def close(self) -> None: ...


def diagnostic_number(value: float | str) -> float | None:
    """The value as a float when it is a number or a string holding one, else None.

    Booleans count as text ('True'/'False', as they read back from a recording).
    """
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        return float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


@dataclass(frozen=True)
class Published:
    """A published sample; ``lateral`` when drillstring/lateral was published with it."""

    sample: Sample
    lateral: bool


@dataclass(frozen=True)
class Header:
    """A received message's std_msgs/Header as its sender wrote it."""

    sec: int
    nanosec: int
    frame_id: str


@dataclass(frozen=True)
class Command:
    """A top-drive speed command (rad/s) received at simulation time ``stamp`` (s), with the
    sender's ``header`` when it came from the graph."""

    stamp: float
    speed: float
    accepted: bool
    header: Header | None = None


# The acceptance rules of the operator's setpoints, one place for the command topics, the Python
# API (Simulator), the configuration (at load) and the CLI: a top-drive speed is finite and
# within [0, operation.max_top_speed] rad/s (the top drive does not reverse: a negative speed is
# refused everywhere); a WOB is finite, within [0, operation.max_wob] N and below the helical
# buckling load of the bottom section. Each returns why a value is refused ('' if accepted).


def _finite(value: object) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


def speed_refusal(speed: float, max_top_speed: float) -> str:
    """Why a top-drive speed setpoint (rad/s) is refused under ``max_top_speed`` (rad/s); ''
    when accepted."""
    if not _finite(speed):
        return f'top-drive speed setpoint {speed!r} is not a finite number of rad/s'
    if not 0.0 <= speed <= max_top_speed:
        return (
            f'top-drive speed setpoint {speed!r} rad/s is outside [0, {max_top_speed}] rad/s '
            '(operation.max_top_speed; the top drive does not reverse)'
        )
    return ''


def wob_refusal(wob: float, max_wob: float, buckling_wob: float) -> str:
    """Why a WOB setpoint (N) is refused under ``max_wob`` (N, operation.max_wob) and the helical
    buckling load ``buckling_wob`` (N); '' when accepted."""
    if not _finite(wob):
        return f'WOB setpoint {wob!r} is not a finite number of N'
    if wob < 0.0:
        return f'WOB setpoint {wob!r} N is negative'
    if wob > max_wob:
        return f'WOB setpoint {wob!r} N exceeds operation.max_wob {max_wob} N'
    if wob >= buckling_wob:
        return (
            f'WOB setpoint {wob!r} N is at or above the helical buckling load '
            f'{buckling_wob:.6g} N of the bottom section'
        )
    return ''


@dataclass(frozen=True)
class WobCommand:
    """A weight-on-bit command (N) received at simulation time ``stamp`` (s), with the sender's
    ``header`` when it came from the graph."""

    stamp: float
    wob: float
    accepted: bool
    header: Header | None = None


@dataclass(frozen=True)
class BlockCommand:
    """A travelling-block velocity command (m/s, positive lowers) received at simulation time
    ``stamp`` (s), with the sender's ``header`` when it came from the graph."""

    stamp: float
    velocity: float
    accepted: bool
    header: Header | None = None


# The fields of drillstring_msgs/msg/StickSlipMetrics after the header.
METRIC_FIELDS = (
    'window',
    'severity',
    'stall_fraction',
    'mean_rop',
    'mean_wob',
    'mean_surface_torque',
    'mse',
)


@dataclass(frozen=True)
class Metrics:
    """Stick-slip metrics of the window ending at simulation time ``stamp`` (s): ``values`` of
    ``METRIC_FIELDS``, SI units."""

    stamp: float
    values: dict[str, float]


@dataclass(frozen=True)
class Diagnostics:
    """A /diagnostics report at simulation time ``stamp`` (s)."""

    stamp: float
    values: DiagnosticValues


@dataclass(frozen=True)
class ForecastResult:
    """The result of a forecast forked at simulation time ``stamp`` (s): ``message``, the
    fields of drillstring_msgs/action/Forecast_Result (bands as dicts of their fields)."""

    stamp: float
    message: dict


Event = Published | Command | WobCommand | BlockCommand | Metrics | Diagnostics | ForecastResult


RUN = 256  # consecutive samples handed to a sink's write_many at most


def write_samples(sink: Sink, items: list[tuple[Sample, bool]]) -> None:
    """Published samples (with their lateral flags) to ``sink`` in order: in one call of its
    ``write_many`` when it has one (a recorder that encodes many at once), else one
    ``write`` each."""
    many = getattr(sink, 'write_many', None)
    if many is not None:
        many(items)
        return
    for sample, lateral in items:
        sink.write(sample, lateral)


def play(sinks: list, events: Iterable[Event]) -> int:
    """Feed every event to every (started) sink, in order (consecutive samples, up to ``RUN``
    of them, by :func:`write_samples`); returns the number of samples."""
    samples = 0
    run: list[tuple[Sample, bool]] = []
    for event in events:
        if isinstance(event, Published):
            run.append((event.sample, event.lateral))
            samples += 1
            if len(run) < RUN:
                continue
        for sink in sinks:
            if run:
                write_samples(sink, run)
            if isinstance(event, Command):
                extra = () if event.header is None else (event.header,)
                sink.command(event.stamp, event.speed, event.accepted, *extra)
            elif isinstance(event, WobCommand):
                extra = () if event.header is None else (event.header,)
                sink.wob_command(event.stamp, event.wob, event.accepted, *extra)
            elif isinstance(event, BlockCommand):
                extra = () if event.header is None else (event.header,)
                sink.block_command(event.stamp, event.velocity, event.accepted, *extra)
            elif isinstance(event, Metrics):
                sink.metrics(event.stamp, event.values)
            elif isinstance(event, Diagnostics):
                sink.diagnostics(event.stamp, event.values)
            elif isinstance(event, ForecastResult):
                sink.forecast(event.stamp, event.message)
        run = []
    for sink in sinks:
        if run:
            write_samples(sink, run)
    return samples
