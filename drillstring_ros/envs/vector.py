"""N drill strings as a native gymnasium vector environment: one batch (``envs.rows``), one
compiled call per step for all sub-environments, each with its own command."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from drillstring_ros.config import Config
from drillstring_ros.envs.rows import MAX_SEED, EnvRows, checked_seed
from drillstring_ros.envs.spaces import action_space, env_config, observation_space

# The info arrays of every sub-environment at every step (``EnvRows.step``).
INFOS = ('rop', 'severity', 'reward_rop', 'reward_severity', 'time', 'clipped')


class DrillStringVectorEnv(VectorEnv):
    """``num_envs`` sub-environments of ``single.DrillStringEnv`` (same arguments) in one
    batch: row i is the single env run alone with the same seeds and actions, bit for bit.

    ``reset(seed=s)`` seeds sub-env i with s + i. Autoreset NEXT_STEP: the step after a
    sub-env's episode ends resets it (seed drawn from the env's generator) and ignores its
    action. Infos are arrays with their ``_name`` masks; ``failure`` is set for the sub-envs
    whose solver failed in the step (truncated), the others run on.
    """

    metadata = {'render_modes': [], 'autoreset_mode': AutoresetMode.NEXT_STEP}

    def __init__(
        self, num_envs: int = 1, config: Config | str | Path | None = None, **settings: Any
    ) -> None:
        """``settings``: the keyword arguments of ``rows.EnvRows`` (control_period,
        episode_length, ground_truth, severity_weight, window, delta)."""
        self.rows = EnvRows(env_config(config), int(num_envs), **settings)
        self.num_envs = self.rows.rows
        self.control_period = self.rows.control_period
        self.single_action_space = action_space(self.rows)
        self.single_observation_space = observation_space(self.rows)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        """Every sub-env at the start of an episode (``rows.EnvRows.reset_row`` for the
        options, the same for all); info ``seed`` the seed of each."""
        if seed is not None:
            seed = checked_seed(seed, self.num_envs)
        super().reset(seed=seed)
        if seed is None:
            seeds = self._draw_seeds(self.num_envs)
        else:
            seeds = seed + np.arange(self.num_envs)
        obs = np.array([self.rows.reset_row(r, int(s), options) for r, s in enumerate(seeds)])
        self._autoreset[:] = False
        self._started = True
        return obs, {'seed': seeds, '_seed': np.ones(self.num_envs, dtype=bool)}

    def step(self, actions: np.ndarray) -> tuple:
        """One control period of every sub-env at its action (num_envs, 1), rad/s."""
        if not self._started:
            raise RuntimeError('call reset before step')
        resetting = self._autoreset.copy()
        out = self.rows.step(actions, resetting)
        obs, reward, truncated = out['obs'], out['reward'], out['truncated']
        seeds = self._draw_seeds(int(resetting.sum()))
        for r, seed in zip(np.flatnonzero(resetting), seeds, strict=True):
            obs[r] = self.rows.reset_row(int(r), int(seed), None)
        reward[resetting] = 0.0
        truncated[resetting] = False
        terminated = np.zeros(self.num_envs, dtype=bool)
        self._autoreset = terminated | truncated
        stepped = ~resetting
        infos = {name: out[name] for name in INFOS}
        infos.update({f'_{name}': stepped for name in INFOS})
        if resetting.any():
            infos['seed'] = seeds_of(resetting, seeds)
            infos['_seed'] = resetting
        failed = (out['failure'] != '') & truncated
        if failed.any():
            infos['failure'] = np.where(failed, out['failure'], None)
            infos['_failure'] = failed
        return obs, reward, terminated, truncated, infos

    def _draw_seeds(self, n: int) -> np.ndarray:
        """n germ seeds from the env's generator."""
        return self.np_random.integers(0, MAX_SEED + 1, size=n)


def seeds_of(mask: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """An array of ``mask``'s length with ``seeds`` at its set entries (0 elsewhere)."""
    out = np.zeros(mask.size, dtype=np.int64)
    out[mask] = seeds
    return out
