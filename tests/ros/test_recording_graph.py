"""The node's MCAP holds the live graph: the topics it publishes and subscribes to, each message
as a subscriber in another process received it (counts, stamps, diagnostics, speed and WOB
commands with the sender's header, /tf_static once and the string's markers field for field),
stamps from the wall-clock start with ``stamp_origin:=wall``."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')
pytest.importorskip('tf2_msgs', reason='make setup builds tf2_msgs (interfaces/)')

from builtin_interfaces.msg import Time  # noqa: E402
from drillstring_msgs.msg import TopDriveCommand, WobCommand  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from msg_types import stamp_of  # noqa: E402
from node_harness import Peer, SimProcess, sim_command  # noqa: E402

DURATION = 2.0  # s simulated
LIVE = {
    '/bit/state',
    '/top_drive/state',
    '/top_drive/setpoint',
    '/top_drive/speed_cmd',
    '/drawworks/wob_cmd',
    '/drawworks/block_cmd',
    '/drawworks/state',
    '/rig/surface',
    '/rig/mwd',
    '/drillstring/lateral',
    '/drillstring/metrics',
    '/clock',
    '/diagnostics',
    '/drillstring/shape',
    '/tf_static',
    '/tf',
    '/drillstring/forecast',
}

# Subscribes to every topic of the node (depth 10000, reliable; the latched views transient
# local), prints 'ready' once it sees
# the node's publishers, then on the end of stdin one JSON line: per topic the received
# (stamp ns, summary) of each message.
LISTENER = r"""
import json, sys, threading
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.qos import DurabilityPolicy
from diagnostic_msgs.msg import DiagnosticArray
from drillstring_msgs.msg import (
    BitState, BlockCommand, DrawworksState, LateralDisplacement, MwdReport, StickSlipMetrics,
    SurfaceMeasurements, TopDriveCommand, TopDriveState, WobCommand)
from drillstring_msgs.action import Forecast
from rosgraph_msgs.msg import Clock
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

TYPES = {
    '/bit/state': BitState, '/top_drive/state': TopDriveState,
    '/top_drive/setpoint': TopDriveCommand, '/top_drive/speed_cmd': TopDriveCommand,
    '/drillstring/lateral': LateralDisplacement, '/clock': Clock, '/diagnostics': DiagnosticArray,
    '/drawworks/wob_cmd': WobCommand, '/drillstring/metrics': StickSlipMetrics,
    '/tf_static': TFMessage, '/drillstring/shape': MarkerArray, '/tf': TFMessage,
    '/drawworks/block_cmd': BlockCommand, '/drawworks/state': DrawworksState,
    '/rig/surface': SurfaceMeasurements, '/rig/mwd': MwdReport,
    '/drillstring/forecast': Forecast.Result,
}
LATCHED = ('/tf_static', '/drillstring/shape')
rclpy.init()
node = rclpy.create_node('listener')
seen = {name: [] for name in TYPES}
lock = threading.Lock()

def ns(t):
    return t.sec * 1_000_000_000 + t.nanosec

def summary(msg):
    if isinstance(msg, Clock):
        return ns(msg.clock), None
    if isinstance(msg, DiagnosticArray):
        return ns(msg.header.stamp), [
            [s.name, s.hardware_id, int.from_bytes(s.level, 'little'), s.message,
             [[kv.key, kv.value] for kv in s.values]] for s in msg.status]
    if isinstance(msg, TopDriveCommand):
        return ns(msg.header.stamp), [msg.header.frame_id, repr(msg.speed)]
    if isinstance(msg, WobCommand):
        return ns(msg.header.stamp), [msg.header.frame_id, repr(msg.wob)]
    if isinstance(msg, TFMessage):
        return ns(msg.transforms[0].header.stamp), [
            [t.header.frame_id, t.child_frame_id, ns(t.header.stamp),
             [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z],
             [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
              t.transform.rotation.w]] for t in msg.transforms]
    if isinstance(msg, MarkerArray):
        return ns(msg.markers[0].header.stamp), [
            [m.header.frame_id, ns(m.header.stamp), m.ns, m.id, m.type, m.action,
             [m.pose.position.x, m.pose.position.y, m.pose.position.z],
             [m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z,
              m.pose.orientation.w],
             [m.scale.x, m.scale.y, m.scale.z], [m.color.r, m.color.g, m.color.b, m.color.a],
             [[p.x, p.y, p.z] for p in m.points]] for m in msg.markers]
    return ns(msg.header.stamp), None

def keep(name):
    def callback(msg):
        with lock:
            seen[name].append(summary(msg))
    return callback

qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
latched = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
for name, kind in TYPES.items():
    node.create_subscription(kind, name, keep(name), latched if name in LATCHED else qos)
executor = SingleThreadedExecutor()
executor.add_node(node)
threading.Thread(target=executor.spin, daemon=True).start()
import time
while node.count_publishers('/bit/state') == 0 or node.count_publishers('/diagnostics') == 0:
    time.sleep(0.05)
print('ready', flush=True)
sys.stdin.read()
with lock:
    print(json.dumps(seen), flush=True)
"""


def level(value) -> int:
    return int.from_bytes(value, 'little') if isinstance(value, bytes) else int(value)


def ns(t) -> int:
    return t.sec * 10**9 + t.nanosec


def transform(t) -> list:
    """A decoded TransformStamped as LISTENER has it."""
    move, q = t.transform.translation, t.transform.rotation
    return [
        t.header.frame_id,
        t.child_frame_id,
        ns(t.header.stamp),
        [move.x, move.y, move.z],
        [q.x, q.y, q.z, q.w],
    ]


def marker(m) -> list:
    """A decoded Marker as LISTENER has it."""
    at, q, scale, color = m.pose.position, m.pose.orientation, m.scale, m.color
    return [
        m.header.frame_id,
        ns(m.header.stamp),
        m.ns,
        m.id,
        m.type,
        m.action,
        [at.x, at.y, at.z],
        [q.x, q.y, q.z, q.w],
        [scale.x, scale.y, scale.z],
        [color.r, color.g, color.b, color.a],
        [[p.x, p.y, p.z] for p in m.points],
    ]


def recording(path) -> tuple[dict, dict[str, list]]:
    """(the drillstring metadata, per channel the (log time ns, summary) as LISTENER has it)."""
    found: dict[str, list] = {}
    with path.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for channel in summary.channels.values():
            found[channel.topic] = []
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        for _, channel, message, msg in reader.iter_decoded_messages(log_time_order=True):
            topic = channel.topic
            if topic == '/diagnostics':
                what = [
                    [s.name, s.hardware_id, level(s.level), s.message]
                    + [[[v.key, v.value] for v in s.values]]
                    for s in msg.status
                ]
            elif topic in ('/top_drive/setpoint', '/top_drive/speed_cmd'):
                what = [msg.header.frame_id, repr(msg.speed)]
            elif topic == '/drawworks/wob_cmd':
                what = [msg.header.frame_id, repr(msg.wob)]
            elif topic in ('/tf_static', '/tf'):
                what = [transform(t) for t in msg.transforms]
            elif topic == '/drillstring/shape':
                what = [marker(m) for m in msg.markers]
            else:
                what = None
            stamp = stamp_of(topic, msg)
            found[topic].append((message.log_time, ns(stamp), what))
    return metadata['drillstring'], found


def test_the_recording_holds_the_live_topics_and_messages(tmp_path, ros_env, installed_package):
    path = tmp_path / 'run.mcap'
    listener = subprocess.Popen(
        [sys.executable, '-c', LISTENER],
        env=ros_env,
        cwd=ros_env['HOME'],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    wall_start = time.time_ns()
    sim = SimProcess(
        sim_command(installed_package),
        ros_env,
        'start_paused:=true',
        f'duration:={DURATION}',
        'stamp_origin:=wall',
        f'mcap_path:={path}',
    )
    peer = Peer(ros_env)
    try:
        assert listener.stdout.readline().strip() == 'ready'
        # a diagnostics message proves the listener is matched; the paused node publishes
        # nothing else before it is resumed
        assert peer.wait_until(lambda: len(peer.diag) > 0, 60.0), ''.join(sim.stderr)
        topics = peer.node.get_publisher_names_and_types_by_node('drillstring_sim', '/')
        subscribed = peer.node.get_subscriber_names_and_types_by_node('drillstring_sim', '/')
        assert peer.wait_until(lambda: peer.cmd.get_subscription_count() >= 2, 60.0)
        sent = TopDriveCommand(speed=7.0)
        sent.header.stamp, sent.header.frame_id = Time(sec=42, nanosec=5), 'driller'
        peer.cmd.publish(sent)
        peer.send(-3.0)  # rejected, recorded as sent
        wob = WobCommand(wob=1.2e5)
        wob.header.stamp, wob.header.frame_id = Time(sec=43, nanosec=6), 'driller'
        assert peer.wait_until(lambda: peer.wob_cmd.get_subscription_count() >= 2, 60.0)
        peer.wob_cmd.publish(wob)
        counted = ('commands_accepted', 'commands_rejected')
        assert peer.wait_until(
            lambda: all(
                peer.diag[-1].get(f'drillstring_sim: simulation/{k}') == '1' for k in counted
            ),
            60.0,
        )
        assert peer.pause(False).success
        code, out, err = sim.finish(timeout=120.0)
        assert code == 0, err
        live = json.loads(listener.communicate('', timeout=60.0)[0])
    finally:
        peer.close()
        sim.kill()
        listener.kill()
    metadata, recorded = recording(path)
    graph = {name for name, _ in topics} | {name for name, _ in subscribed}
    graph = {name for name in graph if '/_action/' not in name}  # the action's hidden topics
    assert set(recorded) == LIVE == graph - {'/rosout', '/parameter_events'}
    origin = int(metadata['stamp_origin'])
    assert wall_start <= origin <= time.time_ns()
    for topic in LIVE - {'/diagnostics'}:
        assert len(live[topic]) == len(recorded[topic]), topic
        assert [s for s, _ in live[topic]] == [s for _, s, _ in recorded[topic]], topic
        # the node's time (a command's is its sender's; an MWD report arrives after its stamp)
        if topic not in ('/top_drive/speed_cmd', '/drawworks/wob_cmd', '/rig/mwd'):
            assert all(log == stamp >= origin for log, stamp, _ in recorded[topic]), topic
    commands = [what for _, _, what in recorded['/top_drive/speed_cmd']]
    assert commands == [['driller', '7.0'], ['', '-3.0']]
    assert recorded['/top_drive/speed_cmd'][0][1] == 42 * 10**9 + 5
    assert [w for _, _, w in recorded['/drawworks/wob_cmd']] == [['driller', '120000.0']]
    assert recorded['/drawworks/wob_cmd'][0][1] == 43 * 10**9 + 6
    # the latched views: /tf_static once at the start, a MarkerArray with each profile, as
    # the subscriber received them field for field
    for topic in ('/tf_static', '/drillstring/shape', '/tf'):
        assert [w for _, w in live[topic]] == [w for _, _, w in recorded[topic]], topic
    assert len(recorded['/tf_static']) == 1 and recorded['/tf_static'][0][0] == origin
    assert len(recorded['/drillstring/shape']) == len(recorded['/drillstring/lateral'])
    assert [w for _, w in live['/top_drive/setpoint']][-1] == ['top_drive', '7.0']
    # every diagnostics message since the listener was matched, as published (all statuses)
    file_diagnostics = [(s, w) for _, s, w in recorded['/diagnostics']]
    live_diagnostics = [tuple(d) for d in live['/diagnostics']]
    assert len(live_diagnostics) >= 3
    assert file_diagnostics[-len(live_diagnostics) :] == live_diagnostics
    assert [status[0] for status in live_diagnostics[-1][1]] == [
        'drillstring_sim: simulation',
        'drillstring_sim: recording',
        'drillstring_sim: clock',
    ]
    # the final report closes even this short run: at the last published stamp
    assert live_diagnostics[-1][0] == live['/bit/state'][-1][0] == origin + round(DURATION * 1e9)
