"""Standard views from a subscriber process: /tf_static (rig z up, drillstring x down, bit at
the string's length) and the string's shape as a MarkerArray at the lateral rate, equal to
drillstring/lateral."""

from __future__ import annotations

import json
import math
import sys
import types

import numpy as np
import pytest

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')
pytest.importorskip('visualization_msgs')

from node_harness import CFG, SimProcess, run_script, sim_command  # noqa: E402

from drillstring_ros.ros import views  # noqa: E402

# Waits for the paused node, resumes it, collects /tf_static, the markers and the lateral
# profiles until the node has ended (its duration), prints one JSON line.
SUBSCRIBER = r"""
import json, os, threading, time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from drillstring_msgs.msg import LateralDisplacement
from std_srvs.srv import SetBool
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

rclpy.init()
node = rclpy.create_node('viewer')
latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
tf, markers, laterals, moving = [], [], [], []

def ns(t):
    return t.sec * 1_000_000_000 + t.nanosec

def on_tf(msg):
    tf.extend([t.header.frame_id, t.child_frame_id,
               [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z],
               [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
                t.transform.rotation.w]] for t in msg.transforms)

def on_markers(msg):
    markers.append([[m.ns, m.type, m.header.frame_id, ns(m.header.stamp),
                     [[p.x, p.y, p.z] for p in m.points],
                     [m.pose.position.x, m.scale.x, m.scale.y, m.scale.z],
                     [m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z,
                      m.pose.orientation.w]] for m in msg.markers])

def on_moving(msg):
    moving.extend([ns(t.header.stamp), t.header.frame_id, t.child_frame_id,
                   t.transform.translation.x, [t.transform.rotation.x, t.transform.rotation.w]]
                  for t in msg.transforms)

def on_lateral(msg):
    laterals.append([ns(msg.header.stamp), list(msg.x), list(msg.y), list(msg.z)])

node.create_subscription(TFMessage, '/tf_static', on_tf, latched)
node.create_subscription(MarkerArray, 'drillstring/shape', on_markers, 1000)
node.create_subscription(LateralDisplacement, 'drillstring/lateral', on_lateral, 1000)
node.create_subscription(TFMessage, '/tf', on_moving, 1000)
executor = SingleThreadedExecutor()
executor.add_node(node)
threading.Thread(target=executor.spin, daemon=True).start()
pause = node.create_client(SetBool, 'drillstring_sim/pause')
assert pause.wait_for_service(timeout_sec=60)
while not tf or not node.count_publishers('drillstring/shape') or not node.count_publishers('/tf'):
    time.sleep(0.05)
future = pause.call_async(SetBool.Request(data=False))
while node.count_publishers('drillstring/shape') > 0:  # until the node has ended
    time.sleep(0.05)
print(json.dumps({'tf': tf, 'markers': markers, 'laterals': laterals, 'moving': moving}),
      flush=True)
executor.shutdown(timeout_sec=2)
os._exit(0)
"""


def rotate(q: list[float], v: np.ndarray) -> np.ndarray:
    """``v`` turned by the unit quaternion ``q`` = (x, y, z, w)."""
    u, w = np.array(q[:3]), q[3]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


def test_tf_static_and_markers_from_a_subscriber_process(ros_env, installed_package):
    pytest.importorskip('tf2_msgs', reason='make setup builds tf2_msgs (interfaces/)')
    sim = SimProcess(
        sim_command(installed_package),
        ros_env,
        'start_paused:=true',
        'duration:=1.0',
        'lateral_rate:=10.0',
    )
    try:
        seen = run_script(SUBSCRIBER, ros_env, 180)
        code, _, err = sim.finish(timeout=60.0)
    finally:
        sim.kill()
    assert seen.returncode == 0, seen.stderr + ''.join(sim.stderr)
    assert code == 0, err
    got = json.loads(seen.stdout)
    frames = {(parent, child): (move, q) for parent, child, move, q in got['tf']}
    assert set(frames) == {
        ('rig', 'drillstring'),
        ('drillstring', 'top_drive'),
        ('drillstring', 'bit'),
    }
    down = frames[('rig', 'drillstring')][1]
    # the drillstring frame's x is the rig's -z (down), its axes right-handed
    np.testing.assert_allclose(rotate(down, np.array([1.0, 0, 0])), [0, 0, -1], atol=1e-12)
    np.testing.assert_allclose(rotate(down, np.array([0, 1.0, 0])), [0, 1, 0], atol=1e-12)
    laterals = got['laterals']
    length = sum(s.length for s in CFG.geometry.sections)
    assert laterals[0][1][-1] == pytest.approx(length)
    assert frames[('drillstring', 'bit')][0] == [laterals[0][1][-1], 0.0, 0.0]
    assert frames[('drillstring', 'top_drive')] == ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])
    # one MarkerArray per lateral profile (11 in 1 s at 10 Hz), the same shape and stamp
    assert len(got['markers']) == len(laterals) == 11
    radius = CFG.geometry.borehole_diameter / 2.0
    for array, (stamp, x, y, z) in zip(got['markers'], laterals, strict=True):
        (sns, stype, sframe, sstamp, points, _, _), hole = array
        assert (sns, stype, sframe, sstamp) == ('drillstring', 4, 'drillstring', stamp)
        assert points == [list(p) for p in zip(x, y, z, strict=True)]
        hns, htype, hframe, hstamp, _, (centre, dx, dy, dz), q = hole
        assert (hns, htype, hframe, hstamp) == ('borehole', 3, 'drillstring', stamp)
        assert (centre, dx, dy, dz) == pytest.approx((length / 2, 2 * radius, 2 * radius, length))
        np.testing.assert_allclose(rotate(q, np.array([0, 0, 1.0])), [1, 0, 0], atol=1e-12)
    # /tf at each lateral profile: the rotors; with no command the top drive turns at its
    # initial speed, so its angle is that speed times the time, and the bit goes down
    moving = got['moving']
    assert [m[0] for m in moving[0::2]] == [lateral[0] for lateral in laterals]
    assert {(m[1], m[2]) for m in moving} == {
        ('top_drive', 'top_drive_rotor'),
        ('bit', 'bit_rotor'),
    }
    depths = []
    for stamp, parent, _, x, (qx, qw) in moving:
        angle = 2.0 * math.atan2(qx, qw)
        if parent == 'top_drive':
            expected = CFG.operation.top_speed * stamp * 1e-9
            assert math.remainder(angle - expected, 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
            assert x == 0.0
        else:
            depths.append(x)
    assert depths[0] == 0.0 and depths == sorted(depths) and depths[-1] > 0.0


class FakeNode:
    """What Views asks of a node: publishers and a logger (the log lines kept)."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.topics: list[str] = []

    def create_publisher(self, kind, topic, qos):
        self.topics.append(topic)
        return types.SimpleNamespace(publish=lambda msg: None)

    def get_logger(self):
        return types.SimpleNamespace(info=self.lines.append)


def test_without_tf2_msgs_the_node_says_so_once_and_publishes_no_transform(monkeypatch):
    monkeypatch.setitem(sys.modules, 'tf2_msgs.msg', None)  # import raises ImportError
    node = FakeNode()
    view = views.Views(node, None, 10.0)
    assert view.tf is None and node.topics == [views.MARKERS]
    assert len(node.lines) == 1 and 'tf2_msgs is not installed' in node.lines[0]
