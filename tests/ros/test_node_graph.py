"""The ``drillstring_sim`` node as a real process on a private ROS graph.

The node runs as its own process; this test process publishes commands, calls services and
sets parameters through rclpy; a third process with ``use_sim_time`` checks /clock.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import math
import sys
import time
from itertools import pairwise
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')

from drillstring_msgs.msg import BitState  # noqa: E402
from node_harness import (  # noqa: E402
    CFG,
    MAX_ACCEL,
    TOP0,
    node_with_peer,
    run_script,
    shared_env,
    sim_command,
)

from drillstring_ros.runtime.options import SPECS  # noqa: E402


@pytest.fixture(scope='module')
def rig(ros_domain_id, installed_package, tmp_path_factory):
    """One node (real time factor 3, default scenario) and a peer in this process."""
    env = shared_env(ros_domain_id, installed_package, tmp_path_factory.mktemp('rig'))
    command = sim_command(installed_package)
    with node_with_peer(command, env, 'real_time_factor:=3.0', 'lateral_rate:=5.0') as (
        sim,
        peer,
    ):
        yield sim, peer, env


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
    # the self-excited torsional oscillation (period about 4.4 s) makes the bit speed swing by
    # several rad/s: average over about three periods after the ramp
    peer.wait_sim(t_cmd + ramp + 1.0 + 13.5)
    with peer.lock:
        top = [(t, m.speed) for t, m in peer.top]
        bits = [(t, m) for t, m in peer.bit]
    slopes = [(s1 - s0) / (t1 - t0) for (t0, s0), (t1, s1) in pairwise(top) if t1 > t0]
    assert max(abs(s) for s in slopes) <= MAX_ACCEL * (1 + 1e-6)
    before = [s for t, s in top if t <= t_cmd]
    assert abs(before[-1] - TOP0) < 1e-9
    reached = [t for t, s in top if abs(s - target) < 1e-9]
    assert reached, f'top speed never reached {target}: last {top[-1]}'
    started = [t for t, s in top if t > t_cmd and abs(s - TOP0) > 1e-9][0]
    print(f'command latency {started - t_cmd:.3f} s, ramp {reached[0] - started:.3f} s')
    assert started - t_cmd < 1.0  # s of simulated time: the command reached the node
    # at full acceleration the ramp takes `ramp` s (sampled once per 10 ms control period)
    assert ramp - 0.011 <= reached[0] - started <= ramp + 0.011
    assert all(abs(s - target) < 1e-9 for t, s in top if t >= reached[0])
    # the bit follows: its mean speed after the ramp is near the new top speed (the string
    # cannot wind up without bound), far from the old one
    speed_after = [m.speed for t, m in bits if reached[0] + 1.0 <= t <= reached[0] + 14.2]
    mean_after = sum(speed_after) / len(speed_after)
    print(f'bit speed mean {mean_after:.3f} rad/s after the step {TOP0} -> {target} rad/s')
    assert abs(mean_after - target) < 0.3 * (target - TOP0)
    physical([m for _, m in bits])


def test_use_sim_time_peer_sees_clock_advance_with_the_stamps(rig):
    """A ``use_sim_time`` node in its own process: /clock carries the stamp of every
    bit/state, and the peer's own clock never goes back and reaches the last stamp it saw.
    (How far the peer's clock trails a stamp depends on its own scheduling, not on the node.)"""
    sim, peer, env = rig
    probe = run_script(PROBE, env, 120)
    assert probe.returncode == 0, probe.stderr
    seen = json.loads(probe.stdout)
    stamps, nows, clocks = seen['stamps'], seen['nows'], set(seen['clocks'])
    assert len(stamps) >= 100
    assert all(b > a for a, b in pairwise(stamps))
    assert all(b >= a for a, b in pairwise(nows)) and nows[-1] > nows[0]
    assert seen['final'] >= stamps[-1]
    # both subscriptions start at discovery: compare where both have messages
    common = [s for s in stamps if min(clocks) <= s <= max(clocks)]
    assert len(common) >= 50 and all(s in clocks for s in common)


PROBE = r"""
import json, time, rclpy
from rclpy.parameter import Parameter
from drillstring_msgs.msg import BitState
from rosgraph_msgs.msg import Clock
rclpy.init()
node = rclpy.create_node('probe', parameter_overrides=[Parameter('use_sim_time', value=True)])
stamps, nows, clocks = [], [], []
def seconds(t):
    return t.sec + 1e-9 * t.nanosec
def now():
    return node.get_clock().now().nanoseconds * 1e-9
def on_bit(msg):
    if now() > 0:
        stamps.append(seconds(msg.header.stamp))
        nows.append(now())
node.create_subscription(BitState, 'bit/state', on_bit, 1000)
node.create_subscription(Clock, '/clock', lambda m: clocks.append(seconds(m.clock)), 1000)
end = time.monotonic() + 100
while len(stamps) < 100 and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
while stamps and now() < stamps[-1] and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
print(json.dumps({'stamps': stamps, 'nows': nows, 'clocks': clocks, 'final': now()}))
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

    def fresh() -> list:
        """States after the reset: later stamps, the depth back near 0 (in flight ones not)."""
        return [(t, m) for t, m in peer.bit if t > t_before and m.depth < 0.5 * depth_before]

    def fresh_with_top_state() -> bool:
        after = fresh()
        return bool(after) and any(t == after[0][0] for t, _ in peer.top)

    # synchronised on the messages: states published before the reset may still be in flight
    assert peer.wait_until(fresh_with_top_state, 60.0), 'no state after the reset'
    with peer.lock:
        stamps = [t for t, _ in peer.bit]
        t_new, first = fresh()[0]
        top = {t: m.speed for t, m in peer.top}
    assert all(b > a for a, b in pairwise(stamps))  # monotonic across the reset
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
        ('use_sim_time', True, ['wall clock', 'fixed']),  # rclpy's own: the node is the clock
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


def after_switch(stamps: list[float], step: float, within: float) -> list[float]:
    """The steps between ``stamps`` (s) from the first one within ``within`` of ``step`` on."""
    steps = [b - a for a, b in pairwise(stamps)]
    first = next((i for i, d in enumerate(steps) if abs(d - step) < within), len(steps))
    return steps[first:]


def test_rates_change_at_run_time_and_lateral_profiles_are_consistent(rig):
    sim, peer, _ = rig
    t0 = peer.sim_time()
    assert peer.set_param('publish_rate', 50.0).successful
    assert peer.set_param('lateral_rate', 2.0).successful

    def switched() -> bool:  # on the messages: the node applies a rate at its next period
        bit = after_switch([t for t, _ in peer.bit if t > t0], 0.02, 1e-6)
        lateral = after_switch([t for t, _ in peer.lateral if t > t0], 0.5, 0.021)
        return len(bit) >= 100 and len(lateral) >= 3

    assert peer.wait_until(switched, 60.0), 'the new rates were not seen'
    with peer.lock:
        steps = after_switch([t for t, _ in peer.bit if t > t0], 0.02, 1e-6)
        lateral = [(t, m) for t, m in peer.lateral if t > t0]
    assert peer.set_param('lateral_rate', 5.0).successful
    assert peer.set_param('publish_rate', 100.0).successful
    assert min(steps) == pytest.approx(0.02, abs=1e-6) and max(steps) < 0.021
    spacing = after_switch([t for t, _ in lateral], 0.5, 0.021)  # one period
    assert spacing and all(abs(d - 0.5) < 0.021 for d in spacing), spacing
    n_nodes = CFG.discretization.elements + 1
    for _, m in lateral:
        assert len(m.x) == len(m.y) == len(m.z) == len(m.radial) == len(m.contact) == n_nodes
        assert m.x[0] == 0.0 and m.x[-1] == pytest.approx(CFG.geometry.length)
        for y, z, r in zip(m.y, m.z, m.radial, strict=True):
            assert r == pytest.approx(math.hypot(y, z), abs=1e-12)


def test_every_parameter_is_described_with_its_range(rig):
    sim, peer, _ = rig
    names = [spec.name for spec in SPECS]
    response = peer.call(peer.params.describe_parameters(names))
    described = dict(zip(names, response.descriptors, strict=True))
    for spec in SPECS:
        d = described[spec.name]
        assert d.description, spec.name
        assert d.read_only == spec.read_only, spec.name
        if spec.kind is float and spec.low is not None:
            (r,) = d.floating_point_range
            assert (r.from_value, r.to_value) == (spec.low, spec.high), spec.name
    assert described['config_file'].read_only and not described['real_time_factor'].read_only
    assert 'one of: off, save, spawn, connect' in described['rerun'].additional_constraints


README = Path(__file__).resolve().parents[2] / 'README.md'
# What rclpy gives every node, listed in the README as such, not one by one.
RCLPY_TOPICS = {'/rosout', '/parameter_events'}
RCLPY_SERVICES = {
    'describe_parameters',
    'get_parameter_types',
    'get_parameters',
    'get_type_description',
    'list_parameters',
    'set_parameters',
    'set_parameters_atomically',
}


def readme_table(heading: str) -> list[list[str]]:
    """The rows (cells) of the table under the README's ``### heading``."""
    text = README.read_text()
    section = text.split(f'\n### {heading}\n', 1)[1].split('\n#', 1)[0]
    rows = [line.strip('|').split('|') for line in section.splitlines() if line.startswith('| `')]
    return [[cell.strip() for cell in row] for row in rows]


def first_name(cell: str) -> str:
    return cell.split('`')[1]


def graph_name(name: str) -> str:
    """A README name as the node in the root namespace resolves it."""
    return (
        name.replace('~/', '/drillstring_sim/')
        if name.startswith('~/')
        else '/' + name.lstrip('/')
    )


def test_the_readme_lists_what_the_node_advertises(rig):
    """The node's topics and services seen from this process (another one than the node)
    against the README's tables, both ways; and the executables against the installed ones."""
    sim, peer, _ = rig
    node = peer.node
    time.sleep(1.0)  # discovery of every endpoint
    published = dict(node.get_publisher_names_and_types_by_node('drillstring_sim', '/'))
    subscribed = dict(node.get_subscriber_names_and_types_by_node('drillstring_sim', '/'))
    services = dict(node.get_service_names_and_types_by_node('drillstring_sim', '/'))
    topics = {
        graph_name(first_name(row[0])): (first_name(row[1]), row[2].split()[0].rstrip(':'))
        for row in readme_table('Topics')
    }
    seen = {name: (types[0], 'publishes') for name, types in published.items()}
    seen |= {name: (types[0], 'subscribes') for name, types in subscribed.items()}
    for name in RCLPY_TOPICS:
        seen.pop(name, None)
    seen = {name: v for name, v in seen.items() if '/_action/' not in name}  # actions' own
    if importlib.util.find_spec('tf2_msgs.msg') is None or not hasattr(
        importlib.import_module('tf2_msgs.msg'), 'TFMessage'
    ):  # the node publishes no TF without tf2_msgs (it says so in its log)
        topics.pop('/tf_static', None)
    assert seen == topics
    listed = {
        graph_name(first_name(row[0])): first_name(row[1]) for row in readme_table('Services')
    }
    advertised = {
        name: types[0]
        for name, types in services.items()
        if name.rsplit('/', 1)[1] not in RCLPY_SERVICES and '/_action/' not in name
    }
    assert advertised == listed
    actions = {name.split('/_action/')[0] for name in services if '/_action/' in name}
    assert actions == {graph_name(first_name(row[0])) for row in readme_table('Actions')}
    executables = {first_name(row[0]) for row in readme_table('Executables')}
    bin_dir = Path(sys.executable).parent
    assert executables == {p.name for p in bin_dir.glob('drillstring*')}
