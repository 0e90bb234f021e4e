"""``~/step`` called from a client process: N control periods while paused, no more."""

from __future__ import annotations

import json

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')

from node_harness import SimProcess, run_script, sim_command  # noqa: E402

# Steps the paused node by 5 then 10 periods, counting bit/state; then waits for a diagnostics
# report issued after the steps, resumes and steps again. Prints one JSON line.
CLIENT = r"""
import json, os, threading, time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from diagnostic_msgs.msg import DiagnosticArray
from drillstring_msgs.msg import BitState
from drillstring_msgs.srv import Step
from std_srvs.srv import SetBool

rclpy.init()
node = rclpy.create_node('stepper')
stamps, reports = [], []
node.create_subscription(
    BitState, 'bit/state', lambda m: stamps.append(m.header.stamp.nanosec), 1000)
node.create_subscription(
    DiagnosticArray, '/diagnostics',
    lambda m: reports.append({kv.key: kv.value for kv in m.status[0].values}), 100)
executor = SingleThreadedExecutor()
executor.add_node(node)
threading.Thread(target=executor.spin, daemon=True).start()
step = node.create_client(Step, 'drillstring_sim/step')
pause = node.create_client(SetBool, 'drillstring_sim/pause')
assert step.wait_for_service(timeout_sec=60) and pause.wait_for_service(timeout_sec=60)
while node.count_publishers('bit/state') == 0 or not reports:
    time.sleep(0.05)

def call(client, request):
    future = client.call_async(request)
    while not future.done():
        time.sleep(0.01)
    return future.result()

answers = [call(step, Step.Request(periods=n)) for n in (5, 10)]
while len(stamps) < 16:
    time.sleep(0.01)
seen = len(reports)
while len(reports) <= seen:  # a report issued after the steps
    time.sleep(0.05)
after = dict(reports[-1])
call(pause, SetBool.Request(data=False))
running = call(step, Step.Request(periods=1))
print(json.dumps({
    'answers': [[a.success, a.message, a.sim_time] for a in answers],
    'stamps': stamps[:16], 'count_at_report': after['control_periods'],
    'sim_time': after['sim_time'], 'paused': after['paused'],
    'running': [running.success, running.message],
}), flush=True)
executor.shutdown(timeout_sec=2)
os._exit(0)  # no teardown under the spinning thread
"""


def test_step_runs_exactly_n_periods_while_paused_and_is_refused_while_running(
    ros_env, installed_package
):
    sim = SimProcess(sim_command(installed_package), ros_env, 'start_paused:=true')
    try:
        client = run_script(CLIENT, ros_env, 180)
    finally:
        sim.kill()
    assert client.returncode == 0, client.stderr + ''.join(sim.stderr)
    seen = json.loads(client.stdout)
    (ok5, text5, t5), (ok10, text10, t10) = seen['answers']
    assert ok5 and text5 == 'stepped to t = 0.050 s' and t5 == pytest.approx(0.05, abs=1e-12)
    assert ok10 and text10 == 'stepped to t = 0.150 s' and t10 == pytest.approx(0.15, abs=1e-12)
    # the initial state and one message per period: 10 ms apart from 0
    assert seen['stamps'] == [10_000_000 * k for k in range(16)]
    assert (seen['count_at_report'], seen['sim_time'], seen['paused']) == (
        '15',
        '0.150000',
        'True',
    )
    assert seen['running'] == [
        False,
        'not paused (playing): a step runs control periods while paused',
    ]
