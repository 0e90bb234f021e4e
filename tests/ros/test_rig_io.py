"""The rig's I/O through real processes.

- The node's MCAP (read by mcap's own reader): an MWD report of every period, each logged
  exactly its delay after the end of its window (the header stamp); rig/surface's hook load is
  the true one plus noise of the configured standard deviation; drawworks/state carries the
  hook load of top_drive/state.
- The ``autodriller`` process in lockstep with a closed-form plant in this test (the plant of
  tests/controllers/test_autodriller_law.py answered one stamp at a time): from 0.5 m off
  bottom its commands are those of the law run here, bit for bit, it tags within a minute and
  holds 100 kN within 5 %.
"""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from drillstring_msgs.msg import BlockCommand, SurfaceMeasurements  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from node_harness import peer_node  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from drillstring_ros.config import load_config  # noqa: E402
from drillstring_ros.controllers.autodriller import AutoDriller, tuned_settings  # noqa: E402
from drillstring_ros.ros.controller import command_qos, seconds  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'controllers'))
from test_autodriller_law import Plant  # noqa: E402

VENV_BIN = Path(os.environ.get('DRILLSTRING_VENV', Path(__file__).parents[2] / '.venv')) / 'bin'
ANSWER_TIMEOUT = 60.0  # s of wall time before a missing answer fails the test
RESEND = 1.0  # s of wall time before the same measurement is sent again (before discovery)
PERIOD, DELAY, NOISE = 0.5, 0.3, 1.0e3  # MWD period and delay (s), hook-load noise (N)
DURATION = 3.0  # s simulated


def read_mcap(path: Path) -> dict[str, list[tuple[int, object]]]:
    """(log time ns, decoded message) of every message, per topic."""
    out: dict[str, list[tuple[int, object]]] = {}
    with path.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, ros in reader.iter_decoded_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append((message.log_time, ros))
    return out


def ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def test_the_node_records_mwd_late_by_its_delay_and_noisy_surface_sensors(start_process, tmp_path):
    config = tmp_path / 'rig.yaml'
    config.write_text(
        f'sensors: {{noise: {{hook_load: {NOISE}}}, mwd: {{period: {PERIOD}, delay: {DELAY}}}}}\n'
    )
    mcap = tmp_path / 'rig.mcap'
    argv = [str(VENV_BIN / 'drillstring-sim'), '--ros-args']
    for param in (f'config_file:={config}', f'duration:={DURATION}', 'real_time_factor:=0.0'):
        argv += ['-p', param]
    sim = start_process([*argv, '-p', f'mcap_path:={mcap}'], name='sim')
    assert sim.wait(timeout=240.0) == 0, sim.output()
    topics = read_mcap(mcap)
    reports = topics['/rig/mwd']
    ends = [ns(msg.header.stamp) for _, msg in reports]
    assert len(reports) == math.floor((DURATION - DELAY) / PERIOD)
    assert ends == [round(PERIOD * 1e9) * k for k in range(1, len(reports) + 1)]
    assert [t - end for (t, _), end in zip(reports, ends, strict=True)] == [
        round(DELAY * 1e9)
    ] * len(reports)
    bits = {t: msg for t, msg in topics['/bit/state']}
    for (_, msg), end in zip(reports, ends, strict=True):
        window = [m for s, m in bits.items() if end - PERIOD * 1e9 <= s < end]
        speeds = [m.speed for m in window]
        assert len(window) == round(PERIOD * 100.0)
        assert msg.window == PERIOD
        assert msg.bit_speed_mean == pytest.approx(np.mean(speeds), rel=1e-12)
        assert (msg.bit_speed_min, msg.bit_speed_max) == (min(speeds), max(speeds))
        assert msg.wob == pytest.approx(np.mean([m.wob for m in window]), rel=1e-12)
    top = {t: msg.hook_load for t, msg in topics['/top_drive/state']}
    drawworks = {t: msg.hook_load for t, msg in topics['/drawworks/state']}
    assert drawworks == top
    errors = np.array([msg.hook_load - top[t] for t, msg in topics['/rig/surface']])
    assert len(errors) == len(top) > 250
    # mean within 4 standard errors, standard deviation within 20 % (4 of its standard errors)
    assert abs(errors.mean()) < 4.0 * NOISE / math.sqrt(len(errors))
    assert errors.std() == pytest.approx(NOISE, rel=0.2)


class LockstepPlant:
    """Publishes rig/surface of the closed-form plant one stamp at a time and waits for the
    autodriller's block command answering it."""

    def __init__(self, env: dict[str, str], plant: Plant) -> None:
        self.plant = plant
        self.context, self.node = peer_node(env, 'lockstep_rig')
        self.lock = threading.Lock()
        self.answers: dict[int, float] = {}
        self.pub = self.node.create_publisher(SurfaceMeasurements, 'rig/surface', command_qos())
        self.node.create_subscription(
            BlockCommand, 'drawworks/block_cmd', self._on_command, command_qos()
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def _on_command(self, msg: BlockCommand) -> None:
        with self.lock:
            self.answers[ns(msg.header.stamp)] = msg.velocity

    def step(self, t: float) -> tuple[float, float, float, float]:
        """Measure at ``t`` (s), publish, wait for the answer: (velocity, the stamp as the node
        reads it (s), hook load, torque)."""
        hook, torque = self.plant.measure()
        msg = SurfaceMeasurements(hook_load=hook, surface_torque=torque)
        sec, nanosec = divmod(round(t * 1e9), 1_000_000_000)
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(sec), int(nanosec)
        key = round(t * 1e9)
        end = time.monotonic() + ANSWER_TIMEOUT
        while time.monotonic() < end:
            self.pub.publish(msg)
            resend = time.monotonic() + RESEND
            while time.monotonic() < resend:
                with self.lock:
                    if key in self.answers:
                        return self.answers[key], seconds(msg.header.stamp), hook, torque
                time.sleep(0.0005)
        raise AssertionError(f'no block command answered the measurement at t = {t} s')

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def test_the_autodriller_node_tags_and_holds_100_kn_in_lockstep(start_process, ros_env):
    period, duration = 0.05, 60.0
    proc = start_process([str(VENV_BIN / 'drillstring-autodriller')], name='autodriller')
    assert proc.wait_for('autodriller: mode wob', timeout=60.0), proc.output()
    rig = LockstepPlant(ros_env, Plant(clearance=0.5, noise=2.0e3))
    law = AutoDriller(tuned_settings(load_config()))  # the node's defaults, run here
    wobs = []
    try:
        for k in range(round(duration / period) + 1):
            velocity, stamp, hook, torque = rig.step(k * period)
            assert velocity == law.command(stamp, hook, torque), stamp  # bit for bit
            wobs.append(rig.plant.wob)
            rig.plant.advance(velocity, period)
    finally:
        rig.close()
    assert law.phase == 'drilling' and law.tag_time < 60.0
    late = np.array(wobs[round(40.0 / period) :])
    assert np.all(np.abs(late - 100.0e3) <= 0.05 * 100.0e3)
    assert proc.stop() == 0, proc.output()


def test_the_driller_schedule_learns_the_block_velocity():
    import yaml

    from drillstring_ros.controllers.driller import ScheduleError, parse_schedule

    schedule = parse_schedule(
        yaml.safe_load(
            'steps:\n  - {time: 0.0, top_speed: 5.2}\n'
            '  - {time: 10.0, block_velocity: 0.02}\n'
            '  - {time: 20.0, block_velocity: -0.05, ramp: 10.0}\n'
        )
    )
    assert schedule.at(5.0) == {'top_speed': 5.2}  # the block not commanded before it is named
    assert schedule.at(15.0) == {'top_speed': 5.2, 'block_velocity': 0.02}
    assert schedule.at(25.0)['block_velocity'] == pytest.approx(-0.015)  # raising is allowed
    with pytest.raises(ScheduleError, match=r'steps\[0\].wob: must be finite and >= 0'):
        parse_schedule({'steps': [{'time': 0.0, 'wob': -1.0}]})
    with pytest.raises(ScheduleError, match=r'steps\[0\].block_velocity: must be finite'):
        parse_schedule({'steps': [{'time': 0.0, 'block_velocity': math.nan}]})
