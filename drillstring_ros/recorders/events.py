"""The stream a sink consumes, as values: samples, received commands, diagnostics reports."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from drillstring_ros.recorders import DiagnosticValues
from drillstring_ros.sample import Sample


@dataclass(frozen=True)
class Published:
    """A published sample; ``lateral`` when drillstring/lateral was published with it."""

    sample: Sample
    lateral: bool


@dataclass(frozen=True)
class Command:
    """A top-drive speed command (rad/s) received at simulation time ``stamp`` (s)."""

    stamp: float
    speed: float
    accepted: bool


@dataclass(frozen=True)
class Diagnostics:
    """A /diagnostics report at simulation time ``stamp`` (s)."""

    stamp: float
    values: DiagnosticValues


Event = Published | Command | Diagnostics


def play(sinks: list, events: Iterable[Event]) -> int:
    """Feed every event to every (started) sink, in order; returns the number of samples."""
    samples = 0
    for event in events:
        for sink in sinks:
            if isinstance(event, Published):
                sink.write(event.sample, event.lateral)
            elif isinstance(event, Command):
                sink.command(event.stamp, event.speed, event.accepted)
            else:
                sink.diagnostics(event.stamp, event.values)
        samples += isinstance(event, Published)
    return samples
