"""The ROS 2 node ``drillstring_sim``: the simulator on the ROS graph, paced to wall time.

A thin rclpy shell around :class:`~drillstring_ros.runtime.stepping.SteppingLoop`, which owns the
simulator on its own thread. That thread also takes the command topics itself before each
control period (:mod:`~drillstring_ros.ros.intake`: no executor serves them) and publishes the
samples and, about once a second, the diagnostics, so a busy client costs no executor work and
no other thread takes the GIL for it. The services and parameters run in a single-threaded
executor spinning on a thread of its own; its callbacks only hand small values to the loop and
never wait for the model. The simulator control (:mod:`~drillstring_ros.ros.sim_control`:
simulation_interfaces, ``~/pause``, ``~/reset``, ``~/step``) waits for resets and steps, so
its callbacks have a multi-threaded executor of their own: the other callbacks go on
meanwhile. See docs/node.md.
"""

from __future__ import annotations

import dataclasses
import gc
import itertools
import os
import signal
import sys
import threading
import time
import traceback
from typing import Any, NoReturn

import rclpy
from drillstring_msgs.msg import BlockCommand, TopDriveCommand, WobCommand
from rclpy.callback_groups import CallbackGroup
from rclpy.executors import Executor, MultiThreadedExecutor, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from drillstring_ros.config import ConfigError
from drillstring_ros.dynamics.evolve import run_info, single_thread_blas
from drillstring_ros.dynamics.kernel_cache import compile_if_uncached
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.messages import schemas
from drillstring_ros.messages.sensors import RigTopics
from drillstring_ros.recorders.output import exit_code
from drillstring_ros.recorders.sinks import SinkError, open_sinks, recovery_hint
from drillstring_ros.ros.forecast import ForecastServer
from drillstring_ros.ros.intake import Intake
from drillstring_ros.ros.messages import (
    DEPTH,
    SERVICE_DEPTH,
    MetricsPublisher,
    Publishers,
    reliable,
    stamp,
)
from drillstring_ros.ros.parameters import ParameterTable, StartupError
from drillstring_ros.ros.sim_control import SimControl
from drillstring_ros.ros.views import Views
from drillstring_ros.runtime.diagnostics import DiagnosticsWindow, flatten, summary_text
from drillstring_ros.runtime.options import build_config
from drillstring_ros.runtime.sim_states import SimulationStates
from drillstring_ros.runtime.stepping import SteppingLoop
from drillstring_ros.runtime.transport import udp_only
from drillstring_ros.runtime.usage import EXIT_STARTUP, sim_usage, wants_help
from drillstring_ros.stream import Diagnostics, Header, Sample

NODE_NAME = 'drillstring_sim'
CONTROL_THREADS = 4  # threads of the simulator control's executor
FLUSH_TIMEOUT = 1.0  # s the last messages wait for the subscribers' acknowledgements
# The executor thread gives the GIL back to the stepping thread within this (s; Python: 5 ms).
SWITCH_INTERVAL = 0.0005
DIAGNOSTICS_PERIOD = 1.0  # s of wall time between /diagnostics reports


class Grouped(Executor):
    """An executor of the callbacks of ``groups`` only (``others``: of every other group). A
    node belongs to one executor (``add_node``); a second one serves a group of it beside the
    first (``serve``), so that a waiting callback blocks only its own executor."""

    def __init__(self, groups: tuple[CallbackGroup, ...], others: bool = False, **kw) -> None:
        super().__init__(**kw)
        self._groups = groups
        self._others = others
        self._served: list[Node] = []

    def serve(self, node: Node) -> None:
        """Run the callbacks of ``node`` in the group without becoming its executor."""
        self._served.append(node)

    def get_nodes(self) -> list[Node]:
        return super().get_nodes() + self._served

    def can_execute(self, entity) -> bool:
        mine = (entity.callback_group in self._groups) != self._others
        return mine and super().can_execute(entity)


class GroupExecutor(Grouped, SingleThreadedExecutor):
    """A single-threaded :class:`Grouped` executor."""


class ThreadedGroupExecutor(Grouped, MultiThreadedExecutor):
    """A multi-threaded :class:`Grouped` executor (``num_threads``)."""


class SimNode(Node):
    """The ``drillstring_sim`` node (see the module docstring and docs/node.md)."""

    def __init__(self, stop: threading.Event):
        super().__init__(NODE_NAME)
        self._table = ParameterTable(self)
        values = self._table.values
        config = build_config(values)
        compile_if_uncached(config, self.get_logger().info)  # colcon installs: the first start
        sim = Simulator(config, seed=values['seed'])
        origin = time.time_ns() if values['stamp_origin'] == 'wall' else 0
        self._origin = origin
        self._out = Publishers(self, origin)
        self._out.clock.set(values['publish_clock'])
        self._views = Views(self, stamp(0.0, origin), float(sim.node_positions[-1]))
        self.intake = Intake(self)
        commands = self.intake.subscribe(
            TopDriveCommand, schemas.SPEED_CMD.node_name, self._on_command, reliable(DEPTH)
        )
        wobs = self.intake.subscribe(
            WobCommand, schemas.WOB_CMD.node_name, self._on_wob_command, reliable(DEPTH)
        )
        blocks = self.intake.subscribe(
            BlockCommand, schemas.BLOCK_CMD.node_name, self._on_block_command, reliable(DEPTH)
        )
        metrics = MetricsPublisher(self, origin)
        names = self._out.topic_names() | self._views.topic_names()
        names[schemas.SPEED_CMD.name] = commands.topic_name
        names[schemas.WOB_CMD.name] = wobs.topic_name
        names[schemas.BLOCK_CMD.name] = blocks.topic_name
        names[schemas.METRICS.name] = metrics.publisher.topic_name
        info = dataclasses.replace(
            run_info(sim, values['publish_rate'], values['lateral_rate']),
            topic_names=names,
            node_name=self.get_fully_qualified_name(),
            stamp_origin=origin,
            unpublished=self._views.unpublished,
        )
        self._out.rig_topics = RigTopics.of_run(info)
        try:
            sinks = open_sinks(
                info,
                values['mcap_path'],
                values['rerun'],
                values['rrd_path'],
                values['rerun_addr'],
                values['publish_clock'],
                values['overwrite'],
            )
        except SinkError as exc:
            raise StartupError(str(exc)) from None
        self._loop = SteppingLoop(
            sim, values, self._publish, sinks, self.get_logger(), stop, intake=self._intake
        )
        self._loop.metrics.publish = metrics
        self.forecast = ForecastServer(
            self, self._loop, lambda: self._table.values['publish_rate']
        )
        self._table.on_change = self._on_change
        self._window = DiagnosticsWindow()
        self.control = SimControl(self, SimulationStates(self._loop), reliable(SERVICE_DEPTH))
        self._reporting = threading.Lock()
        self._next_report = time.monotonic() + DIAGNOSTICS_PERIOD
        self._thread = threading.Thread(target=self._loop.run, name='drillstring_sim_step')

    def _publish(self, sample: Sample, lateral: bool) -> None:
        sim = self._loop.sim
        ns = self._out.sample(sample, lateral, sim.node_positions)
        self._views.sample(ns, sample, lateral)
        if lateral:
            radius = sim.config.geometry.borehole_diameter / 2.0
            self._views.lateral(ns, sample, sim.node_positions, radius)

    def _on_change(self, values: dict[str, Any]) -> None:
        if 'publish_clock' in values:
            self._out.clock.set(values['publish_clock'])
        self._loop.update(values)

    def _on_command(self, msg: TopDriveCommand) -> None:
        self._loop.setpoints.speed_command(msg.speed, received(msg.header))
        self._answer(schemas.SPEED_CMD.node_name, msg.header)

    def _on_wob_command(self, msg: WobCommand) -> None:
        self._loop.setpoints.wob_command(msg.wob, received(msg.header))
        self._answer(schemas.WOB_CMD.node_name, msg.header)

    def _answer(self, topic: str, header) -> None:
        """Lock-step: a command on ``topic`` answers the states up to its stamp."""
        if self._loop.lockstep is not None:
            ns = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec - self._origin
            self._loop.lockstep.delivered(topic, ns * 1e-9)

    def _on_block_command(self, msg: BlockCommand) -> None:
        self._loop.setpoints.block_command(msg.velocity, received(msg.header))
        self._answer(schemas.BLOCK_CMD.node_name, msg.header)

    def _intake(self) -> None:
        """The stepping thread before each control period (and while paused): take the commands
        received, publish the diagnostics when due (no other thread holds the GIL for them)."""
        self.intake.poll()
        self.forecast.poll()
        now = time.monotonic()
        if now >= self._next_report:
            self._next_report = now + DIAGNOSTICS_PERIOD
            self._on_diagnostics()

    def _on_diagnostics(self) -> None:
        loop = self._loop
        with self._reporting:
            snap = loop.snapshot(reset_peaks=True)
            statuses = self._window.report(snap, loop.sinks, loop.sink_errors)
            statuses.append(self._out.clock.status())
            if loop.lockstep is not None:
                statuses.append(loop.lockstep.status())
            self._out.report(snap.stats.node_time, statuses)
            loop.record(Diagnostics(snap.stats.node_time, flatten(statuses)))

    def start(self) -> None:
        """Start the stepping thread."""
        v = self._table.values
        self.get_logger().info(
            f'stepping: dt {self._loop.sim.dt:g} s, publish_rate {v["publish_rate"]:g} '
            f'Hz, real_time_factor {v["real_time_factor"]:g}, '
            + (', '.join(f'{o.kind} to {o.where}' for o in self._loop.sinks) or 'not recording')
            + recovery_hint(self._loop.sinks)
        )
        self._thread.start()

    def spin(self, executor: SingleThreadedExecutor) -> None:
        """Run the ROS callbacks until the executor is shut down; a failure stops the node."""
        try:
            executor.spin()
        except Exception as exc:  # a bug: keep the traceback in the log
            self._loop.fail(f'ROS callback: {type(exc).__name__}: {exc}\n{traceback.format_exc()}')

    def finish(self) -> int:
        """Stop the stepping thread, finalize the recordings, print the summary: exit code."""
        self._loop.stop.set()
        self._loop.wake.set()
        if self._thread.is_alive():
            self._thread.join()
        self._on_diagnostics()  # the last report, published and recorded even for short runs
        self.forecast.close()
        self._out.flush(FLUSH_TIMEOUT)
        self._loop.finish()
        loop = self._loop
        print(
            summary_text(
                self.get_fully_qualified_name(), loop.snapshot(), loop.summary, loop.sinks
            ),
            flush=True,
        )
        return exit_code([opened.sink for opened in loop.sinks], loop.exit_code)


def received(header) -> Header:
    """A received message's std_msgs/Header as a value."""
    return Header(header.stamp.sec, header.stamp.nanosec, header.frame_id)


def bad_override(args: list[str]) -> str:
    """Why a ``-p NAME:=VALUE`` of ``args`` cannot be parsed by rcl ('' when all can)."""
    for flag, rule in itertools.pairwise(args):
        if flag in ('-p', '--param'):
            name, sep, value = rule.partition(':=')
            if not (name and sep and value):
                return (
                    f'parameter override {flag} {rule!r}: write {flag} NAME:=VALUE '
                    f'(an empty string: {flag} "NAME:=\'\'")'
                )
    return ''


def run(argv: list[str] | None = None) -> int:
    """Run the node until shut down or ``duration``; returns the process exit code."""
    args = sys.argv if argv is None else argv
    if wants_help(args):
        print(sim_usage(), end='')
        return 0
    problem = bad_override(args)
    if problem:
        print(f'{NODE_NAME}: {problem}', file=sys.stderr)
        return EXIT_STARTUP
    single_thread_blas()
    udp_only(os.environ)  # before rclpy.init: no shared-memory ports (ros/transport.py)
    sys.setswitchinterval(SWITCH_INTERVAL)
    stop = threading.Event()

    def on_signal(signum, frame):
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:  # rclpy's RCLError: arguments rcl cannot parse
        print(f'{NODE_NAME}: {str(exc).split(", at ")[0]}', file=sys.stderr)
        return EXIT_STARTUP
    try:
        try:
            node = SimNode(stop)
        except (StartupError, ConfigError) as exc:
            print(f'{NODE_NAME}: {exc}', file=sys.stderr)
            return EXIT_STARTUP
        resets = ThreadedGroupExecutor((node.control.group,), num_threads=CONTROL_THREADS)
        # the command topics are served by no executor: the stepping thread takes them
        others = GroupExecutor((node.control.group, node.intake.group), others=True)
        others.add_node(node)
        resets.serve(node)
        # The objects of start-up (numba, scipy, the model: ~130 000) are kept out of the
        # collector: a full collection of them stops both threads for 0.15-0.35 s.
        gc.collect()
        gc.freeze()
        spinners = [
            threading.Thread(target=node.spin, args=(e,), name=f'drillstring_sim_{n}', daemon=True)
            for e, n in ((others, 'ros'), (resets, 'control'))
        ]
        node.start()
        for spinner in spinners:
            spinner.start()
        while not stop.wait(1.0):
            pass
        code = node.finish()
        for executor, spinner in zip((others, resets), spinners, strict=True):
            executor.shutdown(timeout_sec=1.0)
            spinner.join(timeout=1.0)
        node.destroy_node()
        return code
    finally:
        rclpy.try_shutdown()


def main(argv: list[str] | None = None) -> NoReturn:
    """Entry point of ``sim`` / ``drillstring-sim``: :func:`run`, then a prompt exit.

    Everything is closed and flushed when :func:`run` returns; the interpreter's own teardown
    (about a second with numba and llvmlite loaded) is skipped so that a SIGINT or SIGTERM
    ends the process well within 2 s.
    """
    code = run(argv)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == '__main__':
    main()
