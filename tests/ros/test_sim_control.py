"""The node driven from a client process with simulation_interfaces only: features, states and
their transitions, steps (one per control period: 100 steps = 1.0 s of /clock at 100 Hz), the
action with feedback and cancel, resets of time and state, bad requests and the quit."""

from __future__ import annotations

import json

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('simulation_interfaces', reason='make setup builds it (interfaces/)')

from node_harness import SimProcess, run_script, sim_command  # noqa: E402

from drillstring_ros.runtime.service_requests import MAX_STEP_PERIODS  # noqa: E402

CLIENT = r"""
import json, os, sys, threading, time
import rclpy
from rclpy.action import ActionClient
from rclpy.executors import MultiThreadedExecutor
from rosgraph_msgs.msg import Clock
from simulation_interfaces.action import SimulateSteps
from simulation_interfaces.msg import Result, SimulationState
from simulation_interfaces.srv import (
    GetSimulationState, GetSimulatorFeatures, ResetSimulation, SetSimulationState,
    StepSimulation)

MAX = int(sys.argv[1])
rclpy.init()
node = rclpy.create_node('sim_client')
clock = []
node.create_subscription(Clock, '/clock', lambda m: clock.append(
    m.clock.sec + 1e-9 * m.clock.nanosec), 1000)
executor = MultiThreadedExecutor(num_threads=2)
executor.add_node(node)
threading.Thread(target=executor.spin, daemon=True).start()
ns = 'drillstring_sim/'
clients = {name: node.create_client(t, ns + name) for name, t in (
    ('get_simulator_features', GetSimulatorFeatures), ('get_simulation_state', GetSimulationState),
    ('set_simulation_state', SetSimulationState), ('step_simulation', StepSimulation),
    ('reset_simulation', ResetSimulation))}
action = ActionClient(node, SimulateSteps, ns + 'simulate_steps')
for c in clients.values():
    assert c.wait_for_service(timeout_sec=60)
assert action.wait_for_server(timeout_sec=60)

def wait(future, what, timeout=120.0):
    end = time.monotonic() + timeout
    while not future.done():
        assert time.monotonic() < end, f'no answer to {what}'
        time.sleep(0.002)
    return future.result()

def call(name, **fields):
    client = clients[name]
    return wait(client.call_async(client.srv_type.Request(**fields)), f'{name} {fields}')

def state():
    return call('get_simulation_state').state.state

def set_state(s):
    r = call('set_simulation_state', state=SimulationState(state=s)).result
    return [r.result, r.error_message]

def step(n):
    r = call('step_simulation', steps=n).result
    return [r.result, r.error_message]

def reset(scope):
    r = call('reset_simulation', scope=scope).result
    return [r.result, r.error_message]

def settled():
    # the /clock of the last period stepped: no message for 0.3 s
    n = -1
    while n != len(clock):
        n = len(clock)
        time.sleep(0.3)
    return clock[-1]

while not clock:
    time.sleep(0.01)
time.sleep(1.0)  # the node's service servers match the clients' response readers too
out = {'features': list(call('get_simulator_features').features.features)}
out['start'] = state()
out['step_playing'] = step(1)
out['pause'] = set_state(SimulationState.STATE_PAUSED)
out['pause_again'] = set_state(SimulationState.STATE_PAUSED)
t0 = settled()
out['step_100'] = step(100)
out['clock_100'] = settled() - t0
out['step_too_many'] = step(MAX + 1)

feedback = []
goal = wait(action.send_goal_async(SimulateSteps.Goal(steps=50), feedback_callback=lambda f:
    feedback.append([f.feedback.completed_steps, f.feedback.remaining_steps])), 'goal 50')
assert goal.accepted
done = wait(goal.get_result_async(), 'result 50')  # rclpy drops the feedback that comes after it
out['action'] = [done.status, done.result.result.result, list(feedback)]
out['clock_150'] = settled() - t0

feedback = []
goal = wait(action.send_goal_async(SimulateSteps.Goal(steps=MAX), feedback_callback=lambda f:
    feedback.append(f.feedback.completed_steps)), 'goal MAX')
end = time.monotonic() + 120
while len(feedback) < 3:
    assert time.monotonic() < end, 'no feedback'
    time.sleep(0.01)
out['state_during_long_step'] = state()
wait(goal.cancel_goal_async(), 'cancel')
done = wait(goal.get_result_async(), 'result MAX')
out['cancelled'] = [done.status, done.result.result.result, done.result.result.error_message,
                    max(feedback) < MAX]
out['state_after_cancel'] = state()

out['reset_spawned'] = reset(ResetSimulation.Request.SCOPE_SPAWNED)[0]
out['reset_unknown'] = reset(8)[0]
out['reset_time'] = reset(ResetSimulation.Request.SCOPE_TIME)
out['clock_after_time_reset'] = settled()
out['step_after_time_reset'] = step(10)
out['clock_after_10'] = settled()
out['reset_state'] = reset(ResetSimulation.Request.SCOPE_STATE)
out['clock_after_state_reset'] = settled()
out['stop'] = set_state(SimulationState.STATE_STOPPED)
out['stopped'] = state()
out['clock_stopped'] = settled()
out['stop_again'] = set_state(SimulationState.STATE_STOPPED)[0]
out['pause_stopped'] = set_state(SimulationState.STATE_PAUSED)[0]
out['step_stopped'] = step(1)[0]
out['no_world'] = set_state(SimulationState.STATE_NO_WORLD)[0]
out['play'] = set_state(SimulationState.STATE_PLAYING)[0]
out['playing'] = state()
n = len(clock)
while len(clock) < n + 10:
    time.sleep(0.01)
out['quit'] = set_state(SimulationState.STATE_QUITTING)[0]
print(json.dumps(out), flush=True)
os._exit(0)
"""


def test_a_simulation_interfaces_client_drives_the_node(ros_env, installed_package):
    sim = SimProcess(sim_command(installed_package), ros_env, 'real_time_factor:=4.0')
    try:
        client = run_script(CLIENT.replace('sys.argv[1]', str(MAX_STEP_PERIODS)), ros_env, 300)
        assert client.returncode == 0, client.stderr + ''.join(sim.stderr)
        code, _, err = sim.finish(timeout=30)
    finally:
        sim.kill()
    assert code == 0, err
    from simulation_interfaces.action import SimulateSteps  # noqa: F401
    from simulation_interfaces.msg import Result, SimulationState, SimulatorFeatures
    from simulation_interfaces.srv import SetSimulationState

    ok, failed = Result.RESULT_OK, Result.RESULT_OPERATION_FAILED
    seen = json.loads(client.stdout)
    assert sorted(seen['features']) == sorted(
        getattr(SimulatorFeatures, name)
        for name in (
            'SIMULATION_RESET',
            'SIMULATION_RESET_TIME',
            'SIMULATION_RESET_STATE',
            'SIMULATION_STATE_GETTING',
            'SIMULATION_STATE_SETTING',
            'SIMULATION_STATE_PAUSE',
            'STEP_SIMULATION_SINGLE',
            'STEP_SIMULATION_MULTIPLE',
            'STEP_SIMULATION_ACTION',
        )
    )
    assert seen['start'] == SimulationState.STATE_PLAYING
    assert seen['step_playing'][0] == failed and 'paused' in seen['step_playing'][1]
    assert seen['pause'][0] == ok
    assert seen['pause_again'][0] == SetSimulationState.Response.ALREADY_IN_TARGET_STATE
    assert seen['step_100'] == [ok, seen['step_100'][1]]
    assert seen['clock_100'] == pytest.approx(1.0, abs=1e-9)
    assert seen['step_too_many'][0] == failed
    assert f'at most {MAX_STEP_PERIODS}' in seen['step_too_many'][1]
    status, code_, feedback = seen['action']
    assert status == 4 and code_ == ok  # action_msgs/GoalStatus.STATUS_SUCCEEDED
    assert feedback and all(c + r == 50 and 0 < c <= 50 for c, r in feedback)
    assert [c for c, _ in feedback] == sorted({c for c, _ in feedback})  # each step once
    assert seen['clock_150'] == pytest.approx(1.5, abs=1e-9)
    assert seen['state_during_long_step'] == SimulationState.STATE_PAUSED
    status, code_, message, short = seen['cancelled']
    assert status == 5 and code_ == failed and 'cancelled' in message and short  # CANCELED
    assert seen['state_after_cancel'] == SimulationState.STATE_PAUSED
    unsupported = Result.RESULT_FEATURE_UNSUPPORTED
    assert seen['reset_spawned'] == unsupported and seen['reset_unknown'] == unsupported
    assert seen['reset_time'][0] == ok
    assert seen['clock_after_time_reset'] == 0.0
    assert seen['clock_after_10'] == pytest.approx(0.1, abs=1e-9)
    assert seen['reset_state'][0] == ok
    assert seen['clock_after_state_reset'] == pytest.approx(0.11, abs=1e-9)  # time goes on
    assert seen['stop'][0] == ok and seen['stopped'] == SimulationState.STATE_STOPPED
    assert seen['clock_stopped'] == 0.0
    assert seen['stop_again'] == SetSimulationState.Response.ALREADY_IN_TARGET_STATE
    assert seen['pause_stopped'] == SetSimulationState.Response.INCORRECT_TRANSITION
    assert seen['step_stopped'] == failed
    assert seen['no_world'] == unsupported
    assert seen['play'] == ok and seen['playing'] == SimulationState.STATE_PLAYING
    assert seen['quit'] == ok
