"""Speed and pace of the node as a process (printed; the tests assert none of them).

- as fast as possible: the share of the stepping thread's CPU time spent in Simulator.step, and
  the real-time factor of the node beside that of ``drillstring simulate``;
- as fast as possible without recorders, with MCAP, with rerun and with both: runs alternated
  (the machine may be shared), medians and their ratios to the node without recorders;
- real_time_factor 1 over 30 s of wall time, timed by a peer receiving /clock;
- the wall time from SIGINT to the end of the process (MCAP recording finalized).
"""

from __future__ import annotations

import json
import os
import resource
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tests'))

from node_harness import Peer, SimProcess, node_with_peer, sim_command  # noqa: E402
from ros_domain import build_ros_env, held_domain  # noqa: E402

PREFIX = Path(sys.prefix)
FREE_DURATION = 40.0  # s simulated as fast as possible
PACED_WALL = 30.0  # s of wall time at real_time_factor 1
RECORDED_DURATION = 30.0  # s simulated per run with recorders
ROUNDS = int(os.environ.get('NODE_BENCH_ROUNDS', '5'))  # alternated runs of each case


def free_running(env: dict[str, str]) -> None:
    sim = SimProcess(sim_command(PREFIX), env, f'duration:={FREE_DURATION}', 'real_time_factor:=0')
    code, out, err = sim.finish(timeout=600.0)
    if code != 0:
        print(f'free running: exit {code}: {err}')
        return
    share = float(out.split('% of it in the simulator')[0].split()[-1])
    node_rtf = float(out.split('real-time factor')[1].split()[0])
    offline = subprocess.run(
        [str(PREFIX / 'bin' / 'drillstring'), 'simulate', '--duration', str(FREE_DURATION)]
        + ['--json'],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    offline_rtf = json.loads(offline.stdout)['real_time_factor']
    print(
        f'as fast as possible: {share:.1f} % of the stepping thread in Simulator.step; '
        f'real-time factor node {node_rtf:.1f}, drillstring simulate {offline_rtf:.1f}'
    )


def node_rtf(
    env: dict[str, str], *params: str, duration: float = RECORDED_DURATION
) -> tuple[float, float] | None:
    """The node's real-time factor as fast as possible for ``duration`` s (simulated), and the
    CPU time of the whole process (all threads, start-up included) in s."""
    duration = f'duration:={duration}'
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    sim = SimProcess(sim_command(PREFIX), env, duration, 'real_time_factor:=0', *params)
    code, out, err = sim.finish(timeout=600.0)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if code != 0:
        print(f'free running {" ".join(params)}: exit {code}: {err}')
        return None
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    return float(out.split('real-time factor')[1].split()[0]), cpu


def recorders(env: dict[str, str], base: Path) -> None:
    mcap = (f'mcap_path:={base / "free.mcap"}', 'overwrite:=true')
    rerun = ('rerun:=save', f'rrd_path:={base / "free.rrd"}', 'overwrite:=true')
    cases = {'none': (), 'mcap': mcap, 'rerun': rerun, 'both': mcap + rerun}
    runs: dict[str, list[tuple[float, float]]] = {name: [] for name in cases}
    for _ in range(ROUNDS):
        for name, params in cases.items():
            result = node_rtf(env, *params)
            if result is not None:
                runs[name].append(result)
    if not runs['none']:
        return
    bare = statistics.median(wall for wall, _ in runs['none'])
    print(
        f'node as fast as possible, {RECORDED_DURATION:g} s simulated, {ROUNDS} alternated runs'
        ' (real-time factor; process CPU s):'
    )
    for name, values in runs.items():
        if values:
            median = statistics.median(wall for wall, _ in values)
            each = ' '.join(f'{wall:.1f}' for wall, _ in values)
            cpu = statistics.median(cpu for _, cpu in values)
            print(
                f'  {name:6s} median {median:6.2f}  ratio {median / bare:.3f}  cpu {cpu:.2f} s'
                f'  ({each})'
            )


def paced(env: dict[str, str]) -> None:
    with node_with_peer(sim_command(PREFIX), env, 'real_time_factor:=1.0') as (sim, peer):
        peer.wait_until(lambda: len(peer.clock) > 200, 120.0)
        with peer.lock:
            wall0, clock0 = peer.clock[-1]
        time.sleep(PACED_WALL)
        with peer.lock:
            wall1, clock1 = peer.clock[-1]
        overruns = peer.diagnostic('pace_overruns')
    achieved = (clock1 - clock0) / (wall1 - wall0)
    print(
        f'real_time_factor 1 over {wall1 - wall0:.1f} s of wall time: {achieved:.4f} '
        f'({overruns} pace overruns)'
    )


def shutdown(env: dict[str, str], base: Path) -> None:
    path = base / 'run.mcap'
    sim = SimProcess(sim_command(PREFIX), env, 'real_time_factor:=1.0', f'mcap_path:={path}')
    peer = Peer(env)
    try:
        peer.wait_sim(1.0, timeout=120.0)
        t0 = time.monotonic()
        sim.proc.send_signal(signal.SIGINT)
        code, _, _ = sim.finish(timeout=30.0)
        print(f'SIGINT to exit {code}: {time.monotonic() - t0:.3f} s')
    finally:
        peer.close()
        sim.kill()


def main() -> None:
    with held_domain() as domain, tempfile.TemporaryDirectory() as tmp:
        if domain is None:
            sys.exit('every ROS domain is held by another session')
        env = build_ros_env(domain, Path(tmp), PREFIX)
        if sys.argv[1:] == ['recorders']:  # that part only
            recorders(env, Path(tmp))
            return
        free_running(env)
        recorders(env, Path(tmp))
        paced(env)
        shutdown(env, Path(tmp))


if __name__ == '__main__':
    main()
