"""The WOB command's bounds: the helical buckling load of the bottom section and the checks of a
WOB setpoint (no ROS)."""

from __future__ import annotations

import math

from drillstring_ros.model.assembly import FEModel

HELICAL_BUCKLING = 5.55  # F_hel / (E I w^2)^(1/3) in a vertical well (Wu & Juvkam-Wold)


def helical_buckling_load(model: FEModel) -> float:
    """Helical buckling load (N) of the bottom section in a vertical borehole,
    5.55 (E I w^2)^(1/3), with w its buoyed weight less drag per unit length (N/m)."""
    w = float(model.prestress.load[-1])
    return HELICAL_BUCKLING * (float(model.E[-1]) * float(model.I[-1]) * w * w) ** (1.0 / 3.0)


def checked_wob_setpoint(wob: float, max_wob: float, buckling: float) -> float:
    """``wob`` (N) as a float; ValueError if not finite, negative, above ``max_wob`` (N,
    operation.max_wob) or at or above ``buckling`` (N, the helical buckling load)."""
    wob = float(wob)
    if not math.isfinite(wob):
        raise ValueError(f'WOB setpoint must be finite, got {wob}')
    if wob < 0.0:
        raise ValueError(f'WOB setpoint must not be negative, got {wob} N')
    if wob > max_wob:
        raise ValueError(f'WOB setpoint {wob} N exceeds operation.max_wob {max_wob} N')
    if wob >= buckling:
        raise ValueError(
            f'WOB setpoint {wob} N is at or above the helical buckling load {buckling:.6g} N '
            'of the bottom section'
        )
    return wob
