"""The node's simulator control: ROS 2 ``simulation_interfaces`` and the short aliases.

One small handler per interface over :class:`~drillstring_ros.runtime.sim_states.
SimulationStates` (the stepping loop's own pause, step and reset): ``~/get_simulator_features``,
``~/get_simulation_state``, ``~/set_simulation_state``, ``~/step_simulation``,
``~/reset_simulation`` and the action ``~/simulate_steps`` (feedback after each control period,
cancellable), and the aliases ``~/pause`` (SetBool: PAUSED / PLAYING), ``~/reset`` (Trigger:
reset of the state, time goes on) and ``~/step`` (drillstring_msgs/Step). One step is one
control period (1/publish_rate s of simulated time). The callbacks share one reentrant group,
served by a multi-threaded executor of its own, so a long step or reset never keeps a pause,
a cancel or another call waiting.
"""

from __future__ import annotations

from drillstring_msgs.srv import Step
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import QoSProfile
from simulation_interfaces.action import SimulateSteps
from simulation_interfaces.msg import Result, SimulationState, SimulatorFeatures
from simulation_interfaces.srv import (
    GetSimulationState,
    GetSimulatorFeatures,
    ResetSimulation,
    SetSimulationState,
    StepSimulation,
)
from std_srvs.srv import SetBool, Trigger

from drillstring_ros.runtime import sim_states as states
from drillstring_ros.runtime.service_requests import MAX_STEP_PERIODS, ResetRequest, StepRequest
from drillstring_ros.runtime.sim_states import Outcome, SimulationStates

RESET_TIMEOUT = 120.0  # s a reset waits for the stepping thread (a new configuration: seconds)
FEEDBACK_POLL = 0.005  # s of wall time between looks at a running action's progress
FEATURES = (
    SimulatorFeatures.SIMULATION_RESET,
    SimulatorFeatures.SIMULATION_RESET_TIME,
    SimulatorFeatures.SIMULATION_RESET_STATE,
    SimulatorFeatures.SIMULATION_STATE_GETTING,
    SimulatorFeatures.SIMULATION_STATE_SETTING,
    SimulatorFeatures.SIMULATION_STATE_PAUSE,
    SimulatorFeatures.STEP_SIMULATION_SINGLE,
    SimulatorFeatures.STEP_SIMULATION_MULTIPLE,
    SimulatorFeatures.STEP_SIMULATION_ACTION,
)
TO_MSG = {
    states.PLAYING: SimulationState.STATE_PLAYING,
    states.PAUSED: SimulationState.STATE_PAUSED,
    states.STOPPED: SimulationState.STATE_STOPPED,
    states.QUITTING: SimulationState.STATE_QUITTING,
}
FROM_MSG = {code: name for name, code in TO_MSG.items()}
SET_RESULTS = {
    Outcome.OK: Result.RESULT_OK,
    Outcome.ALREADY: SetSimulationState.Response.ALREADY_IN_TARGET_STATE,
    Outcome.INCORRECT_TRANSITION: SetSimulationState.Response.INCORRECT_TRANSITION,
    Outcome.FAILED: SetSimulationState.Response.STATE_TRANSITION_ERROR,
}
SCOPE_TIME, SCOPE_STATE = ResetSimulation.Request.SCOPE_TIME, ResetSimulation.Request.SCOPE_STATE
WHOLE_SCOPES = (ResetSimulation.Request.SCOPE_DEFAULT, ResetSimulation.Request.SCOPE_ALL)


def result(ok: bool, message: str, failed: int = Result.RESULT_OPERATION_FAILED) -> Result:
    """A simulation_interfaces/Result: RESULT_OK, else ``failed`` with ``message``."""
    return Result(result=Result.RESULT_OK if ok else failed, error_message=message)


def reset_parts(scope: int) -> tuple[bool, bool] | None:
    """(state, time) a ResetSimulation scope resets; None for a scope not supported
    (SCOPE_SPAWNED: the node spawns nothing; unknown bits)."""
    if scope in WHOLE_SCOPES:
        return True, True
    if scope & ~(SCOPE_TIME | SCOPE_STATE):
        return None
    return bool(scope & SCOPE_STATE), bool(scope & SCOPE_TIME)


def wait_reset(request: ResetRequest) -> None:
    """Wait for the stepping thread to apply a reset (bounded: ``RESET_TIMEOUT``)."""
    if not request.done.wait(RESET_TIMEOUT):
        request.message = f'the reset did not complete within {RESET_TIMEOUT} s'


class SimControl:
    """The control services and action of ``node`` over ``sim_states``."""

    def __init__(self, node: Node, sim_states: SimulationStates, qos: QoSProfile) -> None:
        self.states = sim_states
        self.loop = sim_states.loop
        self.group = ReentrantCallbackGroup()
        services = (
            (GetSimulatorFeatures, '~/get_simulator_features', self._on_features),
            (GetSimulationState, '~/get_simulation_state', self._on_get_state),
            (SetSimulationState, '~/set_simulation_state', self._on_set_state),
            (StepSimulation, '~/step_simulation', self._on_step_simulation),
            (ResetSimulation, '~/reset_simulation', self._on_reset_simulation),
            (SetBool, '~/pause', self._on_pause),
            (Trigger, '~/reset', self._on_reset),
            (Step, '~/step', self._on_step),
        )
        for srv_type, name, callback in services:
            node.create_service(
                srv_type, name, callback, qos_profile=qos, callback_group=self.group
            )
        self.action = ActionServer(
            node,
            SimulateSteps,
            '~/simulate_steps',
            execute_callback=self._execute_steps,
            goal_callback=lambda goal: GoalResponse.ACCEPT,
            cancel_callback=lambda goal: CancelResponse.ACCEPT,
            callback_group=self.group,
        )
        self._log = node.get_logger()

    def _on_features(self, request, response):
        response.features.features = list(FEATURES)
        response.features.custom_info = (
            'drillstring_sim: one step = one control period (1/publish_rate s of simulated '
            f'time), at most {MAX_STEP_PERIODS} steps per request; STOPPED = paused at time 0 '
            'after a reset; the reset of the state draws the germ as parameter reset_germ says'
        )
        return response

    def _on_get_state(self, request, response):
        response.state.state = TO_MSG[self.states.state()]
        response.result = result(True, '')
        return response

    def _on_set_state(self, request, response):
        target = FROM_MSG.get(request.state.state)
        if target is None:
            response.result = result(
                False,
                f'state {request.state.state} is not supported: PLAYING (1), PAUSED (2), '
                'STOPPED (0) and QUITTING (3) are',
                Result.RESULT_FEATURE_UNSUPPORTED,
            )
            return response
        answer = self.states.set_state(target, wait_reset)
        response.result = Result(result=SET_RESULTS[answer.outcome], error_message=answer.message)
        self._log.info(f'set_simulation_state {target}: {answer.message}')
        return response

    def _step(self, steps: int) -> StepRequest:
        """A step of ``steps`` periods, answered (done) when it ended."""
        request = self.states.step(steps)
        request.done.wait()  # set by the stepping thread, a cancel, a reset or the end
        return request

    def _on_step_simulation(self, request, response):
        pending = self._step(int(request.steps))
        response.result = result(pending.ok, pending.message)
        return response

    def _on_reset_simulation(self, request, response):
        parts = reset_parts(request.scope)
        if parts is None:
            response.result = result(
                False,
                f'scope {request.scope} is not supported: SCOPE_TIME (1), SCOPE_STATE (2), '
                'their sum, SCOPE_ALL (255) or SCOPE_DEFAULT (0)',
                Result.RESULT_FEATURE_UNSUPPORTED,
            )
            return response
        pending = self.states.reset(*parts)
        wait_reset(pending)
        response.result = result(pending.ok, pending.message)
        return response

    def _execute_steps(self, goal_handle):
        steps = int(goal_handle.request.steps)
        pending = self.states.step(steps)
        done = 0
        while not pending.done.wait(FEEDBACK_POLL):
            if goal_handle.is_cancel_requested:
                self.loop.cancel_step(pending)
                break
            completed = steps - pending.periods
            if completed != done:
                done = completed
                goal_handle.publish_feedback(
                    SimulateSteps.Feedback(completed_steps=done, remaining_steps=steps - done)
                )
        pending.done.wait()
        answer = SimulateSteps.Result(result=result(pending.ok, pending.message))
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif pending.ok:
            goal_handle.publish_feedback(
                SimulateSteps.Feedback(completed_steps=steps, remaining_steps=0)
            )
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return answer

    def _on_pause(self, request, response):
        answer = self.states.set_state(
            states.PAUSED if request.data else states.PLAYING, wait_reset
        )
        response.success = answer.outcome in (Outcome.OK, Outcome.ALREADY)
        response.message = answer.message
        self._log.info(response.message)
        return response

    def _on_reset(self, request, response):
        pending = self.states.reset(state=True, time=False)
        wait_reset(pending)
        response.success, response.message = pending.ok, pending.message
        return response

    def _on_step(self, request, response):
        pending = self._step(int(request.periods))
        response.success, response.message = pending.ok, pending.message
        response.sim_time = self.loop.snapshot().stats.node_time
        return response
