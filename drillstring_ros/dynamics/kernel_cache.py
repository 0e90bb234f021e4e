"""The compiled (numba) kernels: whether numba's cache holds them, and compiling them up front.

numba caches each kernel (``cache=True``) in ``__pycache__`` beside its module or under
``NUMBA_CACHE_DIR``. A kernel is compiled (seconds each) when its cache index is missing, stale
(its source changed) or of another numba version: the first start after an install that did
not compile them (colcon; ``make setup`` does). ``run_steps`` and ``run_periods``, which every
run uses, stand for all of them.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from drillstring_ros.config import Config
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.dynamics.step import newmark as integrator
from drillstring_ros.dynamics.step import periods

KERNELS = (integrator.run_steps, periods.run_periods)  # what a run of the node compiles


def kernels_cached() -> bool:
    """Whether numba's cache holds the kernels for this source and numba version (numba's own
    index check on each of ``KERNELS``); True when numba's cache cannot be inspected."""
    try:
        return all(bool(k._cache._cache_file._load_index()) for k in KERNELS)
    except Exception:  # another numba's internals, caching disabled: nothing to say
        return True


def cache_path() -> str:
    """The directory numba caches the kernels in."""
    return str(integrator.run_steps.stats.cache_path)


def compile_kernels(config: Config) -> float:
    """Compile (or load from the cache) the kernels runs of ``config`` use, by one step of a
    throwaway simulator (the node's, ``run_steps``) and two one-step periods (the offline runs',
    ``run_periods``); returns the wall time it took (s)."""
    began = time.perf_counter()
    sim = Simulator(config)
    sim.step(sim.time + config.integrator.dt)
    sim.periods(2, 1)
    return time.perf_counter() - began


def compile_if_uncached(config: Config, say: Callable[[str], None]) -> float | None:
    """With a cold cache: ``say`` that the kernels are being compiled, compile them, ``say``
    how long it took (s, returned). With a warm cache: nothing (None)."""
    if kernels_cached():
        return None
    say(
        f'compiling the numba kernels: not in the cache ({cache_path()}) yet, the first start '
        'after an install that did not compile them; nothing is published until they are'
    )
    seconds = compile_kernels(config)
    say(f'compiled the numba kernels in {seconds:.1f} s; later starts load them from the cache')
    return seconds
