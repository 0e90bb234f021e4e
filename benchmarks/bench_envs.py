"""Simulated seconds per CPU second of the vector env against one env stepped alone.

Side by side in one process, in alternated rounds: a ``DrillStringVectorEnv`` of ``--envs``
sub-environments (one batch, one compiled call per control period) and a ``DrillStringEnv``
(a batch of one), both at the paper's operating point with delta = 0.1 and constant actions,
``--duration`` s per sub-env per round (the single env runs as many episodes of
``--duration`` s as the vector env has sub-envs: the same simulated time). CPU time is the
process's (``time.process_time``), so other load on the machine does not count. Prints each
round, the medians and their ratio (vector / single; above 1 the batch pays), then, with
``--profile``, the top of a cProfile of the vector env's steps and its reset (where the time
goes between the compiled step and Python).

Usage: python benchmarks/bench_envs.py [--envs 64] [--duration 5] [--rounds 3] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time

import numpy as np

from drillstring_ros.envs import DrillStringEnv, DrillStringVectorEnv

DELTA = 0.1


def simulated_per_cpu(env, steps: int, actions: np.ndarray, envs: int, episodes: int) -> float:
    """Simulated s (all ``envs`` sub-envs) per CPU s of ``episodes`` episodes of ``steps``
    steps (the resets not counted)."""
    cpu = 0.0
    for k in range(episodes):
        env.reset(seed=1 + k)
        start = time.process_time()
        for _ in range(steps):
            env.step(actions)
        cpu += time.process_time() - start
    return episodes * envs * steps * env.control_period / cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--envs', type=int, default=64)
    parser.add_argument('--duration', type=float, default=5.0, help='s per sub-env per round')
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--profile', action='store_true')
    args = parser.parse_args()
    length = args.duration + 1.0  # no episode ends within a round
    vector = DrillStringVectorEnv(args.envs, episode_length=length, delta=DELTA)
    single = DrillStringEnv(episode_length=length, delta=DELTA)
    steps = int(round(args.duration / single.control_period))
    many = np.full((args.envs, 1), 5.215)
    one = np.array([5.215])
    simulated_per_cpu(single, 2, one, 1, 1)  # warm-up (compiled kernels from the cache)
    simulated_per_cpu(vector, 2, many, args.envs, 1)
    rates: dict[str, list[float]] = {'single': [], 'vector': []}
    for k in range(args.rounds):
        rates['single'].append(simulated_per_cpu(single, steps, one, 1, args.envs))
        rates['vector'].append(simulated_per_cpu(vector, steps, many, args.envs, 1))
        print(
            f'round {k + 1}: single {rates["single"][-1]:.1f}, vector of {args.envs} '
            f'{rates["vector"][-1]:.1f} simulated s per CPU s'
        )
    single_rate = statistics.median(rates['single'])
    vector_rate = statistics.median(rates['vector'])
    print(
        f'medians: single {single_rate:.1f}, vector {vector_rate:.1f} simulated s per CPU s; '
        f'ratio {vector_rate / single_rate:.2f}'
    )
    if args.profile:
        profile = cProfile.Profile()
        profile.enable()
        simulated_per_cpu(vector, steps, many, args.envs, 1)
        profile.disable()
        pstats.Stats(profile).sort_stats('tottime').print_stats(12)


if __name__ == '__main__':
    main()
