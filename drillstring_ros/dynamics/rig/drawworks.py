"""The WOB command's bound: the helical buckling load of the bottom section, and a WOB setpoint
checked by the one WOB rule (``stream.wob_refusal``; no ROS)."""

from __future__ import annotations

from drillstring_ros.model.assembly import FEModel
from drillstring_ros.stream import wob_refusal

HELICAL_BUCKLING = 5.55  # F_hel / (E I w^2)^(1/3) in a vertical well (Wu & Juvkam-Wold)


def helical_buckling_load(model: FEModel) -> float:
    """Helical buckling load (N) of the bottom section in a vertical borehole,
    5.55 (E I w^2)^(1/3), with w its buoyed weight less drag per unit length (N/m)."""
    w = float(model.prestress.load[-1])
    return HELICAL_BUCKLING * (float(model.E[-1]) * float(model.I[-1]) * w * w) ** (1.0 / 3.0)


def checked_wob_setpoint(wob: float, max_wob: float, buckling: float) -> float:
    """``wob`` (N) as a float; ValueError (the reason) when ``stream.wob_refusal`` refuses it
    under ``max_wob`` (N, operation.max_wob) and ``buckling`` (N, the helical buckling load)."""
    reason = wob_refusal(wob, max_wob, buckling)
    if reason:
        raise ValueError(reason)
    return float(wob)
