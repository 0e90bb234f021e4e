"""The physics of N sub-environments: one batch of simulators (``dynamics.batch``), one compiled
call per control period, each row with its own top-drive setpoint, germ and episode clock.

A row's observation is what a rig sees at the surface at the end of the period: top-drive
speed (rad/s), surface torque (N m, applied by the top drive) and hook load (N); with
``ground_truth`` also the downhole values a rig does not see: bit speed (rad/s), WOB (N) and
ROP (m/s). The reward of a period is

    reward = mean ROP over the period / rop_scale - severity_weight * penalty,

``rop_scale`` the ROP of the mean bit law at the configured WOB and top speed (m/s), and
``penalty`` the stick-slip severity ``(max - min) / (2 mean)`` of the bit speed over the
trailing ``window`` s (``analysis.metrics.severity``), capped at ``SEVERITY_CAP`` (also when
the mean bit speed is not positive), so that a reward stays finite.
"""

from __future__ import annotations

import math

import numpy as np
from threadpoolctl import ThreadpoolController

from drillstring_ros.analysis.metrics import default_window, severity
from drillstring_ros.config import Config
from drillstring_ros.dynamics.batch.rows import Batch
from drillstring_ros.dynamics.bit import law
from drillstring_ros.dynamics.bit.germ import check_delta
from drillstring_ros.dynamics.evolve import control_steps
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.dynamics.step import state as slot

# Observed signals, in the order of an observation, and the ground truth appended behind the
# flag (names of ``stream.Sample``).
SURFACE = ('top_speed', 'top_torque', 'hook_load')
GROUND_TRUTH = ('bit_speed', 'wob', 'rop')
# Commanded signals, in the order of an action: name, the bound of the operation limits.
ACTIONS = (('top_speed_setpoint', 'max_top_speed'),)
SEVERITY_CAP = 2.0
MAX_SEED = 2**32 - 1
RECORDED_NODE = 0  # the batch's record needs a node for its lateral signal (unused here)
# Resets and steps run on one BLAS thread (the products are at most 167 x 167): idle BLAS
# threads competing on a busy machine cost up to 25 times the CPU time of a reset (measured:
# 110 ms against 4 ms on 2 loaded cores). Scoped, so that the user's own BLAS is not limited.
BLAS = ThreadpoolController()


def severity_penalty(low: float, high: float, mean: float) -> float:
    """The severity of a bit speed between ``low`` and ``high`` about ``mean`` (rad/s), within
    [0, SEVERITY_CAP]; SEVERITY_CAP when the mean is not positive."""
    if not mean > 0.0:
        return SEVERITY_CAP
    return min(severity(low, high, mean), SEVERITY_CAP)


def checked_seed(seed: object, rows: int) -> int:
    """``seed`` if an integer in [0, MAX_SEED - rows + 1] (row r takes seed + r); ValueError
    otherwise."""
    top = MAX_SEED - rows + 1
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed <= top:
        raise ValueError(f'seed must be an integer in [0, {top}], got {seed!r}')
    return int(seed)


class EnvRows:
    """N rows of one configuration stepped in control periods of ``control_period`` s.

    ``episode_length`` s per episode; ``window`` s of bit speed for the severity (default
    ``analysis.metrics.default_window``, two first torsional periods); ``severity_weight``
    the weight of the penalty in the reward (``rows`` module); ``delta`` the germ's dispersion
    (default the configuration's, 0 in the paper's case: every seed the mean law). Times in s.
    """

    def __init__(
        self,
        config: Config,
        rows: int,
        control_period: float = 0.1,
        episode_length: float = 60.0,
        ground_truth: bool = False,
        severity_weight: float = 1.0,
        window: float | None = None,
        delta: float | None = None,
    ) -> None:
        if rows < 1:
            raise ValueError(f'num_envs must be at least 1, got {rows}')
        if not (math.isfinite(control_period) and control_period > 0.0):
            raise ValueError(
                f'control_period must be a positive number of s, got {control_period}'
            )
        dt = config.integrator.dt
        try:
            self.period_steps = control_steps(dt, 1.0 / control_period)
        except ValueError:
            raise ValueError(
                f'control_period {control_period} s must be a multiple of dt = {dt} s'
            ) from None
        self.control_period = self.period_steps * dt
        if not (math.isfinite(episode_length) and episode_length >= self.control_period):
            raise ValueError(
                f'episode_length must be at least control_period, got {episode_length} s'
            )
        self.episode_periods = int(round(episode_length / self.control_period))
        window = default_window(config) if window is None else window
        if not (math.isfinite(window) and window >= dt):
            raise ValueError(f'window must be at least dt = {dt} s, got {window}')
        if not (math.isfinite(severity_weight) and severity_weight >= 0.0):
            raise ValueError(f'severity_weight must be finite and >= 0, got {severity_weight}')
        self.config = config
        self.ground_truth = bool(ground_truth)
        self.severity_weight = float(severity_weight)
        op = config.operation
        mean_law = law.BitLaw.from_config(config.bit_rock)
        self.rop_scale = law.consistent_rop(mean_law, op.initial_wob, op.top_speed)
        first = Simulator(config)
        sims = [first] + [Simulator(config, reduced=first.reduced) for _ in range(rows - 1)]
        self.batch = Batch(sims)
        self.rows = rows
        self.max_setpoint = np.array([getattr(op, bound) for _, bound in ACTIONS])
        self._speeds = np.full((rows, max(1, int(round(window / dt)))), np.nan)
        self._periods = np.zeros(rows, dtype=np.int64)
        delta = config.uncertainty.delta if delta is None else check_delta(float(delta))
        self._delta = np.full(rows, delta)

    @property
    def signals(self) -> tuple[str, ...]:
        """The names of an observation's entries."""
        return SURFACE + GROUND_TRUTH if self.ground_truth else SURFACE

    def reset_row(self, r: int, seed: int, options: dict | None) -> np.ndarray:
        """Row r at the start of an episode with the germ (seed, 0, delta); ``options``:
        ``delta`` (the dispersion, default the last one), ``setpoint`` (rad/s, the top-drive
        setpoint from t = 0; default the configured top speed). Returns its observation."""
        with BLAS.limit(limits=1, user_api='blas'):
            return self._reset_row(r, seed, options or {})

    def _reset_row(self, r: int, seed: int, options: dict) -> np.ndarray:
        unknown = set(options) - {'delta', 'setpoint'}
        if unknown:
            raise ValueError(f'unknown reset options {sorted(unknown)}: delta, setpoint')
        if 'delta' in options:
            self._delta[r] = check_delta(float(options['delta']))
        self.batch.reset_row(r, (seed, 0, float(self._delta[r])))
        if 'setpoint' in options:
            setpoint = self.checked_actions(np.array([[options['setpoint']]]))[0][0, 0]
            self.batch.sims[r].set_setpoint(setpoint)
        self._periods[r] = 0
        self._speeds[r] = np.nan
        sample = self.batch.sims[r].sample(lateral=False)
        self._speeds[r, -1] = sample.bit_speed
        return self.observation(r)

    def observation(self, r: int) -> np.ndarray:
        """Row r's observation now (``signals``)."""
        sample = self.batch.sims[r].sample(lateral=False)
        return np.array([getattr(sample, name) for name in self.signals])

    def checked_actions(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Actions (rows, len(ACTIONS)) within the action space, and which rows were clipped;
        ValueError for a wrong shape or a value that is not finite."""
        a = np.asarray(actions, dtype=float)
        if a.ndim != 2 or a.shape[1] != len(ACTIONS):
            raise ValueError(f'actions: expected shape (n, {len(ACTIONS)}), got {a.shape}')
        if not np.all(np.isfinite(a)):
            raise ValueError(f'actions must be finite, got {a.tolist()}')
        clipped = np.clip(a, 0.0, self.max_setpoint)
        return clipped, np.any(clipped != a, axis=1)

    def step(self, actions: np.ndarray, idle: np.ndarray) -> dict:
        """One control period of every row not ``idle`` (R,) at its action (R, len(ACTIONS));
        an idle row keeps its state. Returns obs (R, n_obs), reward, truncated (the episode's
        end or a solver failure), and the info arrays: rop (m/s, mean over the period),
        severity, reward_rop, reward_severity, time (s), clipped, failure (SolverError text,
        '' for a row that runs)."""
        with BLAS.limit(limits=1, user_api='blas'):
            return self._step(actions, idle)

    def _step(self, actions: np.ndarray, idle: np.ndarray) -> dict:
        batch = self.batch
        actions, clipped = self.checked_actions(actions)
        setpoints = batch.rows.slots[:, slot.SETPOINT].copy()
        setpoints[~idle] = actions[~idle, 0]
        batch.set_setpoints(setpoints)
        was_failed = batch.failed.copy()
        batch.failed |= idle
        record = batch.record(self.period_steps + 1, 1, RECORDED_NODE)
        batch.failed &= ~(idle & ~was_failed)
        speeds = record['bit_speed'][:, 1:]
        self._push(speeds)
        rop = record['rop'][:, 1:].mean(axis=1)
        w = self._speeds
        figures = zip(
            *(f(w, axis=1).tolist() for f in (np.nanmin, np.nanmax, np.nanmean)), strict=True
        )
        penalty = np.array([severity_penalty(*f) for f in figures])
        self._periods[~idle] += 1
        newly_failed = batch.failed & ~was_failed
        reward_rop = rop / self.rop_scale
        reward_severity = -self.severity_weight * penalty
        return {
            'obs': np.array([self.observation(r) for r in range(self.rows)]),
            'reward': reward_rop + reward_severity,
            'truncated': (self._periods >= self.episode_periods) | newly_failed,
            'rop': rop,
            'severity': penalty,
            'reward_rop': reward_rop,
            'reward_severity': reward_severity,
            'time': np.array([sim.time for sim in batch.sims]),
            'clipped': clipped,
            'failure': np.array([e or '' for e in batch.errors], dtype=object),
        }

    def _push(self, speeds: np.ndarray) -> None:
        """Append the bit speeds (R, k) of a period to the trailing windows."""
        w = self._speeds
        k = min(speeds.shape[1], w.shape[1])
        w[:, :-k] = w[:, k:]
        w[:, -k:] = speeds[:, -k:]
