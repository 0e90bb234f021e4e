"""Torsional figures of the string from its configuration: wave impedance and first frequency.

A uniform section of polar moment ``Ip`` (m^4) carries torsional waves at the speed
``c = sqrt(G / rho)`` with the characteristic impedance ``Z = G Ip / c = Ip sqrt(G rho)``
(N m s/rad): a wave of angular speed ``w`` carries the torque ``Z w``. The first torsional
frequency is that of the string held at the top and free at the bit (the stick-slip frequency
with a stiff top drive), from the exact transfer matrices of the uniform sections.
"""

from __future__ import annotations

import math

from drillstring_ros.config import Config, Section

FREQUENCY_SCAN = 1.0e-3  # relative step of the root bracketing, in units of c / L


def polar_moment(section: Section) -> float:
    """Polar moment of area of a tubular section, m^4."""
    return math.pi / 32.0 * (section.outer_diameter**4 - section.inner_diameter**4)


def impedance(config: Config, section: Section | None = None) -> float:
    """Torsional characteristic impedance Ip sqrt(G rho) of ``section`` (N m s/rad); by default
    the top section, the one the top drive turns."""
    m = config.material
    s = config.geometry.sections[0] if section is None else section
    return polar_moment(s) * math.sqrt(m.shear_modulus * m.density)


def wave_speed(config: Config) -> float:
    """Torsional wave speed sqrt(G / rho), m/s."""
    m = config.material
    return math.sqrt(m.shear_modulus / m.density)


def _bit_torque(config: Config, omega: float) -> float:
    """Torque at the free bit of the string held at the top, for a unit top torque, at the
    angular frequency ``omega`` (rad/s): zero at a natural frequency."""
    c = wave_speed(config)
    theta, torque = 0.0, 1.0
    for s in config.geometry.sections:
        z = omega * impedance(config, s)
        k = omega * s.length / c
        theta, torque = (
            theta * math.cos(k) + torque * math.sin(k) / z,
            -theta * z * math.sin(k) + torque * math.cos(k),
        )
    return torque


def first_frequency(config: Config) -> float:
    """First torsional natural frequency of the string held at the top, free at the bit, rad/s
    (steel, no fluid inertia, no damping)."""
    c = wave_speed(config)
    step = FREQUENCY_SCAN * c / config.geometry.length
    lo, f_lo = step, _bit_torque(config, step)
    while True:
        hi = lo + step
        f_hi = _bit_torque(config, hi)
        if f_hi * f_lo <= 0.0:
            break
        lo, f_lo = hi, f_hi
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        f_mid = _bit_torque(config, mid)
        if f_mid * f_lo <= 0.0:
            hi = mid
        else:
            lo, f_lo = mid, f_mid
    return 0.5 * (lo + hi)


def first_period(config: Config) -> float:
    """Period of the first torsional mode, s."""
    return 2.0 * math.pi / first_frequency(config)
