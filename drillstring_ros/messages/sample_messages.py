"""One rule for the messages of a published sample, shared by the live publisher
(``ros/messages.py``) and the MCAP recorder (``recorders/mcap/sink.py``): its stamp (ns of
simulation time after the run's origin), ``bit/state`` and ``top_drive/state`` every sample,
``drillstring/lateral`` with the samples that carry a profile, ``top_drive/setpoint`` when the
setpoint changed since the last sample, ``/clock`` when asked. CDR bytes, without rclpy."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from drillstring_ros.messages import cdr
from drillstring_ros.stream import Sample


def stamp_ns(t: float, origin: int = 0) -> int:
    """The stamp (ns) of simulation time ``t`` (s) in a run stamped from ``origin`` (ns)."""
    return origin + round(t * 1e9)


class SampleMessages(NamedTuple):
    """The CDR messages of one sample (None: not sent with this one), stamped ``ns``."""

    ns: int
    bit: bytes
    top: bytes
    lateral: bytes | None
    setpoint: bytes | None
    clock: bytes | None


class SampleEncoder:
    """The messages of a stream of samples, stamped ``origin`` (ns) + simulation time."""

    def __init__(self, origin: int = 0) -> None:
        self.origin = origin
        self._setpoint: float | None = None

    def ns(self, t: float) -> int:
        """The stamp (ns) of simulation time ``t`` (s)."""
        return stamp_ns(t, self.origin)

    def encode(
        self, sample: Sample, lateral: bool, node_x: np.ndarray, clock: bool
    ) -> SampleMessages:
        """The messages of ``sample``; ``lateral``: with its profile at ``node_x`` (m from the
        top); ``clock``: with a /clock message."""
        ns = stamp_ns(sample.time, self.origin)
        setpoint = None
        if self._setpoint != sample.top_setpoint:
            self._setpoint = float(sample.top_setpoint)
            setpoint = cdr.SETPOINT.encode(ns, self._setpoint)
        values = (
            ns,
            cdr.bit_state(ns, sample),
            cdr.top_drive_state(ns, sample),
            cdr.lateral(ns, node_x, sample) if lateral else None,
            setpoint,
            cdr.clock(ns) if clock else None,
        )
        return tuple.__new__(SampleMessages, values)  # without the Python-level __new__
