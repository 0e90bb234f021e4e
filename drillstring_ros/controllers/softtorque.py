"""Torque-feedback stick-slip mitigation (SoftTorque / ZTorque family), without ROS.

Principle (Halsey, Kyllingstad & Kylling 1988; Kyllingstad & Nessjoen 2009; Dwars 2015): a
torsional wave reaching the top is absorbed, not reflected, when the top drive behaves like the
continuation of the drill pipe, i.e. when its speed moves with the torque as an upgoing wave in
a pipe of impedance ``Z`` does: ``dw = -dT / Z``. The law commands

    w_cmd = w_nominal - HP(T_top) / Z,

``HP`` a first-order high-pass of the top torque (N m, the torque the drive applies to the
string) that removes the mean drilling torque, so that the mean speed stays at the nominal
setpoint. ``Z = Ip sqrt(G rho)`` is the impedance of the top section (dynamics/torsion.py) and
the corner frequency is a fraction of the first torsional frequency, so that the high-pass
passes the stick-slip oscillation with little gain and phase error.

What a top drive reports is not always the string torque: the kinematic drive reports the
torque it applies to the string, the PI drive its motor torque ``T_m``, which exceeds it by the
rotor's inertia torque, ``T_s = T_m - J dw/dt`` (:class:`StringTorque`). Fed ``T_m`` itself,
the law and the stiff speed loop close a loop of gain ``kp / Z`` (23 with the defaults) that
diverges within a few control periods.
"""

from __future__ import annotations

import math

from drillstring_ros.config import Config
from drillstring_ros.model.torsion import first_frequency, impedance

# Corner of the high-pass as a fraction of the first torsional frequency: the gain at the
# first mode is 1 / sqrt(1 + 1/9) = 0.95 and the phase lead atan(1/3) = 18 degrees.
CORNER_FRACTION = 1.0 / 3.0


def default_corner(config: Config) -> float:
    """High-pass corner frequency of the law for ``config``, rad/s."""
    return CORNER_FRACTION * first_frequency(config)


class StringTorque:
    """The torque the drive applies to the string (N m) from successive top-drive states.

    ``inertia`` (kg m^2) is the rotor inertia of a drive that reports its motor torque (the PI
    drive), 0 for one that reports the string torque (the kinematic drive). Each call gives
    the reported torque (N m), the measured speed (rad/s) and the time since the last call
    (s); ``dw/dt`` is the speed's finite difference over it (0 on the first call).
    """

    def __init__(self, inertia: float = 0.0) -> None:
        if not (math.isfinite(inertia) and inertia >= 0.0):
            raise ValueError(f'inertia must be finite and >= 0 kg m^2, got {inertia}')
        self.inertia = float(inertia)
        self._speed: float | None = None

    @classmethod
    def from_config(cls, config: Config) -> StringTorque:
        """For the configured top drive: its rotor inertia with ``top_drive.model: pi``."""
        drive = config.top_drive
        return cls(drive.inertia if drive.model == 'pi' else 0.0)

    def reset(self) -> None:
        """Forget the last speed: the next call has no inertia torque."""
        self._speed = None

    def __call__(self, torque: float, speed: float, dt: float) -> float:
        """``torque - inertia dw/dt``, N m."""
        last, self._speed = self._speed, speed
        if last is None or dt <= 0.0 or self.inertia == 0.0:
            return torque
        return torque - self.inertia * (speed - last) / dt


class SoftTorque:
    """Speed correction from the high-passed top torque over the pipe's impedance.

    ``impedance`` N m s/rad, ``corner`` rad/s; commands are kept within [0, ``max_speed``]
    rad/s, the setpoints the simulator accepts. Each call gives the time step since the last
    one (s): the one-pole high-pass is discretised with its exact pole ``exp(-corner dt)``.
    ``string_torque`` turns the drive's reported state into the string torque the law acts on
    (:meth:`state_command`).
    """

    def __init__(
        self,
        impedance: float,
        corner: float,
        max_speed: float = math.inf,
        string_torque: StringTorque | None = None,
    ) -> None:
        if not (impedance > 0.0 and corner > 0.0 and max_speed > 0.0):
            raise ValueError(
                f'impedance, corner and max_speed must be positive, got {impedance}, {corner}, '
                f'{max_speed}'
            )
        self.impedance = float(impedance)
        self.corner = float(corner)
        self.max_speed = float(max_speed)
        self.string_torque = StringTorque() if string_torque is None else string_torque
        self._last: float | None = None
        self._high = 0.0

    @classmethod
    def from_config(cls, config: Config, corner: float | None = None) -> SoftTorque:
        """The law for ``config``: impedance of the top section, corner by default
        :func:`default_corner`, the configured top-speed limit, the string torque of the
        configured top drive."""
        corner = default_corner(config) if corner is None else corner
        return cls(
            impedance(config),
            corner,
            config.operation.max_top_speed,
            StringTorque.from_config(config),
        )

    @property
    def high_passed(self) -> float:
        """The last high-passed top torque, N m."""
        return self._high

    def reset(self) -> None:
        """Forget the filter state: the next torque starts the high-pass from zero."""
        self._last = None
        self._high = 0.0
        self.string_torque.reset()

    def correction(self, top_torque: float, dt: float) -> float:
        """Speed correction (rad/s) for the top torque (N m) ``dt`` s after the last one."""
        if self._last is not None:
            self._high = math.exp(-self.corner * dt) * (self._high + top_torque - self._last)
        self._last = top_torque
        return -self._high / self.impedance

    def command(self, nominal: float, top_torque: float, dt: float) -> float:
        """Speed setpoint (rad/s): ``nominal`` corrected for the top torque (N m) ``dt`` s
        after the last one, within [0, max_speed]."""
        return min(max(nominal + self.correction(top_torque, dt), 0.0), self.max_speed)

    def state_command(self, nominal: float, torque: float, speed: float, dt: float) -> float:
        """Speed setpoint (rad/s) from the top drive's reported torque (N m) and measured speed
        (rad/s) ``dt`` s after the last state: :meth:`command` on the string torque."""
        return self.command(nominal, self.string_torque(torque, speed, dt), dt)


class StampedSoftTorque:
    """The law on a stream of top-drive states stamped with simulated time (what the
    ``softtorque`` node runs): the high-pass advances by the stamp difference of successive
    states, a repeated stamp repeats the last command, a stamp that goes back (a simulator
    reset) restarts the filter; disabled, the ``nominal`` speed (rad/s) passes unchanged."""

    def __init__(self, law: SoftTorque, nominal: float, enabled: bool = True) -> None:
        self.law = law
        self.nominal = float(nominal)
        self.enabled = bool(enabled)
        self._last_stamp: float | None = None
        self._last_cmd = self.nominal

    def enable(self, on: bool) -> None:
        """Switch the law on or off; switching on restarts the filter from zero."""
        if on and not self.enabled:
            self.law.reset()
        self.enabled = bool(on)

    def command(self, t: float, torque: float, speed: float) -> float:
        """The speed setpoint (rad/s) answering the state stamped ``t`` (s): its torque (N m)
        and speed (rad/s)."""
        if self._last_stamp is not None and t < self._last_stamp:
            self.law.reset()
            self._last_stamp = None
        if t != self._last_stamp:
            if self.enabled:
                dt = 0.0 if self._last_stamp is None else t - self._last_stamp
                self._last_cmd = self.law.state_command(self.nominal, torque, speed, dt)
            else:
                self._last_cmd = self.nominal
            self._last_stamp = t
        return self._last_cmd
