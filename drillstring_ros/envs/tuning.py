"""Tuning the SoftTorque gains by the cross-entropy method over the vector env.

A candidate is a pair of factors (a, b) on the law's defaults (``controllers.softtorque``):
impedance ``a Z`` and high-pass corner ``b w_c``; the untuned law is (1, 1). Each iteration
runs the population and the current mean together, one sub-env each (times ``seeds``
realizations), one episode of the vector env, and moves the mean (in log factors) to the
elite candidates' by episode return (the env's default reward). The stick-slip figure of a
policy is the mean window severity over the second half of the episode. The example
(``main``) starts from steady drilling at the stick-slip map's worst point (250 kN, 8 rad/s).

Usage: python -m drillstring_ros.envs.tuning [--iterations 10] [--population 12]
       [--episode 20] [--wob 250e3] [--top-speed 8] [--plot tuning.png]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np

from drillstring_ros.config import Config, load_config
from drillstring_ros.controllers.softtorque import SoftTorque, StringTorque, default_corner
from drillstring_ros.envs.vector import DrillStringVectorEnv
from drillstring_ros.model.torsion import impedance

ELITE_FRACTION = 0.25
SPREAD = 0.5  # initial standard deviation of the log factors
SPREAD_FLOOR = 0.05  # added to the elite spread, so that the search does not collapse


@dataclass(frozen=True)
class Iteration:
    """The mean policy of one iteration: its factors (impedance, corner), episode return,
    severity (second half of the episode), and the best candidate's return."""

    factors: tuple[float, float]
    reward: float
    severity: float
    best: float


def laws(config: Config, factors: np.ndarray, seeds: int) -> list[SoftTorque]:
    """One SoftTorque law per sub-env: each (a, b) of ``factors`` (k, 2), ``seeds`` times."""
    z, corner = impedance(config), default_corner(config)
    top = config.operation.max_top_speed
    return [
        SoftTorque(a * z, b * corner, top, StringTorque.from_config(config))
        for a, b in factors.tolist()
        for _ in range(seeds)
    ]


def episode(env: DrillStringVectorEnv, policies: list[SoftTorque], seed: int) -> tuple:
    """One episode of every sub-env under its law; (return, severity) per sub-env, both summed
    until the sub-env's episode ends (severity: mean over the second half)."""
    config = env.rows.config
    nominal = config.operation.top_speed
    obs, _ = env.reset(seed=seed)
    periods = env.rows.episode_periods
    total = np.zeros(env.num_envs)
    severity = np.zeros(env.num_envs)
    running = np.ones(env.num_envs, dtype=bool)
    for k in range(periods):
        actions = [
            [law.state_command(nominal, torque, speed, env.control_period)]
            for law, (speed, torque, _) in zip(policies, obs.tolist(), strict=True)
        ]
        obs, reward, _, truncated, info = env.step(np.array(actions))
        total += np.where(running, reward, 0.0)
        if k >= periods // 2:
            severity += np.where(running, info['severity'], 0.0)
        running &= ~truncated
    return total, severity / (periods - periods // 2)


def tune(
    config: Config,
    iterations: int,
    population: int,
    episode_length: float,
    control_period: float = 0.01,
    seeds: int = 1,
    delta: float = 0.0,
    seed: int = 0,
) -> list[Iteration]:
    """``iterations`` cross-entropy updates of the factors, then the last mean evaluated:
    ``iterations + 1`` entries, the first the untuned law's. Times in s; ``seed`` seeds the
    candidates' draw and the episodes (sub-env i gets seed + i)."""
    if iterations < 0 or population < 2 or seeds < 1:
        raise ValueError(
            f'need iterations >= 0, population >= 2, seeds >= 1: {iterations}, {population}, '
            f'{seeds}'
        )
    env = DrillStringVectorEnv(
        (population + 1) * seeds,
        config,
        control_period=control_period,
        episode_length=episode_length,
        delta=delta,
    )
    rng = np.random.default_rng(seed)
    mean, spread = np.zeros(2), np.full(2, SPREAD)
    elite = max(2, int(round(ELITE_FRACTION * population)))
    out = []
    for _ in range(iterations + 1):
        candidates = mean + spread * rng.standard_normal((population, 2))
        logs = np.vstack([candidates, mean])
        total, severity = episode(env, laws(config, np.exp(logs), seeds), seed)
        returns = total.reshape(population + 1, seeds).mean(axis=1)
        severities = severity.reshape(population + 1, seeds).mean(axis=1)
        factors = tuple(np.exp(mean).tolist())
        out.append(Iteration(factors, returns[-1], severities[-1], returns[:-1].max()))
        chosen = candidates[np.argsort(returns[:-1])[-elite:]]
        mean, spread = chosen.mean(axis=0), chosen.std(axis=0) + SPREAD_FLOOR
    return out


def operating_point(wob: float, top_speed: float) -> dict:
    """The operation overrides of the example: steady drilling (the static twist of the initial
    TOB) at ``wob`` (N) and ``top_speed`` (rad/s), so that an episode is stick-slip, not the
    start-up of an untwisted string."""
    return {'initial_wob': wob, 'top_speed': top_speed, 'initial_twist': True}


def main(argv: list[str] | None = None) -> None:
    """The example of docs/envs.md: prints each iteration, optionally plots them."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--iterations', type=int, default=10)
    parser.add_argument('--population', type=int, default=12)
    parser.add_argument('--episode', type=float, default=20.0, help='episode length, s')
    parser.add_argument('--control-period', type=float, default=0.01, help='s')
    parser.add_argument('--wob', type=float, default=250e3, help='N')
    parser.add_argument('--top-speed', type=float, default=8.0, help='rad/s')
    parser.add_argument('--seeds', type=int, default=1, help='realizations per candidate')
    parser.add_argument('--delta', type=float, default=0.0)
    parser.add_argument('--plot', default='', help='PNG of the reward per iteration')
    args = parser.parse_args(argv)
    config = load_config(None, {'operation': operating_point(args.wob, args.top_speed)})
    result = tune(
        config,
        args.iterations,
        args.population,
        args.episode,
        args.control_period,
        args.seeds,
        args.delta,
    )
    print('iteration  impedance x  corner x   return     best  severity')
    for k, it in enumerate(result):
        a, b = it.factors
        print(f'{k:9d} {a:12.3f} {b:9.3f} {it.reward:8.1f} {it.best:8.1f} {it.severity:9.3f}')
    if args.plot:
        from drillstring_ros.envs.figures import plot_tuning

        plot_tuning(result, args.plot)


if __name__ == '__main__':
    main()
