"""Sinks of the sample stream: MCAP (``mcap_sink``) and rerun (``rerun_sink``) recorders.

Every sink takes the stream the node publishes: ``start(info)``, then ``write(sample, lateral)``,
``command(stamp, speed, accepted)`` and ``diagnostics(stamp, values)`` in any interleaving, and
``close()`` (idempotent). After ``start`` a sink never raises on I/O failure: it records the
reason in ``error``, stops writing and keeps what it already wrote.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from drillstring_ros.sample import Sample

DiagnosticValues = dict[str, float | str]


@dataclass(frozen=True)
class RunInfo:
    """What a recording needs to know about the run before the first sample.

    ``config`` is the effective configuration as a plain mapping, ``node_x`` (n_nodes,) the node
    positions (m from the top), ``gap`` (n_nodes,) the radial clearance to the wall (m),
    ``borehole_radius`` in m, ``publish_rate`` and ``lateral_rate`` in Hz.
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


@runtime_checkable
class Sink(Protocol):
    """A consumer of the published stream (see the module docstring)."""

    error: str | None

    def start(self, info: RunInfo) -> None: ...

    def write(self, sample: Sample, lateral: bool) -> None: ...

    def command(self, stamp: float, speed: float, accepted: bool) -> None: ...

    def diagnostics(self, stamp: float, values: DiagnosticValues) -> None: ...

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


__all__ = ['DiagnosticValues', 'RunInfo', 'Sample', 'Sink', 'diagnostic_number']
