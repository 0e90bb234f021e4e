"""The ``drillstring_sim`` node as real processes on a private ROS graph.

The node runs as its own process; this test process publishes commands, calls services and
sets parameters through rclpy; a third process with ``use_sim_time`` checks /clock.
"""

from __future__ import annotations

import json
import math
import os
import random
import signal
import subprocess
import sys
import threading
import time
from itertools import pairwise
from pathlib import Path

import pytest

rclpy = pytest.importorskip('rclpy')
drillstring_msgs = pytest.importorskip('drillstring_msgs')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from drillstring_msgs.msg import BitState, TopDriveCommand, TopDriveState  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402
from rclpy.qos import qos_profile_sensor_data  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from drillstring_ros.config import load_config  # noqa: E402

CFG = load_config()
PARAMS_FILE = Path(__file__).parent.parent / 'drillstring_ros' / 'params' / 'sim.yaml'
MAX_ACCEL = CFG.operation.max_top_accel
TOP0 = CFG.operation.top_speed


def node_command() -> list[str]:
    """The installed ``drillstring-sim`` next to this interpreter, else the module."""
    exe = Path(sys.executable).with_name('drillstring-sim')
    return [str(exe)] if exe.exists() else [sys.executable, '-m', 'drillstring_ros.node']


def ros_environment() -> dict[str, str]:
    """A private, localhost-only ROS graph for one node process and its peers."""
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(random.Random(os.getpid() * 1000 + time.time_ns()).randint(1, 100))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    return env


class SimProcess:
    """The node in its own process; stderr collected by a reader thread."""

    def __init__(self, env: dict[str, str], *params: str, params_file: Path | None = None):
        args = node_command() + ['--ros-args']
        if params_file is not None:
            args += ['--params-file', str(params_file)]
        for p in params:
            args += ['-p', p]
        self.proc = subprocess.Popen(
            args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        self.stdout: list[str] = []
        self.stderr: list[str] = []
        self._readers = [
            threading.Thread(target=self._read, args=(f, into), daemon=True)
            for f, into in ((self.proc.stdout, self.stdout), (self.proc.stderr, self.stderr))
        ]
        for r in self._readers:
            r.start()

    @staticmethod
    def _read(stream, into: list[str]) -> None:
        for line in stream:
            into.append(line)

    def wait_log(self, text: str, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end and self.proc.poll() is None:
            if any(text in line for line in self.stderr):
                return True
            time.sleep(0.05)
        return any(text in line for line in self.stderr)

    def finish(self, timeout: float = 10.0) -> tuple[int, str, str]:
        """Wait for the exit: (return code, stdout, stderr)."""
        self.proc.wait(timeout=timeout)
        for r in self._readers:
            r.join(timeout=2.0)
        return self.proc.returncode, ''.join(self.stdout), ''.join(self.stderr)

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


class Peer:
    """An rclpy node in this test process: subscribes to everything, sends commands."""

    def __init__(self, env: dict[str, str]):
        self.context = Context()
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        rclpy.init(
            context=self.context,
            domain_id=int(env['ROS_DOMAIN_ID']),
            signal_handler_options=SignalHandlerOptions.NO,
        )
        self.node = rclpy.create_node('test_peer', context=self.context)
        self.lock = threading.Lock()
        self.bit: list[tuple[float, BitState]] = []
        self.top: list[tuple[float, TopDriveState]] = []
        self.clock: list[tuple[float, float]] = []  # (wall receive time, clock)
        self.diag: list[dict[str, str]] = []
        n = self.node
        n.create_subscription(BitState, 'bit/state', self._keep(self.bit), 100)
        n.create_subscription(TopDriveState, 'top_drive/state', self._keep(self.top), 100)
        n.create_subscription(Clock, '/clock', self._on_clock, qos_profile_sensor_data)
        n.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)
        self.cmd = n.create_publisher(TopDriveCommand, 'top_drive/speed_cmd', 10)
        self.reset_client = n.create_client(Trigger, 'drillstring_sim/reset')
        self.pause_client = n.create_client(SetBool, 'drillstring_sim/pause')
        self.params = AsyncParameterClient(n, 'drillstring_sim')
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(n)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _keep(self, into: list):
        def callback(msg):
            with self.lock:
                into.append((seconds(msg.header.stamp), msg))

        return callback

    def _on_clock(self, msg: Clock) -> None:
        with self.lock:
            self.clock.append((time.monotonic(), seconds(msg.clock)))

    def _on_diag(self, msg: DiagnosticArray) -> None:
        values = {}
        for st in msg.status:
            values[f'{st.name}/message'] = st.message
            values.update({f'{st.name}/{kv.key}': kv.value for kv in st.values})
        with self.lock:
            self.diag.append(values)

    def latest(self, what: list):
        with self.lock:
            return what[-1] if what else None

    def wait_until(self, predicate, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self.lock:
                if predicate():
                    return True
            time.sleep(0.02)
        return False

    def sim_time(self) -> float:
        last = self.latest(self.bit)
        return last[0] if last else -1.0

    def wait_sim(self, t: float, timeout: float = 60.0) -> None:
        assert self.wait_until(lambda: self.bit and self.bit[-1][0] >= t, timeout), (
            f'sim time did not reach {t} s (at {self.sim_time()})'
        )

    def send(self, speed: float) -> None:
        self.cmd.publish(TopDriveCommand(speed=speed))

    def call(self, future, timeout: float = 30.0):
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            time.sleep(0.01)
        assert future.done(), 'no answer'
        return future.result()

    def reset(self) -> Trigger.Response:
        assert self.reset_client.wait_for_service(timeout_sec=10.0)
        return self.call(self.reset_client.call_async(Trigger.Request()), 120.0)

    def pause(self, on: bool) -> SetBool.Response:
        assert self.pause_client.wait_for_service(timeout_sec=10.0)
        return self.call(self.pause_client.call_async(SetBool.Request(data=on)))

    def set_param(self, name: str, value):
        assert self.params.wait_for_services(timeout_sec=10.0)
        response = self.call(self.params.set_parameters([Parameter(name, value=value)]))
        return response.results[0]

    def get_param(self, name: str):
        response = self.call(self.params.get_parameters([name]))
        return response.values[0]

    def diagnostic(self, key: str, timeout: float = 5.0, after: int = 0) -> str:
        """The value of a diagnostics key in a message received after ``after`` messages."""
        full = f'drillstring_sim: simulation/{key}'
        assert self.wait_until(lambda: len(self.diag) > after and full in self.diag[-1], timeout)
        return self.latest(self.diag)[full]

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def seconds(t) -> float:
    return t.sec + 1e-9 * t.nanosec


@pytest.fixture(scope='module')
def rig():
    """One node (real time factor 3, default scenario) and a peer in this process."""
    env = ros_environment()
    sim = SimProcess(env, 'real_time_factor:=3.0', 'lateral_rate:=5.0')
    peer = Peer(env)
    try:
        assert peer.wait_until(lambda: len(peer.bit) > 5, 120.0), ''.join(sim.stderr)
        yield sim, peer, env
    finally:
        peer.close()
        sim.proc.send_signal(signal.SIGINT)
        try:
            sim.finish()
        finally:
            sim.kill()


def physical(bits: list[BitState]) -> None:
    for m in bits:
        for v in (m.speed, m.rop, m.wob, m.torque, m.depth):
            assert math.isfinite(v)
        assert m.wob >= 0.0
        assert abs(m.rop) < 0.1  # m/s: 360 m/h is far beyond any drilling rate
        assert abs(m.torque) < 1.0e5  # N m
        assert abs(m.speed) < 100.0  # rad/s


def test_setpoint_step_followed_within_the_acceleration_limit(rig):
    sim, peer, _ = rig
    peer.wait_sim(0.5)
    target = 8.0
    t_cmd = peer.sim_time()
    peer.send(target)
    ramp = (target - TOP0) / MAX_ACCEL
    peer.wait_sim(t_cmd + ramp + 4.0)
    with peer.lock:
        top = [(t, m.speed) for t, m in peer.top]
        bits = [(t, m) for t, m in peer.bit]
    slopes = [(s1 - s0) / (t1 - t0) for (t0, s0), (t1, s1) in pairwise(top) if t1 > t0]
    assert max(abs(s) for s in slopes) <= MAX_ACCEL * (1 + 1e-6)
    before = [s for t, s in top if t <= t_cmd]
    assert abs(before[-1] - TOP0) < 1e-9
    reached = [t for t, s in top if abs(s - target) < 1e-9]
    assert reached, f'top speed never reached {target}: last {top[-1]}'
    # at full acceleration the ramp takes `ramp` s; the command arrives within one period
    assert t_cmd + ramp - 0.05 <= reached[0] <= t_cmd + ramp + 0.3
    assert all(abs(s - target) < 1e-9 for t, s in top if t >= reached[0])
    speed_before = [m.speed for t, m in bits if t_cmd - 0.5 <= t <= t_cmd]
    speed_after = [m.speed for t, m in bits if t >= reached[0] + 1.0]
    mean_before = sum(speed_before) / len(speed_before)
    mean_after = sum(speed_after) / len(speed_after)
    print(f'bit speed mean {mean_before:.3f} -> {mean_after:.3f} rad/s (top {TOP0} -> {target})')
    assert mean_after - mean_before > 0.5 * (target - TOP0)
    physical([m for _, m in bits])


def test_use_sim_time_peer_sees_clock_advance_with_the_stamps(rig):
    sim, peer, env = rig
    probe = subprocess.run(
        [sys.executable, '-c', PROBE],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert probe.returncode == 0, probe.stderr
    pairs = json.loads(probe.stdout)
    assert len(pairs) >= 50
    stamps = [s for s, _ in pairs]
    nows = [n for _, n in pairs]
    assert all(b > a for a, b in pairwise(stamps))
    assert nows[-1] - nows[0] > 0.3
    # /clock carries the stamp of each bit/state just before it; the peer handles the two
    # topics in its own order, so its clock may differ from a stamp by a few control periods
    diffs = sorted(abs(n - s) for s, n in pairs[10:])
    print(f'|clock - stamp|: median {diffs[len(diffs) // 2]:.4f} s, max {diffs[-1]:.4f} s')
    assert diffs[len(diffs) // 2] <= 0.0101
    assert diffs[-1] <= 0.1


PROBE = r"""
import json, time, rclpy
from rclpy.parameter import Parameter
from drillstring_msgs.msg import BitState
rclpy.init()
node = rclpy.create_node('probe', parameter_overrides=[Parameter('use_sim_time', value=True)])
pairs = []
def on_bit(msg):
    now = node.get_clock().now().nanoseconds * 1e-9
    if now > 0:
        pairs.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, now))
node.create_subscription(BitState, 'bit/state', on_bit, 100)
end = time.monotonic() + 30
while len(pairs) < 100 and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
print(json.dumps(pairs))
"""


def test_bad_commands_rejected_counted_and_publishing_goes_on(rig):
    sim, peer, _ = rig
    n_diag = len(peer.diag)
    before = int(peer.diagnostic('commands_rejected', after=n_diag))
    speed_before = peer.latest(peer.top)[1].speed
    t0 = peer.sim_time()
    bad = [math.nan, math.inf, -math.inf, -1.0, -50.0, 1.0e9, CFG.operation.max_top_speed + 1]
    for v in bad:
        peer.send(v)
    n_diag = len(peer.diag)
    assert peer.wait_until(
        lambda: (
            len(peer.diag) > n_diag
            and int(peer.diag[-1]['drillstring_sim: simulation/commands_rejected'])
            >= before + len(bad)
        ),
        10.0,
    )
    assert int(peer.diagnostic('commands_rejected')) == before + len(bad)
    peer.wait_sim(t0 + 1.0)
    assert abs(peer.latest(peer.top)[1].speed - speed_before) < 1e-9
    assert any('rejected' in line for line in sim.stderr)


def test_pause_stops_time_and_resume_continues(rig):
    sim, peer, _ = rig
    peer.wait_sim(peer.sim_time() + 0.1)
    r = peer.pause(True)
    assert r.success and 'paused' in r.message
    time.sleep(0.5)
    t_paused = peer.sim_time()
    n_clock = len(peer.clock)
    time.sleep(1.5)
    assert peer.sim_time() == t_paused
    assert len(peer.clock) == n_clock
    assert peer.wait_until(
        lambda: peer.diag and peer.diag[-1].get('drillstring_sim: simulation/paused') == 'True',
        5.0,
    )
    r = peer.pause(False)
    assert r.success and 'running' in r.message
    peer.wait_sim(t_paused + 0.5, timeout=20.0)


def test_reset_gives_a_new_initial_state_and_a_new_realization(rig):
    sim, peer, _ = rig
    peer.send(7.0)
    peer.wait_sim(peer.sim_time() + 1.0)
    depth_before = peer.latest(peer.bit)[1].depth
    assert depth_before > 0.0
    t_before = peer.sim_time()
    r = peer.reset()
    assert r.success, r.message
    t_reset = peer.sim_time()
    peer.wait_sim(t_reset + 0.1)
    with peer.lock:
        stamps = [t for t, _ in peer.bit]
        fresh = [(t, m) for t, m in peer.bit if t > t_before and m.depth < 0.5 * depth_before]
        top = {t: m.speed for t, m in peer.top}
    assert all(b > a for a, b in pairwise(stamps))  # monotonic across the reset
    assert fresh, 'no state after the reset'
    t_new, first = fresh[0]
    assert first.depth < 1e-3 * depth_before
    assert abs(top[t_new] - TOP0) < 1e-9  # back at the initial top speed, command dropped
    # with delta > 0 each reset draws a new germ: a new realization
    assert peer.set_param('delta', 0.1).successful
    r = peer.reset()
    assert r.success and 'new configuration' in r.message, r.message
    n_diag = len(peer.diag)
    assert peer.diagnostic('realization', after=n_diag) == '0'
    r = peer.reset()
    assert r.success and 'realization 1' in r.message, r.message
    n_diag = len(peer.diag)
    assert peer.diagnostic('realization', after=n_diag) == '1'
    assert peer.diagnostic('delta') == '0.1'


@pytest.mark.parametrize(
    ('name', 'value', 'words'),
    [
        ('real_time_factor', -1.0, ['real_time_factor']),
        ('publish_rate', 0.0, ['publish_rate']),
        ('lateral_rate', 200.0, ['lateral_rate', 'publish_rate']),
        ('delta', 0.7, ['delta']),
        ('initial_top_speed', 40.0, ['top_speed', 'max_top_speed']),
        ('dt', 0.5, ['dt']),
        ('duration', 'long', ['type']),
        ('mcap_path', 'x.mcap', ['read-only']),
    ],
)
def test_invalid_parameter_updates_refused_with_a_reason(rig, name, value, words):
    sim, peer, _ = rig
    before = peer.get_param(name)
    result = peer.set_param(name, value)
    assert not result.successful
    print(f'{name}={value!r}: {result.reason}')
    for w in words:
        assert w in result.reason
    assert peer.get_param(name) == before


def test_valid_parameter_update_accepted_integer_as_double(rig):
    sim, peer, _ = rig
    result = peer.set_param('real_time_factor', 4)
    assert result.successful, result.reason
    value = peer.get_param('real_time_factor')
    assert value.type == 3 and value.double_value == 4.0  # PARAMETER_DOUBLE
    assert peer.set_param('real_time_factor', 3.0).successful


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_signal_shuts_down_cleanly_within_two_seconds(signum):
    env = ros_environment()
    sim = SimProcess(env, 'real_time_factor:=1.0')
    try:
        assert sim.wait_log('stepping', 120.0), ''.join(sim.stderr)
        time.sleep(1.0)
        t0 = time.monotonic()
        sim.proc.send_signal(signum)
        code, out, err = sim.finish(timeout=10.0)
        elapsed = time.monotonic() - t0
    finally:
        sim.kill()
    print(f'{signal.Signals(signum).name}: exit {code} after {elapsed:.3f} s')
    assert code == 0, err
    assert elapsed < 2.0
    assert 'Traceback' not in err and 'Traceback' not in out
    assert 'summary' in out


def test_duration_stops_with_a_summary_and_startup_errors_are_one_line():
    env = ros_environment()
    sim = SimProcess(env, 'duration:=1.5', 'real_time_factor:=0', params_file=PARAMS_FILE)
    code, out, err = sim.finish(timeout=120.0)
    assert code == 0, err
    for text in ('1.500 s simulated', 'mean ROP', 'mean WOB', 'bit speed', 'real-time factor'):
        assert text in out
    bad = SimProcess(env, 'delta:=0.9')
    code, out, err = bad.finish(timeout=60.0)
    assert code == 2
    assert 'delta' in err and 'Traceback' not in err
    bad = SimProcess(env, 'rerun:=sideways')
    code, out, err = bad.finish(timeout=60.0)
    assert code == 2 and 'rerun' in err and 'Traceback' not in err
