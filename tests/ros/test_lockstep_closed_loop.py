"""Lock-step through the ROS graph: drillstring-sim at real_time_factor 0 and the softtorque
node in separate processes, once on a quiet machine and once with a busy process beside them:
the same bit-speed trajectory, each state answered by one command stamped with its stamp,
no period computed without its answer. Read back with mcap's own reader."""

from __future__ import annotations

import multiprocessing
import sys

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('simulation_interfaces', reason='make setup builds it (interfaces/)')

from conftest import REPO  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from node_harness import SimProcess, run_script, sim_command  # noqa: E402

sys.path.insert(0, str(REPO / 'scripts'))
from lockstep_ros import PLAY_SCRIPT  # noqa: E402

DURATION = 0.5  # s of simulated time: 50 control periods at 100 Hz


def busy() -> None:
    while True:
        pass


def closed_loop(tmp_path, ros_env, prefix, name: str) -> tuple[list, list, str]:
    """One lock-step run: (bit/state (stamp ns, speed), speed_cmd stamps ns, the sim's log)."""
    mcap = tmp_path / f'{name}.mcap'
    controller = SimProcess([str(prefix / 'bin' / 'drillstring-softtorque')], ros_env)
    sim = SimProcess(
        sim_command(prefix),
        ros_env,
        'lockstep:=true',
        'start_paused:=true',
        'real_time_factor:=0.0',
        f'duration:={DURATION}',
        f'mcap_path:={mcap}',
        "rerun:='off'",
    )
    try:
        player = run_script(PLAY_SCRIPT, ros_env, 300)
        assert player.returncode == 0, player.stderr + ''.join(sim.stderr)
        code, _, log = sim.finish(timeout=120)
        assert code == 0, log
    finally:
        sim.kill()
        controller.kill()
    states, commands = [], []
    with mcap.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(log_time_order=True):
            stamp = (
                msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                if channel.topic
                in (
                    '/bit/state',
                    '/top_drive/speed_cmd',
                )
                else None
            )
            if channel.topic == '/bit/state':
                states.append((stamp, msg.speed))
            elif channel.topic == '/top_drive/speed_cmd':
                commands.append(stamp)
    return states, commands, log


def test_lockstep_gives_the_same_closed_loop_under_load(tmp_path, ros_env, installed_package):
    quiet = closed_loop(tmp_path, ros_env, installed_package, 'quiet')
    hog = multiprocessing.Process(target=busy, daemon=True)
    hog.start()
    try:
        loaded = closed_loop(tmp_path, ros_env, installed_package, 'loaded')
    finally:
        hog.kill()
    for states, commands, log in (quiet, loaded):
        stamps = [s for s, _ in states]
        assert stamps == [10_000_000 * k for k in range(round(DURATION * 100) + 1)]
        # every state but the last answered once, with its own stamp, before the next period
        assert commands == stamps[:-1], log
        assert 'lockstep: no answer' not in log
    speeds = [v for _, v in quiet[0]], [v for _, v in loaded[0]]
    assert max(abs(a - b) for a, b in zip(*speeds, strict=True)) <= 1e-9
    assert len(set(speeds[0])) > 10  # the trajectory moves: the comparison means something
