"""The node under real clients, each in its own process, at real_time_factor 1 (not in the suite).

Scenarios (``--scenario``):
- ``clients``: a 1 kHz timer controller, and a second client spinning flat out (a command
  published after every spin, subscribed to every telemetry topic);
- ``nan``: the same, every other command of the controller NaN (rejected by the node);
- ``storm``: ~/reset, ~/pause(false) and a real_time_factor set at 20 Hz each, plus 100 Hz
  commands.

A monitor process receives bit/state; from the time the node sent each (its DDS source
timestamp, written in the node's process) it computes the simulated/wall ratio of every 1-s
window and the longest gap between two states: the node's figures, which a stall of the
monitor cannot fake. The longest gap between receive times is printed beside them (it adds the
transport's and the monitor's own delays). The node's CPU time comes
from /proc, and so does the time its threads were runnable but given no CPU by the kernel (OS
scheduling, not the node: at a load average far above the cores it dominates). Each run prints
one line, with the load average of the machine. The node runs unpinned (no CPU affinity). The
monitor, like the node, takes no Fast DDS shared memory (``drillstring_ros/runtime/transport.py``):
opening a client's shared-memory port can stop its receiving for 333 ms, a gap that would be
counted as the node's. ``--node 'env DRILLSTRING_SIM_SHM=1 .venv/bin/drillstring-sim'`` runs the
node with shared memory, for a control.

    python scripts/load_test.py [--runs 3] [--scenario clients nan storm] [--duration 20]
        [--node 'COMMAND']
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tests'))

from ros_domain import build_ros_env, held_domain  # noqa: E402

PREFIX = Path(sys.prefix)
TICK = os.sysconf('SC_CLK_TCK')
WINDOW = (0.95, 1.05)  # allowed simulated/wall ratio of every 1-s window
MAX_GAP = 0.05  # s between two bit/state messages
MAX_PARAM_LATENCY = 0.1  # s for a parameter set under the storm


# -- the client processes -----------------------------------------------------------------


def ros_node(name: str):
    import rclpy

    rclpy.init()
    return rclpy.create_node(name)


def controller(duration: float, rate: float, nan: bool) -> dict:
    """Commands from a timer at ``rate`` Hz; with ``nan`` every other one is NaN."""
    import rclpy
    from drillstring_msgs.msg import TopDriveCommand

    node = ros_node('load_controller')
    pub = node.create_publisher(TopDriveCommand, 'top_drive/speed_cmd', 10)
    sent = [0]

    def tick() -> None:
        bad = nan and sent[0] % 2
        pub.publish(TopDriveCommand(speed=float('nan') if bad else 6.0))
        sent[0] += 1

    node.create_timer(1.0 / rate, tick)
    end = time.monotonic() + duration
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
    return {'sent': sent[0]}


def busy(duration: float) -> dict:
    """Spins flat out, subscribed to every telemetry topic, a command after every spin."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from drillstring_msgs.msg import BitState, LateralDisplacement, TopDriveCommand, TopDriveState
    from rosgraph_msgs.msg import Clock

    node = ros_node('load_busy')
    received = [0]

    def count(msg) -> None:
        received[0] += 1

    for kind, topic in (
        (BitState, 'bit/state'),
        (TopDriveState, 'top_drive/state'),
        (LateralDisplacement, 'drillstring/lateral'),
        (Clock, '/clock'),
        (DiagnosticArray, '/diagnostics'),
    ):
        node.create_subscription(kind, topic, count, 10)
    pub = node.create_publisher(TopDriveCommand, 'top_drive/speed_cmd', 10)
    sent = 0
    end = time.monotonic() + duration
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.0)
        pub.publish(TopDriveCommand(speed=6.5))
        sent += 1
    return {'sent': sent, 'received': received[0]}


def storm(duration: float) -> dict:
    """~/reset, ~/pause(false), a real_time_factor set at 20 Hz each, commands at 100 Hz."""
    import rclpy
    from drillstring_msgs.msg import TopDriveCommand
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient
    from std_srvs.srv import SetBool, Trigger

    node = ros_node('load_storm')
    reset = node.create_client(Trigger, 'drillstring_sim/reset')
    pause = node.create_client(SetBool, 'drillstring_sim/pause')
    params = AsyncParameterClient(node, 'drillstring_sim')
    pub = node.create_publisher(TopDriveCommand, 'top_drive/speed_cmd', 10)
    reset.wait_for_service(timeout_sec=30.0)
    pause.wait_for_service(timeout_sec=30.0)
    params.wait_for_services(timeout_sec=30.0)
    latency: dict[str, list[float]] = {'reset': [], 'pause': [], 'param': []}
    sent = {'reset': 0, 'pause': 0, 'param': 0, 'commands': 0}

    def timed(kind: str, future) -> None:
        t0 = time.monotonic()
        sent[kind] += 1
        future.add_done_callback(lambda f: latency[kind].append(time.monotonic() - t0))

    node.create_timer(0.05, lambda: timed('reset', reset.call_async(Trigger.Request())))
    node.create_timer(0.05, lambda: timed('pause', pause.call_async(SetBool.Request(data=False))))
    node.create_timer(
        0.05,
        lambda: timed('param', params.set_parameters([Parameter('real_time_factor', value=1.0)])),
    )

    def command() -> None:
        pub.publish(TopDriveCommand(speed=6.0))
        sent['commands'] += 1

    node.create_timer(0.01, command)
    end = time.monotonic() + duration
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
    timers = list(node.timers)
    for timer in timers:
        node.destroy_timer(timer)
    end = time.monotonic() + 15.0  # the answers still due
    while time.monotonic() < end and any(len(latency[k]) < sent[k] for k in latency):
        rclpy.spin_once(node, timeout_sec=0.05)
    return {
        'sent': sent['commands'],
        'requests': {k: [sent[k], len(latency[k]), max(latency[k], default=0.0)] for k in latency},
    }


def monitor(duration: float) -> dict:
    """(receive time, send time, stamp) of every bit/state for ``duration`` s after the first.

    The send time is the DDS source timestamp, written by the node's own process when it
    published: its gaps are the node's, whatever the monitor's scheduling. Both times are
    monotonic seconds (the source timestamp is CLOCK_REALTIME, shifted by the offset between
    the two clocks).
    """
    import rclpy
    from drillstring_msgs.msg import BitState

    from drillstring_ros.runtime.transport import udp_only

    udp_only(os.environ)  # as the node: no shared-memory port to open, no 333 ms stall of its own
    node = ros_node('load_monitor')
    shift = time.monotonic() - time.time()
    states: list[tuple[float, float, float]] = []
    node.create_subscription(
        BitState,
        'bit/state',
        lambda m, info: states.append(
            (
                time.monotonic(),
                1e-9 * info['source_timestamp'] + shift,
                m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec,
            )
        ),
        1000,
    )
    while not states:
        rclpy.spin_once(node, timeout_sec=0.1)
    print('ready', flush=True)
    end = time.monotonic() + duration
    spins = []  # the monitor's own loop: a gap here is the monitor's, not the node's
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
        spins.append(time.monotonic())
    return {'states': states, 'spins': spins}


ROLES = {'controller': controller, 'busy': busy, 'storm': storm, 'monitor': monitor}


# -- the orchestration --------------------------------------------------------------------


def cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def waited_seconds(pid: int) -> float:
    """Time the threads of ``pid`` spent runnable but not running (s, /proc schedstat)."""
    total = 0
    for task in Path(f'/proc/{pid}/task').iterdir():
        try:
            total += int((task / 'schedstat').read_text().split()[1])
        except (OSError, IndexError):  # a thread that ended meanwhile
            pass
    return total * 1e-9


def role(env: dict[str, str], name: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, __file__, '--role', name, *args],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )


def result(proc: subprocess.Popen) -> dict:
    out, _ = proc.communicate(timeout=120)
    return json.loads(out.strip().splitlines()[-1])


def windows(pairs: list[tuple[float, float]], start: float, end: float) -> tuple[list, float]:
    """Simulated/wall ratio of each whole 1-s window in [start, end] and the longest gap (s)."""
    inside = [(w, s) for w, s in pairs if start <= w <= end]
    walls = [w for w, _ in inside]
    gap = max((b - a for a, b in zip(walls, walls[1:], strict=False)), default=float('inf'))
    ratios = []
    k = 0
    while start + k + 1.0 <= end:
        a = [s for w, s in inside if w <= start + k]
        b = [s for w, s in inside if w <= start + k + 1.0]
        if a and b:
            ratios.append(b[-1] - a[-1])
        k += 1
    return ratios, gap


def one_run(env: dict[str, str], scenario: str, duration: float, command: list[str]) -> dict:
    log = open(Path(env['ROS_LOG_DIR']) / 'node.log', 'a')
    node = subprocess.Popen(
        [*command, '--ros-args', '-p', 'real_time_factor:=1.0'],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=log,
    )
    try:
        watch = role(env, 'monitor', str(duration + 3.0))
        assert watch.stdout.readline().strip() == 'ready'
        time.sleep(1.0)
        idle0, t_idle = cpu_seconds(node.pid), time.monotonic()
        time.sleep(1.0)
        idle = (cpu_seconds(node.pid) - idle0) / (time.monotonic() - t_idle)
        start, cpu0, waited0 = time.monotonic(), cpu_seconds(node.pid), waited_seconds(node.pid)
        if scenario == 'storm':
            clients = [role(env, 'storm', str(duration))]
        else:
            nan = '1' if scenario == 'nan' else '0'
            clients = [
                role(env, 'controller', str(duration), nan),
                role(env, 'busy', str(duration)),
            ]
        reports = [result(c) for c in clients]
        end, cpu = time.monotonic(), cpu_seconds(node.pid) - cpu0
        waited = waited_seconds(node.pid) - waited0
        watched = result(watch)
    finally:
        node.send_signal(signal.SIGINT)
        try:
            node.wait(timeout=30)
        except subprocess.TimeoutExpired:
            node.kill()
        log.close()
    end = min(end, start + duration)
    states = watched['states']
    ratios, gap = windows([(sent, stamp) for _, sent, stamp in states], start + 0.5, end)
    _, delivery_gap = windows([(got, stamp) for got, _, stamp in states], start + 0.5, end)
    spins = [t for t in watched['spins'] if start + 0.5 <= t <= end]
    stall = max((b - a for a, b in zip(spins, spins[1:], strict=False)), default=0.0)
    commands = sum(r['sent'] for r in reports)
    out = {
        'scenario': scenario,
        'windows': [min(ratios, default=0.0), max(ratios, default=0.0)],
        'gap': gap,
        'delivery_gap': delivery_gap,
        'monitor_stall': stall,
        'commands': commands,
        'cpu_per_command_ms': 1e3 * cpu / commands if commands else 0.0,
        'cpu_over_idle_per_command_ms': 1e3 * (cpu - idle * (end - start)) / commands
        if commands
        else 0.0,
        'node_cpu_share': cpu / (end - start),
        'node_waited_share': waited / (end - start),
        'load': os.getloadavg()[0],
    }
    # the clients' verdict: the pace and the gaps; the storm's: every request answered and
    # parameter sets in time (its 20 resets per second restart the stream; pace and gaps are
    # printed)
    paced = WINDOW[0] <= out['windows'][0] and out['windows'][1] <= WINDOW[1]
    ok = scenario == 'storm' or (paced and gap <= MAX_GAP)
    for r in reports:
        if 'requests' in r:
            out['requests'] = r['requests']
            for kind, (sent, answered, worst) in r['requests'].items():
                ok = ok and answered == sent
                if kind == 'param':
                    ok = ok and worst <= MAX_PARAM_LATENCY
    out['ok'] = ok
    return out


def describe(r: dict) -> str:
    text = (
        f'{r["scenario"]:8s} {"ok  " if r["ok"] else "FAIL"} 1-s sim/wall '
        f'{r["windows"][0]:.3f}..{r["windows"][1]:.3f}, max gap {1e3 * r["gap"]:.0f} ms '
        f'sent, {1e3 * r["delivery_gap"]:.0f} ms received (the monitor itself stalled up to '
        f'{1e3 * r["monitor_stall"]:.0f} ms), '
        f'{r["commands"]} commands, node CPU {r["cpu_per_command_ms"]:.3f} ms/command '
        f'({r["cpu_over_idle_per_command_ms"]:.3f} over idle), node CPU share '
        f'{100 * r["node_cpu_share"]:.0f} %, node threads runnable without a CPU '
        f'{1e3 * r["node_waited_share"]:.0f} ms/s, load average {r["load"]:.1f}'
    )
    for kind, (sent, answered, worst) in r.get('requests', {}).items():
        text += f'\n         {kind}: {answered}/{sent} answered, slowest {1e3 * worst:.0f} ms'
    return text


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--role', choices=ROLES, help=argparse.SUPPRESS)
    parser.add_argument('--runs', type=int, default=3)
    parser.add_argument('--duration', type=float, default=20.0, help='s per run (storm: 10)')
    parser.add_argument('--scenario', nargs='+', default=['clients', 'nan', 'storm'])
    parser.add_argument(
        '--node',
        default=str(PREFIX / 'bin' / 'drillstring-sim'),
        help='the command that runs the node (another build, for a control run)',
    )
    args, rest = parser.parse_known_args()
    if args.role:
        params = [float(a) for a in rest]
        if args.role == 'controller':
            report = controller(params[0], 1000.0, bool(params[1]))
        else:
            report = ROLES[args.role](params[0])
        print(json.dumps(report), flush=True)
        return 0
    failures = 0
    with held_domain() as domain, tempfile.TemporaryDirectory() as tmp:
        if domain is None:
            print('every ROS domain is held by another session', file=sys.stderr)
            return 2
        env = build_ros_env(domain, Path(tmp), PREFIX)
        for k in range(args.runs):
            for scenario in args.scenario:
                duration = 10.0 if scenario == 'storm' else args.duration
                r = one_run(env, scenario, duration, shlex.split(args.node))
                failures += not r['ok']
                print(f'run {k + 1}: {describe(r)}', flush=True)
    return 1 if failures else 0


if __name__ == '__main__':
    sys.exit(main())
