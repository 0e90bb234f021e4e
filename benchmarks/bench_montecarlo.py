"""Monte Carlo throughput, end-to-end time and memory on this machine.

1. Throughput: a batch of full-model realizations (the paper's configuration, delta = 0.1)
   on the local workers; prints the aggregate simulated seconds per wall second, the
   single-process figure and the parallel efficiency.
2. End to end: the same batch through ``drillstring montecarlo`` in a subprocess, its wall
   and CPU time (workers included) against the in-loop time it reports, and where the rest
   goes: interpreter start and imports, the CSV/JSON tables and the PNG figures.
3. Memory: a real run of many realizations (default 1 000) of a cheap configuration
   (axial-torsional) records the parent's peak RSS and the Python heap held by the
   statistics; the heap per realization is then scaled to the full-length record of a
   20 s run, whose summaries are the only part that grows with N (each worker holds one
   realization at a time, whatever N).

Usage: python benchmarks/bench_montecarlo.py [--realizations 20] [--duration 10] [--workers 2]
       [--memory-realizations 1000] [--memory-duration 2] [--skip-throughput]
       [--skip-end-to-end]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import drillstring_ros as ds
from drillstring_ros.config import replace
from drillstring_ros.studies import figures, montecarlo, outputs
from drillstring_ros.studies.ensemble import RecordSpec
from drillstring_ros.studies.montecarlo import MonteCarloResult

DELTA = 0.1


def throughput(realizations: int, duration: float, workers: int) -> MonteCarloResult:
    cfg = ds.load_config()
    spec = RecordSpec.for_duration(duration)
    start = time.perf_counter()
    montecarlo.run_task(montecarlo.Task(cfg, spec, 0, montecarlo.MEAN_MODEL))  # warm-up, JIT
    warm = time.perf_counter() - start
    one = montecarlo.run(cfg, DELTA, 1, seed=1, spec=spec, workers=1, progress=False)
    single = one.throughput()
    res = montecarlo.run(
        cfg, DELTA, realizations, seed=1, spec=spec, workers=workers, progress=False
    )
    agg = res.throughput()
    per = [r['wall_time'] for r in res.table]
    print(
        f'full model ({ds.modal_analysis(cfg).phi.shape[1]} modes), delta {DELTA:g}, '
        f'{realizations} x {duration:g} s, {workers} workers (first call {warm:.1f} s)'
    )
    print(f'  single process: {single:.3f} simulated s per wall s')
    print(
        f'  aggregate:      {agg:.3f} simulated s per wall s '
        f'({res.simulated_time:.0f} s in {res.wall_time:.1f} s wall, incl. mean model)'
    )
    print(f'  per realization: {min(per):.2f} .. {max(per):.2f} s wall for {duration:g} s')
    print(
        f'  parallel efficiency: {agg / (single * workers):.2f} '
        f'(ratio aggregate / (single x workers))'
    )
    print(f'  failed: {len(res.stats.failed)}')
    return res


def _timed_subprocess(argv: list[str]) -> tuple[float, float]:
    """Wall and CPU time (s, user + sys of every process of its session: the workers, and
    those forked by a server process, included; sampled every 0.1 s)."""
    tick = os.sysconf('SC_CLK_TCK')
    cpu: dict[str, float] = {}
    start = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, start_new_session=True)
    while proc.poll() is None:
        for pid in filter(str.isdigit, os.listdir('/proc')):
            try:
                fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
            except OSError:
                continue
            if int(fields[3]) == proc.pid:  # its session
                cpu[pid] = (int(fields[11]) + int(fields[12])) / tick
        time.sleep(0.1)
    wall = time.perf_counter() - start
    if proc.returncode:
        raise subprocess.CalledProcessError(proc.returncode, argv)
    return wall, sum(cpu.values())


def compare(python: str, realizations: int, duration: float, workers: int, rounds: int) -> None:
    """The whole command on this interpreter against ``python`` (another install), in
    alternation: the ratio of the wall times is what a shared machine can still compare."""
    command = [
        'montecarlo',
        *('--delta', f'{DELTA:g}', '--realizations', str(realizations)),
        *('--duration', f'{duration:g}', '--workers', str(workers), '--no-progress'),
    ]
    times: dict[str, list[tuple[float, float]]] = {'this': [], 'other': []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(rounds):
            for name, exe in (('other', python), ('this', sys.executable)):
                argv = [exe, '-m', 'drillstring_ros.cli', *command, '--out', tmp]
                times[name].append(_timed_subprocess(argv))
    simulated = (realizations + 1) * duration
    print(f'compared: drillstring montecarlo {" ".join(command[1:])}, {rounds} rounds')
    for name, label in (('other', python), ('this', sys.executable)):
        wall = min(t[0] for t in times[name])
        cpu = min(t[1] for t in times[name])
        print(
            f'  {label}: {wall:.1f} s wall ({simulated / wall:.1f} simulated s per wall s), '
            f'{cpu:.1f} s CPU'
        )
    walls = [o[0] / t[0] for o, t in zip(times['other'], times['this'], strict=True)]
    cpus = [o[1] / t[1] for o, t in zip(times['other'], times['this'], strict=True)]
    print(
        f'  ratio other / this: wall {", ".join(f"{w:.2f}" for w in walls)}, '
        f'CPU {", ".join(f"{c:.2f}" for c in cpus)}'
    )


def end_to_end(realizations: int, duration: float, workers: int, res: MonteCarloResult) -> None:
    """``drillstring montecarlo`` from outside, split into start-up, loop and files; ``res``
    (an in-process run of the same size) times the writing of the files and of the figures."""
    command = [
        '--delta',
        f'{DELTA:g}',
        '--realizations',
        str(realizations),
        '--duration',
        f'{duration:g}',
        '--workers',
        str(workers),
        '--seed',
        '1',
        '--no-progress',
    ]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        wall, cpu = _timed_subprocess(
            [sys.executable, '-m', 'drillstring_ros.cli', 'montecarlo', *command, '--out', tmp]
        )
        run = json.loads((out / 'statistics.json').read_text())['run']
        imports, _ = _timed_subprocess(
            [sys.executable, '-c', 'import drillstring_ros.cli, drillstring_ros.studies.outputs']
        )
        start = time.perf_counter()
        outputs.write_outputs(res, out / 'all', outputs.run_record(res, None))
        written = time.perf_counter() - start
        start = time.perf_counter()
        figures.write_all(res.stats, out / 'figures')
        figure_time = time.perf_counter() - start
    simulated = (realizations + 1) * duration
    loop = run['wall_time']
    rest = wall - loop - imports - written
    print(f'end to end: drillstring montecarlo {" ".join(command)}')
    print(
        f'  whole command: {wall:.1f} s wall, {cpu:.1f} s CPU (workers included): '
        f'{simulated / wall:.2f} simulated s per wall s'
    )
    print(
        f'  in the loop:   {loop:.1f} s wall (workers started in it): '
        f'{run["throughput"]:.2f} simulated s per wall s'
    )
    print(
        f'  outside it:    {wall - loop:.1f} s = interpreter and imports {imports:.1f} s, '
        f'files {written:.1f} s (the figures alone {figure_time:.1f} s), other {rest:.1f} s'
    )


def memory(realizations: int, duration: float, workers: int) -> None:
    cfg = replace(ds.load_config(), physics={'lateral': False})
    spec = RecordSpec.for_duration(duration)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    tracemalloc.start()
    res = montecarlo.run(
        cfg, 0.1, realizations, seed=3, spec=spec, workers=workers, progress=False
    )
    _, heap_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    child = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    per_value = heap_peak / (realizations * _values(spec))
    full = RecordSpec.for_duration(20.0)
    print(
        f'memory: {realizations} realizations x {duration:g} s (axial-torsional), '
        f'{workers} workers, {res.wall_time:.1f} s wall, {len(res.stats.failed)} failed'
    )
    print(
        f'  parent peak RSS {rss:.0f} MiB (at start {rss0:.0f} MiB); largest worker '
        f'{child:.0f} MiB'
    )
    print(
        f'  Python heap peak of the run {heap_peak / 2**20:.1f} MiB = '
        f'{per_value:.1f} bytes per kept value ({_values(spec)} values per realization)'
    )
    est = per_value * _values(full) * 1000 / 2**20
    print(
        f'  1 000 realizations of 20 s ({_values(full)} kept values each): at most about '
        f'{est:.0f} MiB of statistics in the parent, plus {workers} workers of about '
        f'{child:.0f} MiB each (a worker holds one batch at a time)'
    )


def _values(spec: RecordSpec) -> int:
    """Floats kept per realization: windows and spectra of the five signals."""
    return 5 * (len(spec.window_times()) + len(spec.frequencies()))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--realizations', type=int, default=20)
    p.add_argument('--duration', type=float, default=10.0)
    p.add_argument('--workers', type=int, default=2)
    p.add_argument('--memory-realizations', type=int, default=1000)
    p.add_argument('--memory-duration', type=float, default=2.0)
    p.add_argument('--skip-throughput', action='store_true')
    p.add_argument('--skip-end-to-end', action='store_true')
    p.add_argument(
        '--compare',
        metavar='PYTHON',
        default=None,
        help='also time the whole command on this interpreter of another install, in turns',
    )
    p.add_argument('--compare-rounds', type=int, default=1)
    a = p.parse_args(argv)
    if a.compare:
        compare(a.compare, a.realizations, a.duration, a.workers, a.compare_rounds)
    if not a.skip_throughput:
        res = throughput(a.realizations, a.duration, a.workers)
        if not a.skip_end_to_end:
            end_to_end(a.realizations, a.duration, a.workers, res)
    if a.memory_realizations > 0:
        memory(a.memory_realizations, a.memory_duration, a.workers)
    return 0


if __name__ == '__main__':
    sys.exit(main())
