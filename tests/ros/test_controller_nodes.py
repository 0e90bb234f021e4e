"""The driller and softtorque nodes as separate processes against a fake simulator in the test.

The fake simulator publishes ``top_drive/state`` one stamp at a time and waits for the
controller's answer to that stamp before the next one (lockstep on messages), so the expected
commands are exact whatever the load of the machine. Wall-clock timeouts only bound a failure.
"""

from __future__ import annotations

import math
import os
import threading
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip('rclpy')

from drillstring_msgs.msg import TopDriveCommand, TopDriveState, WobCommand  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.parameter_client import AsyncParameterClient  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402

from drillstring_ros.config import load_config  # noqa: E402
from drillstring_ros.controllers.softtorque import SoftTorque, default_corner  # noqa: E402
from drillstring_ros.model.torsion import impedance  # noqa: E402
from drillstring_ros.ros.controller import command_qos, seconds  # noqa: E402

VENV_BIN = Path(os.environ.get('DRILLSTRING_VENV', Path(__file__).parents[2] / '.venv')) / 'bin'
ANSWER_TIMEOUT = 60.0  # s of wall time before a missing answer fails the test
RESEND = 1.0  # s of wall time before the same state is sent again (lost before discovery)


def state_stamp(t: float):
    msg = TopDriveState()
    sec, nanosec = divmod(round(t * 1e9), 1_000_000_000)
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(sec), int(nanosec)
    return msg


class FakeSim:
    """Publishes top-drive states; keeps the commands it receives, keyed by their stamp."""

    def __init__(self, env: dict[str, str]) -> None:
        self.context = Context()
        rclpy.init(
            context=self.context,
            domain_id=int(env['ROS_DOMAIN_ID']),
            signal_handler_options=SignalHandlerOptions.NO,
        )
        self.node = rclpy.create_node('fake_sim', context=self.context)
        self.lock = threading.Lock()
        self.speed: dict[float, float] = {}
        self.wob: dict[float, float] = {}
        self.frames: set[str] = set()
        self.pub = self.node.create_publisher(TopDriveState, 'top_drive/state', command_qos())
        self.node.create_subscription(
            TopDriveCommand, 'top_drive/speed_cmd', self._keep(self.speed, 'speed'), command_qos()
        )
        self.node.create_subscription(
            WobCommand, 'drawworks/wob_cmd', self._keep(self.wob, 'wob'), command_qos()
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _keep(self, into: dict, field: str):
        def callback(msg) -> None:
            with self.lock:
                into[round(seconds(msg.header.stamp), 9)] = getattr(msg, field)
                self.frames.add(msg.header.frame_id)

        return callback

    def step(self, t: float, torque: float = 0.0, speed: float = 5.0, wob: bool = False):
        """Publish the state at ``t`` (s) and wait for the answer(s) stamped ``t``."""
        msg = state_stamp(t)
        msg.torque, msg.speed = torque, speed
        key = round(t, 9)
        end = time.monotonic() + ANSWER_TIMEOUT
        while time.monotonic() < end:
            self.pub.publish(msg)
            resend = time.monotonic() + RESEND
            while time.monotonic() < resend:
                with self.lock:
                    if key in self.speed and (not wob or key in self.wob):
                        return self.speed[key], self.wob.get(key)
                time.sleep(0.001)
        raise AssertionError(f'no command answered the state at t = {t} s')

    def set_params(self, node: str, **values) -> None:
        client = AsyncParameterClient(self.node, node)
        assert client.wait_for_services(timeout_sec=ANSWER_TIMEOUT)
        future = client.set_parameters([Parameter(k, value=v) for k, v in values.items()])
        end = time.monotonic() + ANSWER_TIMEOUT
        while not future.done() and time.monotonic() < end:
            time.sleep(0.01)
        assert future.done(), f'{node} did not answer the parameter change'
        assert all(r.successful for r in future.result().results), future.result()

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def fake_sim(ros_env):
    sim = FakeSim(ros_env)
    yield sim
    sim.close()


SCHEDULE = """\
steps:
  - {time: 0.0, top_speed: 5.0, wob: 100.0e+3}
  - {time: 1.0, wob: 150.0e+3, ramp: 2.0}
  - {time: 2.5, top_speed: 7.0}
"""


def expected_schedule(t: float) -> tuple[float, float]:
    """The schedule above by hand: a speed step at 2.5 s, a WOB ramp over 1..3 s."""
    speed = 5.0 if t < 2.5 else 7.0
    wob = 100.0e3 + 50.0e3 * min(max(t - 1.0, 0.0), 2.0) / 2.0
    return speed, wob


def test_driller_publishes_the_schedule_at_the_state_stamps(start_process, fake_sim, tmp_path):
    path = tmp_path / 'schedule.yaml'
    path.write_text(SCHEDULE)
    proc = start_process(
        [str(VENV_BIN / 'drillstring-driller'), '--ros-args', '-p', f'schedule:={path}'],
        name='driller',
    )
    assert proc.wait_for('(3 steps)', timeout=60.0), proc.output()
    for k in range(17):  # 0 .. 4 s in 0.25 s
        t = 0.25 * k
        speed, wob = fake_sim.step(t, wob=True)
        assert (speed, wob) == pytest.approx(expected_schedule(t), rel=1e-12), t
    assert fake_sim.frames == {'top_drive', 'drawworks'}
    assert proc.stop() == 0, proc.output()


def test_driller_refuses_a_bad_schedule(start_process, tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('steps:\n  - {time: 1.0, wob: -5.0}\n')
    proc = start_process(
        [str(VENV_BIN / 'drillstring-driller'), '--ros-args', '-p', f'schedule:={path}'],
        name='driller',
    )
    assert proc.wait(timeout=60.0) == 2
    assert 'steps[0].wob: must be finite and >= 0' in proc.output()


def test_softtorque_applies_the_law_and_passes_the_nominal_when_disabled(start_process, fake_sim):
    cfg = load_config()
    nominal = cfg.operation.top_speed
    proc = start_process([str(VENV_BIN / 'drillstring-softtorque')], name='softtorque')
    assert proc.wait_for('enabled', timeout=60.0), proc.output()
    law = SoftTorque.from_config(cfg)
    w = 2 * math.pi * 0.23
    dt = 0.01

    def torque(t: float) -> float:
        return 6.0e3 + 3.0e3 * math.sin(w * t)

    k = 0
    for _ in range(150):
        t = k * dt
        speed, _ = fake_sim.step(t, torque(t))
        assert speed == pytest.approx(law.command(nominal, torque(t), dt), abs=1e-12), t
        k += 1
    assert abs(speed - nominal) > 1e-3  # the law moved the setpoint
    assert fake_sim.frames == {'top_drive'}

    fake_sim.set_params('softtorque', enabled=False, nominal=4.0)
    for _ in range(20):
        t = k * dt
        speed, _ = fake_sim.step(t, torque(t))
        assert speed == 4.0, t
        k += 1

    fake_sim.set_params('softtorque', enabled=True)
    fresh = SoftTorque.from_config(cfg)
    for i in range(50):
        t = k * dt
        speed, _ = fake_sim.step(t, torque(t))
        assert speed == pytest.approx(fresh.command(4.0, torque(t), dt), abs=1e-12), t
        if i == 0:
            assert speed == 4.0  # the filter restarts from zero
        k += 1
    assert proc.stop() == 0, proc.output()


def stamp_seconds(t: float) -> float:
    """``t`` as the node reads it back from a message stamp (whole nanoseconds)."""
    return seconds(state_stamp(t).header.stamp)


def pi_config(tmp_path: Path) -> tuple[Path, object]:
    """A configuration file with the PI top drive, and the configuration it gives."""
    path = tmp_path / 'pi.yaml'
    path.write_text('top_drive: {model: pi}\n')
    return path, load_config(path)


def test_softtorque_with_the_pi_drive_acts_on_the_motor_torque_less_the_inertia_torque(
    start_process, fake_sim, tmp_path
):
    # The PI drive's state reports the motor torque; the law must get T - J dw/dt, dw/dt the
    # speed's difference between successive states, computed here by hand.
    path, cfg = pi_config(tmp_path)
    inertia = cfg.top_drive.inertia
    nominal = cfg.operation.top_speed
    proc = start_process(
        [str(VENV_BIN / 'drillstring-softtorque'), '--ros-args', '-p', f'config:={path}'],
        name='softtorque',
    )
    assert proc.wait_for('enabled', timeout=60.0), proc.output()
    assert f'pi drive (inertia torque of {inertia:g} kg m^2 removed)' in proc.output()
    law = SoftTorque(impedance(cfg), default_corner(cfg), cfg.operation.max_top_speed)
    w = 2 * math.pi * 0.23
    dt = 0.01

    def state(t: float) -> tuple[float, float]:
        return 6.0e3 + 3.0e3 * math.sin(w * t), nominal + 0.3 * math.cos(w * t)

    last = None
    removed = []
    for k in range(150):
        t = k * dt
        torque, speed = state(t)
        got, _ = fake_sim.step(t, torque, speed)
        string = torque
        if last is not None:
            step = stamp_seconds(t) - stamp_seconds(last[0])
            string = torque - inertia * (speed - last[1]) / step
        removed.append(torque - string)
        assert got == pytest.approx(law.command(nominal, string, dt), abs=1e-9), t
        last = (t, speed)
    assert max(abs(r) for r in removed) > 0.1 * 3.0e3  # J dw/dt is not small against T
    assert proc.stop() == 0, proc.output()


@pytest.mark.parametrize('drive', ['kinematic', 'pi'])
def test_softtorque_closes_the_loop_with_the_real_simulator(start_process, tmp_path, drive):
    # The simulator and the controller as two processes on one configuration file; the
    # simulator records the states it publishes and the commands it receives. Their timing
    # depends on the machine's load, so this checks each command against the law predicted
    # one period ahead from the recorded states and the previous command (whatever state the
    # controller saw first; where it answered the two states before, so it saw them: a state
    # it missed changes its speed difference). How well the loop then mitigates stick-slip
    # depends on its delay, so on the load (docs/controls.md): not asserted here.
    from drillstring_ros.recorders.mcap.source import McapSource
    from drillstring_ros.stream import Command, Published

    path = tmp_path / 'drive.yaml'
    path.write_text(f'top_drive: {{model: {drive}}}\n')
    cfg = load_config(path)
    nominal = cfg.operation.top_speed
    inertia = cfg.top_drive.inertia if drive == 'pi' else 0.0
    controller = start_process(
        [str(VENV_BIN / 'drillstring-softtorque'), '--ros-args', '-p', f'config:={path}'],
        name='softtorque',
    )
    assert controller.wait_for('enabled', timeout=60.0), controller.output()
    mcap = tmp_path / 'loop.mcap'
    sim = start_process(
        [
            str(VENV_BIN / 'drillstring-sim'),
            '--ros-args',
            '-p',
            f'config_file:={path}',
            '-p',
            'duration:=5.0',
            '-p',
            'real_time_factor:=1.0',
            '-p',
            f'mcap_path:={mcap}',
        ],
        name='sim',
    )
    assert sim.wait(timeout=240.0) == 0, sim.output()
    assert controller.stop() == 0, controller.output()
    events = list(McapSource(mcap).events())
    commands = [e for e in events if isinstance(e, Command)]
    assert len(commands) > 100, sim.output()
    assert all(c.accepted for c in commands)
    assert max(abs(c.speed - nominal) for c in commands) > 0.1  # the law acts on the torque
    states = {
        round(stamp_seconds(e.sample.time), 9): e.sample
        for e in events
        if isinstance(e, Published)
    }
    times = sorted(states)
    index = {t: i for i, t in enumerate(times)}
    answered = {round(c.header.sec + 1e-9 * c.header.nanosec, 9): c.speed for c in commands}
    law = SoftTorque.from_config(cfg)
    checked, raw_gap = 0, 0.0
    for t, cmd in answered.items():
        i = index[t]
        # the controller answered (so saw) the states at i - 2 and i - 1, and did not clip
        prev_cmd = answered.get(times[i - 1]) if i >= 2 else None
        seen = prev_cmd is not None and times[i - 2] in answered
        if not (seen and 0.0 < prev_cmd < law.max_speed and 0.0 < cmd < law.max_speed):
            continue
        s0, s1, s2 = (states[times[j]] for j in (i - 2, i - 1, i))
        dt1, dt2 = times[i - 1] - times[i - 2], times[i] - times[i - 1]
        ts1 = s1.top_torque - inertia * (s1.top_speed - s0.top_speed) / dt1
        ts2 = s2.top_torque - inertia * (s2.top_speed - s1.top_speed) / dt2
        high = (nominal - prev_cmd) * law.impedance
        predicted = nominal - math.exp(-law.corner * dt2) * (high + ts2 - ts1) / law.impedance
        assert cmd == pytest.approx(predicted, abs=1e-9), t
        raw = (
            nominal
            - math.exp(-law.corner * dt2) * (high + s2.top_torque - s1.top_torque) / law.impedance
        )
        raw_gap = max(raw_gap, abs(raw - predicted))
        checked += 1
    assert checked > 100
    if drive == 'pi':
        assert raw_gap > 1e-3  # the inertia torque changes the commands
