"""``~/forecast`` called from a client process: the node's own future at delta 0, a refusal
naming the field, a cancel, two goals queued, the results on drillstring/forecast."""

from __future__ import annotations

import json
import signal

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')

from node_harness import SimProcess, run_script, sim_command  # noqa: E402

# Steps the paused node to 0.5 s, forecasts 0.3 s (delta 0, one realization), then steps the
# node 0.3 s and records its bit speeds; a bad goal, a cancelled goal and two goals sent
# together follow. Prints one JSON line.
CLIENT = r"""
import json, os, threading, time
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from action_msgs.msg import GoalStatus
from drillstring_msgs.action import Forecast
from drillstring_msgs.msg import BitState
from drillstring_msgs.srv import Step

rclpy.init()
node = rclpy.create_node('forecaster')
speeds, published = {}, []
node.create_subscription(
    BitState, 'bit/state',
    lambda m: speeds.__setitem__(round(m.header.stamp.nanosec / 1e7), m.speed), 1000)
node.create_subscription(
    Forecast.Result, 'drillstring/forecast', lambda m: published.append(m.start_time), 10)
executor = SingleThreadedExecutor()
executor.add_node(node)
threading.Thread(target=executor.spin, daemon=True).start()
step = node.create_client(Step, 'drillstring_sim/step')
client = ActionClient(node, Forecast, 'drillstring_sim/forecast')
assert step.wait_for_service(timeout_sec=60) and client.wait_for_server(timeout_sec=60)

def wait(future):
    while not future.done():
        time.sleep(0.01)
    return future.result()

def send(goal, on_feedback=lambda f: None):
    handle = wait(client.send_goal_async(goal, feedback_callback=on_feedback))
    assert handle.accepted
    return handle

def goal(horizon, n, delta=0.0):
    return Forecast.Goal(horizon=horizon, realizations=n, delta=delta, seed=3)

assert wait(step.call_async(Step.Request(periods=50))).success
own = wait(send(goal(0.3, 1)).get_result_async())
assert wait(step.call_async(Step.Request(periods=30))).success
while len(speeds) < 81:
    time.sleep(0.01)
bad = wait(send(goal(-1.0, 1)).get_result_async())
progress = []
handle = send(goal(60.0, 4, 0.1), lambda f: progress.append(f.feedback.realizations_total))
while not progress:
    time.sleep(0.01)
wait(handle.cancel_goal_async())
cancelled = wait(handle.get_result_async())
first, second = send(goal(0.2, 2, 0.1)), send(goal(0.1, 2, 0.1))
results = [wait(h.get_result_async()) for h in (first, second)]
while len(published) < 3:
    time.sleep(0.01)
band = own.result.bands[0]
print(json.dumps({
    'own': [own.status, own.result.success, own.result.start_time, list(band.times),
            list(band.quantiles), list(band.bit_speed), band.wall_time],
    'node': [speeds[k] for k in (50, 60, 70, 80)],
    'bad': [bad.status, bad.result.success, bad.result.message],
    'cancelled': [cancelled.status, cancelled.result.message, progress[0]],
    'queued': [[r.status, r.result.success, len(r.result.bands[0].times)] for r in results],
    'published': published,
    'succeeded': GoalStatus.STATUS_SUCCEEDED, 'aborted': GoalStatus.STATUS_ABORTED,
    'canceled': GoalStatus.STATUS_CANCELED,
}), flush=True)
executor.shutdown(timeout_sec=2)
os._exit(0)  # no teardown under the spinning thread
"""


def test_forecast_action_from_a_client(ros_env, installed_package, tmp_path):
    path = tmp_path / 'run.mcap'
    command = sim_command(installed_package)
    sim = SimProcess(command, ros_env, 'start_paused:=true', f'mcap_path:={path}')
    try:
        client = run_script(CLIENT, ros_env, 300)
        sim.proc.send_signal(signal.SIGINT)
        code, _, err = sim.finish(timeout=60.0)
    finally:
        sim.kill()
    assert client.returncode == 0, client.stderr + ''.join(sim.stderr)
    assert code == 0, err
    seen = json.loads(client.stdout)
    status, ok, start, times, quantiles, bit_speed, wall = seen['own']
    assert status == seen['succeeded'] and ok and start == pytest.approx(0.5, abs=1e-12)
    assert times == pytest.approx([0.0, 0.1, 0.2, 0.3], abs=1e-12)
    assert quantiles == [0.05, 0.5, 0.95] and wall > 0.0
    # delta 0, one realization: every quantile is the node's own future, to the bit
    assert bit_speed == seen['node'] * 3
    status, ok, message = seen['bad']
    assert status == seen['aborted'] and not ok
    assert message.startswith('refused: horizon must be in (0, 600] s')
    assert seen['cancelled'] == [seen['canceled'], 'cancelled', 4]
    assert seen['queued'] == [[seen['succeeded'], True, 3], [seen['succeeded'], True, 2]]
    assert seen['published'] == pytest.approx([0.5, 0.8, 0.8], abs=1e-12)
    # recorded as published, read back by mcap's own reader and decoder
    with path.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        recorded = [
            (m.log_time, d.start_time, list(d.bands[0].bit_speed))
            for _, _, m, d in reader.iter_decoded_messages(topics=['/drillstring/forecast'])
        ]
    assert [start for _, start, _ in recorded] == seen['published']
    assert [log for log, _, _ in recorded] == [500_000_000, 800_000_000, 800_000_000]
    assert recorded[0][2] == bit_speed
