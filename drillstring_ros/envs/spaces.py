"""The spaces of one sub-environment, in SI units, and the configuration an env is built on."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gymnasium import spaces

from drillstring_ros.config import Config, load_config
from drillstring_ros.envs.rows import EnvRows


def env_config(config: Config | str | Path | None) -> Config:
    """``config`` itself, the configuration file at that path, or the defaults (None)."""
    return config if isinstance(config, Config) else load_config(config)


def action_space(rows: EnvRows) -> spaces.Box:
    """The commands (``rows.ACTIONS``): the top-drive speed setpoint in [0, max_top_speed]
    rad/s."""
    return spaces.Box(np.zeros_like(rows.max_setpoint), rows.max_setpoint, dtype=np.float64)


def observation_space(rows: EnvRows) -> spaces.Box:
    """The observed signals (``rows.signals``), unbounded (rad/s, N m, N; m/s)."""
    n = len(rows.signals)
    return spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float64)
