"""One drill string as a gymnasium environment: a batch of one row (``envs.rows``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from drillstring_ros.config import Config
from drillstring_ros.envs.rows import MAX_SEED, EnvRows, checked_seed
from drillstring_ros.envs.spaces import action_space, env_config, observation_space


class DrillStringEnv(gym.Env):
    """The paper's drill string driven by its top-drive speed setpoint (rad/s), observed at the
    surface (``envs.rows``); ``reset(seed=s)`` draws germ (s, 0, delta), the same realization
    for the same seed. ``control_period`` (s) is a multiple of the configuration's dt; an
    episode is truncated after ``episode_length`` s or at a solver failure (its text in
    ``info['failure']``). Actions outside the space are clipped to it (``info['clipped']``),
    non-finite ones refused (ValueError)."""

    metadata = {'render_modes': []}

    def __init__(self, config: Config | str | Path | None = None, **settings: Any) -> None:
        """``settings``: the keyword arguments of ``rows.EnvRows`` (control_period,
        episode_length, ground_truth, severity_weight, window, delta)."""
        self.rows = EnvRows(env_config(config), 1, **settings)
        self.control_period = self.rows.control_period
        self.action_space = action_space(self.rows)
        self.observation_space = observation_space(self.rows)
        self._started = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        """A new episode (``rows.EnvRows.reset_row`` for the options); without a seed, the
        germ's seed is drawn from the env's generator."""
        if seed is not None:
            seed = checked_seed(seed, 1)
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(0, MAX_SEED + 1))
        self._started = True
        return self.rows.reset_row(0, seed, options), {'seed': seed}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        """One control period at ``action`` (rad/s); info: rop (m/s), severity, reward_rop,
        reward_severity, time (s), clipped, and failure when the solver failed."""
        if not self._started:
            raise RuntimeError('call reset before step')
        out = self.rows.step(np.reshape(np.asarray(action, dtype=float), (1, -1)), _IDLE)
        info = {
            name: out[name][0].item()
            for name in ('rop', 'severity', 'reward_rop', 'reward_severity', 'time', 'clipped')
        }
        if out['failure'][0]:
            info['failure'] = out['failure'][0]
        return out['obs'][0], float(out['reward'][0]), False, bool(out['truncated'][0]), info


_IDLE = np.zeros(1, dtype=bool)
