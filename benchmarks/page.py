"""The speed figures of the project on one page (``make bench``; nothing is asserted).

Every figure is measured from outside, in processes of their own, and the variants alternate
in rounds (the machine may be shared): each row gives min / median / max over the rounds, and
each ratio is taken round by round between neighbouring runs before its min / median / max.

- offline: ``drillstring simulate`` at the default dt and at dt 2 ms; the real-time factor
  of the wall (and of the CPU) time of a long run minus that of a 2 s run, so that start-up
  and the compilation cache load cancel;
- node: ``drillstring-sim`` free running (real_time_factor 0), bare, with MCAP, with rerun
  save and with both: the real-time factor of its end-of-run summary, and simulated s per CPU s
  of the whole process (every thread) less that of a 2 s run of the same variant (start-up);
- Monte Carlo: ``drillstring montecarlo``, the throughput its loop reports and the whole
  command's (simulated seconds of every realization and of the mean model per wall second).

Usage: python benchmarks/page.py [--rounds 3] [--offline-duration 62] [--node-duration 60]
       [--realizations 64] [--mc-duration 20] [--workers 2]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import node  # noqa: E402  (the node runs of benchmarks/node.py)
from ros_domain import build_ros_env, held_domain  # noqa: E402

PREFIX = Path(sys.prefix)
SHORT = 2.0  # s simulated by the run subtracted from the long one
DT_2MS = 0.002
NODE = ('bare', 'mcap', 'rerun', 'both')


def timed(argv: list[str], env: dict[str, str]) -> tuple[float, float, str]:
    """Wall and CPU time (s, user + sys of the process and its children) and stdout."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    out = subprocess.run(argv, env=env, check=True, capture_output=True, text=True).stdout
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return wall, cpu, out


def offline(env: dict[str, str], dt: float | None, duration: float) -> dict[str, float]:
    """Wall and CPU real-time factors of ``drillstring simulate`` from outside."""
    command = [str(PREFIX / 'bin' / 'drillstring'), 'simulate', '--json']
    if dt is not None:
        command += ['--dt', repr(dt)]
    wall_long, cpu_long, out = timed(command + ['--duration', repr(duration)], env)
    wall_short, cpu_short, _ = timed(command + ['--duration', repr(SHORT)], env)
    simulated = duration - SHORT
    return {
        'wall': simulated / (wall_long - wall_short),
        'cpu': simulated / (cpu_long - cpu_short),
        'dt': json.loads(out)['dt'],
    }


def montecarlo(env: dict[str, str], realizations: int, duration: float, workers: int) -> dict:
    """In-loop and whole-command throughput of ``drillstring montecarlo`` (delta 0.1)."""
    with tempfile.TemporaryDirectory() as out:
        command = [str(PREFIX / 'bin' / 'drillstring'), 'montecarlo', '--delta', '0.1']
        command += ['--realizations', str(realizations), '--duration', repr(duration)]
        command += ['--workers', str(workers), '--seed', '1', '--no-progress', '--out', out]
        wall, _, _ = timed(command, env)
        run = json.loads((Path(out) / 'statistics.json').read_text())['run']
    return {'loop': run['throughput'], 'whole': (realizations + 1) * duration / wall}


def node_cases(base: Path) -> dict[str, tuple[str, ...]]:
    """Parameters of the node's free-running variants."""
    mcap = (f'mcap_path:={base / "page.mcap"}', 'overwrite:=true')
    rerun = ('rerun:=save', f'rrd_path:={base / "page.rrd"}', 'overwrite:=true')
    return {'bare': (), 'mcap': mcap, 'rerun': rerun, 'both': mcap + rerun}


def node_cpu(results: dict[str, list], name: str, duration: float) -> list:
    """Simulated s per CPU s of the node variant ``name``, round by round (None: failed)."""
    return [
        run and start and (duration - SHORT) / (run['cpu'] - start['cpu'])
        for run, start in zip(results[name], results[f'{name} start-up'], strict=True)
    ]


def spread(values: list[float]) -> str:
    """min / median / max of ``values``."""
    if not values:
        return '(no run)'
    return f'{min(values):7.2f} {statistics.median(values):7.2f} {max(values):7.2f}'


def machine() -> list[str]:
    """Facts of this machine that bear on the figures."""
    cpu = next(
        (
            line.split(':', 1)[1].strip()
            for line in _lines('/proc/cpuinfo')
            if 'model name' in line
        ),
        platform.processor(),
    )
    memory = next((line.split()[1] for line in _lines('/proc/meminfo') if 'MemTotal' in line), 0)
    versions = []
    for name in ('numpy', 'numba', 'rerun', 'mcap'):
        try:
            versions.append(f'{name} {__import__(name).__version__}')
        except ImportError:
            versions.append(f'{name} absent')
    return [
        f'{cpu}, {os.cpu_count()} cores, {int(memory) / 2**20:.0f} GiB; '
        f'{platform.system()} {platform.release()}',
        f'Python {platform.python_version()}, {", ".join(versions)}',
    ]


def _lines(path: str) -> list[str]:
    try:
        return Path(path).read_text().splitlines()
    except OSError:
        return []


def load() -> str:
    return ' '.join(f'{v:.1f}' for v in os.getloadavg())


def rounds(count: int, runs: dict[str, Callable[[], dict | float | None]]) -> dict[str, list]:
    """Every run once per round, in order; the results of each, None where a run failed."""
    results: dict[str, list] = {name: [] for name in runs}
    for k in range(count):
        print(f'  round {k + 1}/{count} (load {load()})', file=sys.stderr, flush=True)
        for name, run in runs.items():
            try:
                results[name].append(run())
            except (subprocess.CalledProcessError, OSError, ValueError) as exc:
                said = getattr(exc, 'stderr', None) or ''
                last = said.strip().splitlines()[-1:] or ['']
                print(f'  {name}: {exc} {last[0]}', file=sys.stderr)
                results[name].append(None)
    return results


def ratios(top: list, bottom: list, key: Callable = lambda r: r) -> list[float]:
    """Round-by-round ratios of two series (rounds where either failed left out)."""
    return [key(a) / key(b) for a, b in zip(top, bottom, strict=True) if a and b]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--rounds', type=int, default=3)
    p.add_argument('--offline-duration', type=float, default=62.0, help='simulated s')
    p.add_argument('--node-duration', type=float, default=60.0, help='simulated s')
    p.add_argument('--realizations', type=int, default=64)
    p.add_argument('--mc-duration', type=float, default=20.0, help='simulated s each')
    p.add_argument('--workers', type=int, default=2)
    a = p.parse_args(argv)
    started = datetime.datetime.now(datetime.UTC)
    load_start = load()
    wall_start = time.perf_counter()
    with held_domain() as domain, tempfile.TemporaryDirectory() as tmp:
        if domain is None:
            sys.exit('every ROS domain is held by another session')
        env = build_ros_env(domain, Path(tmp), PREFIX)
        runs: dict[str, Callable] = {
            'offline default': lambda: offline(env, None, a.offline_duration),
            'offline 2 ms': lambda: offline(env, DT_2MS, a.offline_duration),
        }
        for name, params in node_cases(Path(tmp)).items():
            runs[name] = lambda params=params: _node(env, params, a.node_duration)
            runs[f'{name} start-up'] = lambda params=params: _node(env, params, SHORT)
        runs['montecarlo'] = lambda: montecarlo(env, a.realizations, a.mc_duration, a.workers)
        results = rounds(a.rounds, runs)
    elapsed = time.perf_counter() - wall_start
    print_page(a, results, started, load_start, elapsed)
    return 0


def _node(env: dict[str, str], params: tuple[str, ...], duration: float) -> dict | None:
    result = node.node_rtf(env, *params, duration=duration)
    return None if result is None else {'wall': result[0], 'cpu': result[1]}


def print_page(
    a: argparse.Namespace,
    results: dict[str, list],
    started: datetime.datetime,
    load_start: str,
    elapsed: float,
) -> None:
    """The page: machine, figures (min / median / max over the rounds) and ratios."""
    ok = {name: [r for r in values if r] for name, values in results.items()}
    default_dt = next((r['dt'] for r in ok['offline default']), float('nan'))
    print(f'drillstring_ros speed, {started:%Y-%m-%d %H:%M} UTC, {a.rounds} alternated rounds')
    for line in machine():
        print(f'  {line}')
    print(f'  load average {load_start} at the start, {load()} at the end; {elapsed:.0f} s')
    print()
    print('simulated s per wall s (real-time factor)          min  median     max')
    for name, dt in (('offline default', default_dt), ('offline 2 ms', DT_2MS)):
        label = f'drillstring simulate, dt {dt * 1e3:g} ms'
        print(f'{label + ", wall":46s} {spread([r["wall"] for r in ok[name]])}')
        print(f'{label + ", CPU":46s} {spread([r["cpu"] for r in ok[name]])}')
    print(f'  ({a.offline_duration:g} s run minus a {SHORT:g} s run, from outside)')
    cpu = {name: node_cpu(results, name, a.node_duration) for name in NODE}
    for name in NODE:
        label = f'node free running, {name}'
        print(f'{label + ", wall":46s} {spread([r["wall"] for r in ok[name]])}')
        print(f'{label + ", CPU":46s} {spread([c for c in cpu[name] if c])}')
    print(
        f'  (real_time_factor 0, {a.node_duration:g} s simulated; wall: the summary of the node, '
        f'CPU: of the process less a {SHORT:g} s run)'
    )
    mc = ok['montecarlo']
    print(f'{"Monte Carlo, in the loop":46s} {spread([r["loop"] for r in mc])}')
    print(f'{"Monte Carlo, whole command":46s} {spread([r["whole"] for r in mc])}')
    print(
        f'  (drillstring montecarlo --delta 0.1 --realizations {a.realizations} '
        f'--duration {a.mc_duration:g} --workers {a.workers})'
    )
    print()
    print('ratios, round by round                             min  median     max')
    r = results
    wall = lambda x: x['wall']  # noqa: E731
    rows = []
    for name in ('mcap', 'rerun', 'both'):
        rows.append((f'node {name} / node bare (wall)', ratios(r[name], r['bare'], wall)))
        rows.append((f'node {name} / node bare (CPU)', ratios(cpu[name], cpu['bare'])))
    rows += [
        ('node bare / offline default (wall)', ratios(r['bare'], r['offline default'], wall)),
        (
            'node bare / offline default (CPU)',
            ratios(cpu['bare'], [o and o['cpu'] for o in r['offline default']]),
        ),
        (
            'offline 2 ms / offline default (wall)',
            ratios(r['offline 2 ms'], r['offline default'], wall),
        ),
        (
            'Monte Carlo whole command / in the loop',
            [m['whole'] / m['loop'] for m in r['montecarlo'] if m],
        ),
    ]
    for label, values in rows:
        print(f'{label:46s} {spread(values)}')


if __name__ == '__main__':
    sys.exit(main())
