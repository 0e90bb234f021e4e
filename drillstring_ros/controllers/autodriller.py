"""An auto-driller, without ROS: it drives the travelling block from the rig's surface sensors.

As a rig's auto-driller (OpenLab's holds DesiredWOB by a PI on the block velocity, capped by
DesiredROP) it sees only the surface measurements. The WOB is the hook load below its
off-bottom value, as a driller tares the weight indicator off bottom; the torque on bit is the
surface torque above its off-bottom value. The sequence from off bottom:

1. ``tare``: the block held for ``tare_time`` s; the off-bottom hook load and surface torque
   are the means over it (given values skip it);
2. ``lowering``: the block lowered at ``approach_speed``, reached by a ramp over
   ``approach_time`` s, until the surface WOB exceeds ``tag_wob`` (the hook load drops as the
   bit tags the bottom). The ramp keeps the lowering from tagging in the air: a step to the
   approach speed excites the axial mode of the block on the line and the string (0.5 Hz at
   the defaults), whose hook load then swings by +-30 kN for tens of seconds; over two of its
   periods (4 s) it moves the hook load by 3 kN at most
   (tests/controllers/test_autodriller_on_the_simulator.py);
3. ``drilling``: mode ``wob`` (N) or ``torque`` (N m): a PI gives the block velocity, its
   integral on the error to the setpoint and its proportional part on the measured value since
   the tag (an I-P: no zero, so a setpoint step does not overshoot), within [0, ``max_rop``],
   the integral held while the output is at a limit and started at the velocity it lowered at.
   Mode ``rop`` (m/s) lowers the block at the setpoint, capped by ``max_rop``.

With the line and string as one axial spring of stiffness ``k`` (N/m) and a bit drilling at
``rop = c WOB + r0`` (c in m/(N s)), the WOB under the PI obeys

    W'' + k (kp + c) W' + k ki W = k ki W_set,

a second-order response without zero of natural frequency ``sqrt(k ki)`` and damping
``k (kp + c) / (2 sqrt(k ki))``: :func:`tuned_gains` places them. The Tucker-Wang law
drilling at speed ``w`` gives ``c = a2`` (its forward form ``rop = a2 WOB - a1 + a3 w`` once
``w`` is well above the regularization) and a torque on bit rising by ``a4 a2 / w`` (m) per
newton of WOB: in torque mode the gains are divided by it (:func:`tuned_settings`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from drillstring_ros.config import Config

MODES = ('wob', 'rop', 'torque')
BANDWIDTH = 0.5  # rad/s, natural frequency of the WOB loop: settles in ~4 / (0.9 * 0.5) = 9 s
DAMPING = 0.9  # damping ratio of the WOB loop: overshoot exp(-pi 0.9 / sqrt(1 - 0.81)) = 0.2 %


@dataclass(frozen=True)
class Settings:
    """The auto-driller's settings (SI units; see the module docstring)."""

    kp: float  # (m/s) per unit of the setpoint (N or N m)
    ki: float  # (m/s) per unit of the setpoint and second
    mode: str = 'wob'
    setpoint: float = 100.0e3  # N (wob), m/s (rop) or N m (torque)
    max_rop: float = 0.01  # m/s
    approach_speed: float = 0.05  # m/s, off bottom
    approach_time: float = 4.0  # s, of the ramp to approach_speed (two axial periods)
    tag_wob: float = 10.0e3  # N of surface WOB that tells the tag
    tare_time: float = 1.0  # s
    off_bottom_hook_load: float = math.nan  # N; NaN: tared
    off_bottom_torque: float = math.nan  # N m; NaN: tared


def settings_problem(s: Settings) -> str | None:
    """Why the settings cannot be used (one line naming the setting), or None."""
    if s.mode not in MODES:
        return f'mode: {s.mode!r} is not one of {", ".join(MODES)}'
    positive = {'max_rop', 'approach_speed', 'tag_wob'}
    for name in (
        'setpoint',
        'max_rop',
        'kp',
        'ki',
        'approach_speed',
        'approach_time',
        'tag_wob',
        'tare_time',
    ):
        value = getattr(s, name)
        if not (math.isfinite(value) and (value > 0.0 if name in positive else value >= 0.0)):
            return f'{name}: {value!r} must be finite and {"> 0" if name in positive else ">= 0"}'
    return None


def axial_stiffness(config: Config, line_stiffness: float = math.inf) -> float:
    """The stiffness (N/m) between the block and the bit: the drill line and each section of
    the string (E A / length) in series."""
    compliance = 0.0 if math.isinf(line_stiffness) else 1.0 / line_stiffness
    for section in config.geometry.sections:
        area = math.pi / 4.0 * (section.outer_diameter**2 - section.inner_diameter**2)
        compliance += section.length / (config.material.young_modulus * area)
    return 1.0 / compliance


def line_stiffness(config: Config) -> float:
    """The drill line's axial stiffness (N/m): ``hoisting.line_stiffness`` under the block
    model, infinite under the paper's commanded hook load."""
    hoisting = config.hoisting
    return hoisting.line_stiffness if hoisting.model == 'block' else math.inf


def tuned_gains(
    stiffness: float, rop_gain: float, bandwidth: float = BANDWIDTH, damping: float = DAMPING
) -> tuple[float, float]:
    """(kp (m/s)/N, ki (m/s)/(N s)) placing the WOB loop's natural frequency (rad/s) and
    damping ratio for a spring of ``stiffness`` (N/m) and a bit of ``rop_gain`` (m/(N s))."""
    ki = bandwidth**2 / stiffness
    kp = max(0.0, 2.0 * damping * bandwidth / stiffness - rop_gain)
    return kp, ki


def tuned_settings(
    config: Config, line_stiffness: float = math.inf, speed: float | None = None, **values
) -> Settings:
    """Settings with the gains of :func:`tuned_gains` for the string of ``config`` hanging on a
    line of ``line_stiffness`` (N/m) and its bit-rock law at ``speed`` (rad/s; the configured
    top speed), in the unit of ``values['mode']``; ``values`` the other settings."""
    law = config.bit_rock
    kp, ki = tuned_gains(axial_stiffness(config, line_stiffness), law.a2)
    if values.get('mode') == 'torque':
        per_wob = law.a4 * law.a2 / (speed or config.operation.top_speed)
        kp, ki = kp / per_wob, ki / per_wob
    return Settings(kp, ki, **values)


class AutoDriller:
    """The law (see the module docstring); :meth:`command` gives the block velocity."""

    def __init__(self, settings: Settings) -> None:
        problem = settings_problem(settings)
        if problem is not None:
            raise ValueError(problem)
        self.settings = settings
        self.reset()

    def reset(self) -> None:
        """Start again from the tare (a new run)."""
        s = self.settings
        self.phase = 'tare'
        self.hook_off = s.off_bottom_hook_load
        self.torque_off = s.off_bottom_torque
        self.tag_time = math.nan
        self._sums = [0.0, 0.0, 0]
        self._start: float | None = None
        self._last: float | None = None
        self._integral = 0.0
        self._from = 0.0  # the controlled value at the tag
        self._velocity = 0.0
        self._lowered_from: float | None = None  # s, the lowering's start
        if not (math.isnan(self.hook_off) or math.isnan(self.torque_off)):
            self.phase = 'lowering'

    def change(self, **values: float | str) -> None:
        """New settings at run time (``setpoint``, ``max_rop``, ``mode``...); ValueError (one
        line) when they cannot be used. A new mode restarts the integral from the velocity."""
        settings = dataclasses.replace(self.settings, **values)
        problem = settings_problem(settings)
        if problem is not None:
            raise ValueError(problem)
        if settings.mode != self.settings.mode and self.settings.ki > 0.0:
            self._integral = self._velocity / max(settings.ki, 1e-300)
        self.settings = settings

    def surface_wob(self, hook_load: float) -> float:
        """The WOB a rig reads (N): the hook load below its off-bottom value (0 untared)."""
        return 0.0 if math.isnan(self.hook_off) else self.hook_off - hook_load

    def surface_tob(self, torque: float) -> float:
        """The torque on bit a rig reads (N m): the surface torque above its off-bottom value."""
        return 0.0 if math.isnan(self.torque_off) else torque - self.torque_off

    def command(self, t: float, hook_load: float, surface_torque: float) -> float:
        """The block velocity (m/s, positive lowers) for the measurements at time ``t`` (s)."""
        if self._last is not None and t < self._last:
            self.reset()
        if t == self._last:
            return self._velocity
        dt = 0.0 if self._last is None else t - self._last
        self._last = t
        s = self.settings
        if self.phase == 'tare':
            self._tare(t, hook_load, surface_torque)
            self._velocity = 0.0
        if self.phase == 'lowering':
            if self.surface_wob(hook_load) > s.tag_wob:
                self._tagged(t, hook_load, surface_torque)
            else:
                self._velocity = self._approach(t)
        if self.phase == 'drilling':
            self._velocity = self._drill(t, dt, hook_load, surface_torque)
        return self._velocity

    def _approach(self, t: float) -> float:
        """The lowering's block velocity (m/s) at ``t`` (s): the ramp, then approach_speed."""
        s = self.settings
        if self._lowered_from is None:
            self._lowered_from = t
        ramp = t - self._lowered_from
        if ramp >= s.approach_time:
            return s.approach_speed
        return s.approach_speed * ramp / s.approach_time

    def _tare(self, t: float, hook_load: float, torque: float) -> None:
        if self._start is None:
            self._start = t
        self._sums[0] += hook_load
        self._sums[1] += torque
        self._sums[2] += 1
        if t - self._start >= self.settings.tare_time:
            n = self._sums[2]
            if math.isnan(self.hook_off):
                self.hook_off = self._sums[0] / n
            if math.isnan(self.torque_off):
                self.torque_off = self._sums[1] / n
            self.phase = 'lowering'

    def _measured(self, hook_load: float, torque: float) -> float:
        if self.settings.mode == 'torque':
            return self.surface_tob(torque)
        return self.surface_wob(hook_load)

    def _tagged(self, t: float, hook_load: float, torque: float) -> None:
        self.phase = 'drilling'
        self.tag_time = t
        self._from = self._measured(hook_load, torque)
        s = self.settings
        speed = min(s.approach_speed, s.max_rop)  # continues as it lowered, within the cap
        self._integral = speed / s.ki if s.ki > 0.0 else 0.0

    def _drill(self, t: float, dt: float, hook_load: float, torque: float) -> float:
        s = self.settings
        if s.mode == 'rop':
            return min(s.setpoint, s.max_rop)
        measured = self._measured(hook_load, torque)
        error = s.setpoint - measured
        integral = self._integral + error * dt
        velocity = s.ki * integral - s.kp * (measured - self._from)
        clipped = min(max(velocity, 0.0), s.max_rop)
        winding = (velocity > s.max_rop and error > 0.0) or (velocity < 0.0 and error < 0.0)
        if not winding:  # the integral held while it would wind further into a limit
            self._integral = integral
        return clipped
