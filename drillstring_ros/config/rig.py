"""The rig's configuration sections: hoisting (hook load or travelling block) and the formation
layers by measured depth (``defaults.yaml``: the meaning and source of every value)."""

from __future__ import annotations

from dataclasses import dataclass, field

from drillstring_ros.config.kinds import INF, ConfigError
from drillstring_ros.config.kinds import integer as _int
from drillstring_ros.config.kinds import number as _num

COEFFICIENTS = ('a1', 'a2', 'a3', 'a4', 'a5')  # the bit-rock law's, as in BitRock


@dataclass(frozen=True)
class Hoisting:
    """hook_load: the paper's commanded hook force; block: a travelling block of mass
    ``block_mass`` hung on the drill line (an axial spring of ``line_stiffness``), its velocity
    commanded within ``max_block_speed`` and ``max_block_accel``."""

    model: str = field(metadata={'choices': ('hook_load', 'block')})
    line_stiffness: float = _num(0.0, lo_open=True, unit='N/m')
    block_mass: float = _num(0.0, unit='kg')
    max_block_speed: float = _num(0.0, lo_open=True, unit='m/s')
    max_block_accel: float = _num(0.0, lo_open=True, unit='m/s^2')


def _coefficient(unit: str):
    """An optional positive bit-rock coefficient (None: the bit_rock section's)."""
    return field(default=None, metadata={'range': (0.0, INF, True, False), 'unit': unit})


@dataclass(frozen=True)
class Layer:
    """Rock from measured depth ``top`` (m) down to the next layer's top: the bit-rock
    coefficients it changes (None: those of the bit_rock section)."""

    name: str
    top: float = _num(0.0, unit='m')
    a1: float | None = _coefficient('m/s')
    a2: float | None = _coefficient('m/(N s)')
    a3: float | None = _coefficient('m/rad')
    a4: float | None = _coefficient('N rad')
    a5: float | None = _coefficient('N m')

    def changes(self) -> dict[str, float]:
        """The coefficients this layer sets, by name."""
        return {k: getattr(self, k) for k in COEFFICIENTS if getattr(self, k) is not None}


@dataclass(frozen=True)
class Formation:
    layers: tuple[Layer, ...]


def check_formation(formation: Formation) -> None:
    """ConfigError (one line naming the key) unless the layer tops increase and the names
    differ."""
    layers = formation.layers
    for i in range(1, len(layers)):
        if layers[i].top <= layers[i - 1].top:
            raise ConfigError(
                f'formation.layers[{i}].top: {layers[i].top} m must be deeper than the top of '
                f'formation.layers[{i - 1}] ({layers[i - 1].top} m): tops increasing'
            )
    names = [layer.name for layer in layers]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise ConfigError(f'formation.layers[{i}].name: {name!r} is already a layer name')


@dataclass(frozen=True)
class SensorNoise:  # standard deviations of the rig's surface sensors' Gaussian noise
    hook_load: float = _num(0.0, unit='N')
    surface_torque: float = _num(0.0, unit='N m')
    top_drive_speed: float = _num(0.0, unit='rad/s')
    block_position: float = _num(0.0, unit='m')
    bit_depth: float = _num(0.0, unit='m')
    hole_depth: float = _num(0.0, unit='m')


@dataclass(frozen=True)
class Mwd:  # MWD mud-pulse telemetry: a report of each period (s), received delay s late
    period: float = _num(0.0, 3600.0, lo_open=True, unit='s')
    delay: float = _num(0.0, 3600.0, unit='s')


@dataclass(frozen=True)
class Sensors:  # what a rig measures (messages/sensors.py); seed -1: the run's seed
    noise: SensorNoise
    seed: int = _int(-1, 2**63 - 1)
    mwd: Mwd
