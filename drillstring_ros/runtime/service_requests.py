"""The service calls the stepping loop answers from its own thread (resets and steps) and the
reset policy."""

from __future__ import annotations

import dataclasses
import threading
from typing import Any

from drillstring_ros.config import Config, config_to_dict
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.runtime.options import build_config
from drillstring_ros.stream import Sample

MAX_STEP_PERIODS = 1_000_000  # control periods one step request may ask for (10^4 s at 100 Hz)


@dataclasses.dataclass
class ResetRequest:
    """A reset: ``state`` back to the initial state (the germ as parameter ``reset_germ``
    says), ``time`` back to node time 0; ``done`` is set when ``ok`` and ``message`` hold the
    answer."""

    state: bool = True
    time: bool = False
    done: threading.Event = dataclasses.field(default_factory=threading.Event)
    ok: bool = False
    message: str = 'the simulation has stopped'


@dataclasses.dataclass
class StepRequest:
    """A ``~/step`` call: ``periods`` control periods still to run while paused; ``done`` is
    set when they ran (or the run stopped), ``message`` holds the answer."""

    periods: int
    done: threading.Event = dataclasses.field(default_factory=threading.Event)
    ok: bool = False
    message: str = 'the simulation has stopped'


def reset_simulator(
    sim: Simulator, config: Config, values: dict[str, Any], same_germ: bool = False
) -> tuple[Simulator, Config, Sample, str]:
    """The reset policy: a new germ on the kept model when only the seed, the realization or
    delta change, a new simulator when the rest of the configuration ``values`` give does;
    otherwise the next realization of the germ (``same_germ``: the one in use).
    Returns (simulator, configuration, initial sample, what changed)."""
    new_config = build_config(values)
    old, new = config_to_dict(config), config_to_dict(new_config)
    for d in (old, new):
        d['uncertainty'].pop('seed')
        delta = d['uncertainty'].pop('delta')
    seed = values['seed']
    if old != new:
        sim = Simulator(new_config, seed=seed)
        sample, what = sim.sample(), 'new configuration'
    elif delta != sim.config.uncertainty.delta:
        sample, what = sim.reset(seed=seed, realization=0, delta=delta), 'new configuration'
    elif seed != sim.seed:
        sample, what = sim.reset(seed=seed, realization=0), f'seed {seed}'
    else:
        step = 0 if same_germ else 1
        sample, what = sim.reset(realization=sim.realization + step), 'same configuration'
    if delta > 0:
        what += f', realization {sim.realization} (delta {delta:g})'
    return sim, new_config, sample, what
