"""Configuration: frozen dataclasses loaded from YAML, merged over the defaults, validated once.

Every number is in SI units. Errors name the offending key (``geometry.sections[1].length``)
and the allowed range.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from drillstring_ros.config.kinds import SHORT_NAME, ConfigError, check_number, shown
from drillstring_ros.config.kinds import integer as _int
from drillstring_ros.config.kinds import number as _num
from drillstring_ros.config.rig import (
    Formation,
    Hoisting,
    Layer,
    Mwd,
    SensorNoise,
    Sensors,
    check_formation,
)
from drillstring_ros.stream import speed_refusal

INF = math.inf
# Germ dispersion bound sqrt((n + 1) / (n + 5)), n = 2: E{||G^-1||_F^2} finite (dynamics/bit/).
DELTA_MAX = math.sqrt(3.0 / 7.0)


@dataclass(frozen=True)
class Section:
    """A uniform tubular section of the string."""

    name: str
    length: float = _num(0.0, lo_open=True, unit='m')
    outer_diameter: float = _num(0.0, lo_open=True, unit='m')
    inner_diameter: float = _num(0.0, unit='m')


@dataclass(frozen=True)
class Geometry:
    sections: tuple[Section, ...]
    borehole_diameter: float = _num(0.0, lo_open=True, unit='m')

    @property
    def length(self) -> float:
        """Total string length, m."""
        return sum(s.length for s in self.sections)


@dataclass(frozen=True)
class Material:
    young_modulus: float = _num(0.0, lo_open=True, unit='Pa')
    density: float = _num(0.0, lo_open=True, unit='kg/m^3')
    poisson_ratio: float = _num(-1.0, 0.5, lo_open=True, hi_open=True)
    shear_factor: float = _num(0.0, 1.0, lo_open=True)

    @property
    def shear_modulus(self) -> float:
        """G = E / (2 (1 + nu)), Pa."""
        return self.young_modulus / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True)
class Fluid:
    density: float = _num(0.0, 5000.0, unit='kg/m^3')
    inlet_speed: float = _num(0.0, 50.0, unit='m/s')
    drag_coefficient: float = _num(0.0, 1.0)
    viscous_damping: float = _num(0.0, unit='N s/m^2')
    pressure_model: str = field(metadata={'choices': ('effective', 'paper')})


@dataclass(frozen=True)
class BitRock:
    a1: float = _num(0.0, unit='m/s')
    a2: float = _num(0.0, lo_open=True, unit='m/(N s)')
    a3: float = _num(0.0, unit='m/rad')
    a4: float = _num(0.0, unit='N rad')
    a5: float = _num(0.0, unit='N m')
    regularization: float = _num(0.0, lo_open=True, unit='rad/s')


@dataclass(frozen=True)
class Contact:
    stiffness: float = _num(0.0, unit='N/m')
    friction: float = _num(0.0, 2.0)
    smoothing_speed: float = _num(0.0, lo_open=True, unit='rad/s')


@dataclass(frozen=True)
class Stabilizer:
    position: float = _num(0.0, unit='m')
    stiffness: float = _num(0.0, unit='N/m')


@dataclass(frozen=True)
class Damping:
    alpha: float = _num(0.0, unit='1/s')
    beta: float = _num(0.0, unit='s')


@dataclass(frozen=True)
class Modes:
    lateral: int = _int(0)
    torsional: int = _int(0)
    axial: int = _int(0)


@dataclass(frozen=True)
class Discretization:
    elements: int = _int(2, 2000)
    modes: Modes
    gauss_points: int = _int(2, 8)
    torsional_basis: str = field(metadata={'choices': ('free_free', 'held_top')})


@dataclass(frozen=True)
class Physics:
    lateral: bool
    finite_strain: bool
    gyroscopic: bool
    impacts: bool
    bit_rock: bool


@dataclass(frozen=True)
class Operation:
    top_speed: float = _num(0.0, 100.0, unit='rad/s')
    initial_wob: float = _num(0.0, unit='N')
    initial_lateral_deflection: float = _num(0.0, unit='m')
    initial_lateral_shape: str = field(metadata={'choices': ('bow', 'lowest_mode')})
    initial_twist: bool
    max_top_speed: float = _num(0.0, 100.0, lo_open=True, unit='rad/s')
    max_top_accel: float = _num(0.0, lo_open=True, unit='rad/s^2')
    max_wob: float = _num(0.0, lo_open=True, unit='N')
    wob_rate: float = _num(0.0, lo_open=True, unit='N/s')
    wob_stiffness_step: float = _num(0.0, lo_open=True, unit='N')
    start: str = field(metadata={'choices': ('on_bottom', 'off_bottom')})
    off_bottom_clearance: float = _num(0.0, lo_open=True, unit='m')


@dataclass(frozen=True)
class TopDrive:
    """The top drive: kinematic (speed imposed, rate-limited by operation.max_top_accel) or a
    rotor with a PI speed loop and a motor torque limit (dynamics/top_drive.py)."""

    model: str = field(metadata={'choices': ('kinematic', 'pi')})
    inertia: float = _num(0.0, lo_open=True, unit='kg m^2')
    kp: float = _num(0.0, lo_open=True, unit='N m s/rad')
    ki: float = _num(0.0, lo_open=True, unit='N m/rad')
    max_torque: float = _num(0.0, lo_open=True, unit='N m')


@dataclass(frozen=True)
class Integrator:
    dt: float = _num(1e-6, 0.05, unit='s')
    tolerance: float = _num(1e-14, 1e-2)
    max_iterations: int = _int(1, 1000)
    newmark_beta: float = _num(0.0, 0.5, lo_open=True)
    newmark_gamma: float = _num(0.5, 1.0)


@dataclass(frozen=True)
class Uncertainty:
    delta: float = _num(0.0, DELTA_MAX, hi_open=True)
    seed: int = _int(0, 2**63 - 1)


@dataclass(frozen=True)
class Config:
    """The whole model configuration (see ``defaults.yaml`` for the meaning of every key)."""

    geometry: Geometry
    material: Material
    gravity: float = _num(0.0, 100.0, unit='m/s^2')
    fluid: Fluid
    bit_rock: BitRock
    contact: Contact
    stabilizers: tuple[Stabilizer, ...]
    damping: Damping
    discretization: Discretization
    physics: Physics
    operation: Operation
    top_drive: TopDrive
    integrator: Integrator
    uncertainty: Uncertainty
    hoisting: Hoisting
    formation: Formation
    sensors: Sensors


def _build(cls: type, data: Any, key: str):
    if not isinstance(data, dict):
        raise ConfigError(f'{key or "configuration"}: expected a mapping, got {shown(data)}')
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        where = f'{key}.' if key else ''
        name = unknown[0] if SHORT_NAME.fullmatch(str(unknown[0])) else shown(unknown[0])
        raise ConfigError(f'{where}{name}: unknown key (allowed: {", ".join(known)})')
    values = {}
    for name, f in known.items():
        sub = f'{key}.{name}' if key else name
        if name not in data and f.default is None:
            values[name] = None  # an optional key
            continue
        if name not in data:
            raise ConfigError(f'{sub}: missing')
        values[name] = _value(f, data[name], sub)
    return cls(**values)


def _value(f: dataclasses.Field, value: Any, key: str):
    if value is None and f.default is None:
        return None  # an optional key left unset
    kind = f.type if isinstance(f.type, str) else f.type.__name__
    if kind.startswith('tuple['):
        items = {'Section': Section, 'Stabilizer': Stabilizer, 'Layer': Layer}
        item = items[kind[6:].split(',')[0].strip(' ]')]
        if not isinstance(value, list):
            raise ConfigError(f'{key}: expected a list, got {shown(value)}')
        return tuple(_build(item, v, f'{key}[{i}]') for i, v in enumerate(value))
    if dataclasses.is_dataclass(section := globals().get(kind)):  # a nested section
        return _build(section, value, key)
    if kind == 'bool':
        if not isinstance(value, bool):
            raise ConfigError(f'{key}: expected true or false, got {shown(value)}')
        return value
    if kind == 'str':
        choices = f.metadata.get('choices')
        if not isinstance(value, str) or not value:
            raise ConfigError(f'{key}: expected a non-empty string, got {shown(value)}')
        if choices and value not in choices:
            raise ConfigError(f'{key}: {shown(value)} is not one of {", ".join(choices)}')
        return value
    return check_number(key, value, dict(f.metadata))


_NESTED = {
    c.__name__: c
    for c in (
        Geometry,
        Material,
        Fluid,
        BitRock,
        Contact,
        Damping,
        Modes,
        Discretization,
        Physics,
        Operation,
        TopDrive,
        Integrator,
        Uncertainty,
        Hoisting,
        Formation,
        Sensors,
        SensorNoise,
        Mwd,
    )
}


def _merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def _cross_checks(cfg: Config) -> None:
    g = cfg.geometry
    if not g.sections:
        raise ConfigError('geometry.sections: at least one section is needed')
    for i, s in enumerate(g.sections):
        key = f'geometry.sections[{i}]'
        if s.inner_diameter >= s.outer_diameter:
            raise ConfigError(
                f'{key}.inner_diameter: {s.inner_diameter} must be smaller than '
                f'outer_diameter {s.outer_diameter} m'
            )
        if s.outer_diameter >= g.borehole_diameter:
            raise ConfigError(
                f'{key}.outer_diameter: {s.outer_diameter} must be smaller than '
                f'geometry.borehole_diameter {g.borehole_diameter} m'
            )
    if cfg.discretization.elements < len(g.sections):
        raise ConfigError(
            f'discretization.elements: {cfg.discretization.elements} is fewer than the '
            f'{len(g.sections)} sections'
        )
    for i, st in enumerate(cfg.stabilizers):
        if st.position > g.length:
            raise ConfigError(
                f'stabilizers[{i}].position: {st.position} is outside the string [0, {g.length}] m'
            )
    d = cfg.discretization
    n_nodes = d.elements + 1
    limits = {'lateral': 2 * (2 * n_nodes - 3), 'torsional': d.elements, 'axial': d.elements}
    for family, limit in limits.items():
        if getattr(d.modes, family) > limit:
            raise ConfigError(
                f'discretization.modes.{family}: {getattr(d.modes, family)} is more than the '
                f'{limit} elastic {family} modes of a {d.elements}-element mesh'
            )
    if reason := speed_refusal(cfg.operation.top_speed, cfg.operation.max_top_speed):
        raise ConfigError(f'operation.top_speed: {reason}')


def default_dict() -> dict:
    """The shipped defaults as a plain mapping."""
    text = resources.files('drillstring_ros').joinpath('defaults.yaml').read_text()
    return yaml.safe_load(text)


def config_from_dict(data: dict) -> Config:
    """Validate a mapping (merged over the defaults) into a Config."""
    if not isinstance(data, dict):
        raise ConfigError(f'configuration: expected a mapping, got {shown(data)}')
    cfg = _build(Config, _merge(default_dict(), data), '')
    _cross_checks(cfg)
    check_formation(cfg.formation)
    return cfg


def read_yaml(path: str | Path, what: str = 'config file', error: type = ConfigError) -> Any:
    """The YAML document of a file; ``error`` (one line, with ``what`` and the path) if it
    cannot be read, is not UTF-8 or is not valid YAML."""
    p = Path(path)
    try:
        return yaml.safe_load(p.read_text(encoding='utf-8'))
    except OSError as exc:
        raise error(f'{what} {p}: {exc.strerror or exc}') from None
    except UnicodeDecodeError as exc:
        raise error(
            f'{what} {p}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} '
            f'at offset {exc.start})'
        ) from None
    except yaml.YAMLError as exc:
        raise error(f'{what} {p}: not valid YAML ({yaml_problem(exc)})') from None


def yaml_problem(exc: yaml.YAMLError) -> str:
    """A YAML error on one line: the problem and where (1-based line and column)."""
    problem, mark = getattr(exc, 'problem', None), getattr(exc, 'problem_mark', None)
    if problem and mark is not None:
        return f'{problem} at line {mark.line + 1}, column {mark.column + 1}'
    return ' '.join(str(exc).split())


def load_config(path: str | Path | None = None, overrides: dict | None = None) -> Config:
    """Load a YAML configuration (defaults when ``path`` is None), with optional overrides."""
    data: dict = {}
    if path is not None:
        data = {} if (loaded := read_yaml(path)) is None else loaded
        if not isinstance(data, dict):
            raise ConfigError(f'config file {Path(path)}: expected a mapping at the top level')
    if overrides:
        data = _merge(data, overrides)
    return config_from_dict(data)


def config_to_dict(cfg: Config) -> dict:
    """A plain mapping of the configuration (lists for sequences), suitable for YAML/JSON."""

    def conv(v):
        if dataclasses.is_dataclass(v):
            return {f.name: conv(getattr(v, f.name)) for f in fields(v)}
        return [conv(x) for x in v] if isinstance(v, tuple) else v

    return conv(cfg)


def replace(cfg: Config, **changes: dict) -> Config:
    """A new validated Config with nested changes, e.g. ``replace(cfg, fluid={'density': 0})``."""
    return config_from_dict(_merge(config_to_dict(cfg), changes))
