"""Lock-step closed loop through the ROS graph: the figures of docs/node.md (Lock-step).

At the paper case (``--drive`` top drive), three runs of ``drillstring-sim`` at real_time_factor
0, each recorded to MCAP and read back: the plain setpoint (no controller), then the
``softtorque`` node in lock-step twice, the second time with ``--load`` busy processes on the
machine. The lock-step runs start paused and are played through simulation_interfaces once the
controller is on the graph. Prints the stick-slip figures after ``--transient`` s, the largest
bit-speed difference between the two lock-step runs, and the lock-step rate (control periods
per wall second); exits 1 unless the two lock-step runs agree to 1e-9 rad/s and the
lock-step severity is at most half the plain run's.

    .venv/bin/python scripts/lockstep_ros.py [--duration 60] [--transient 20] [--load 2]
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tests'))
from controls_ros import BIN, recorded, start, start_controller, stop, write_config  # noqa: E402
from ros_domain import build_ros_env, held_domain  # noqa: E402

from drillstring_ros import load_config  # noqa: E402
from drillstring_ros.studies.controls import format_figures, stick_slip_figures  # noqa: E402

TRAJECTORY_TOLERANCE = 1e-9  # rad/s between the bit speeds of the two lock-step runs
# Plays the paused simulator (simulation_interfaces) once the controller is on the graph; prints
# the monotonic time of the answer.
PLAY_SCRIPT = r"""
import sys, time
import rclpy
from simulation_interfaces.msg import Result, SimulationState
from simulation_interfaces.srv import SetSimulationState
rclpy.init()
node = rclpy.create_node('lockstep_starter')
client = node.create_client(SetSimulationState, 'drillstring_sim/set_simulation_state')
assert client.wait_for_service(timeout_sec=120)
end = time.monotonic() + 120
while (node.count_publishers('/top_drive/speed_cmd') < 1
       or node.count_subscribers('/top_drive/state') < 1):
    assert time.monotonic() < end, 'the controller is not on the graph'
    time.sleep(0.1)
time.sleep(2.0)  # the simulator and the controller match their endpoints
future = client.call_async(SetSimulationState.Request(
    state=SimulationState(state=SimulationState.STATE_PLAYING)))
rclpy.spin_until_future_complete(node, future, timeout_sec=60)
assert future.result().result.result == Result.RESULT_OK, future.result().result.error_message
print(time.monotonic(), flush=True)
"""


def busy() -> None:
    while True:
        pass


def run(name: str, config: Path, args, env, lockstep: bool) -> tuple[Path, float]:
    """One run; returns its MCAP and the wall time from play to exit (s, lock-step runs)."""
    out = Path(args.out)
    mcap = out / f'{name}.mcap'
    mcap.unlink(missing_ok=True)
    params = [
        f'config_file:={config}',
        f'duration:={args.duration}',
        'real_time_factor:=0.0',
        f'mcap_path:={mcap}',
    ]
    if lockstep:
        params += ['lockstep:=true', 'start_paused:=true']
    argv = [str(BIN / 'drillstring-sim'), '--ros-args']
    for p in params:
        argv += ['-p', p]
    controller = None
    if lockstep:
        ctl = [str(BIN / 'drillstring-softtorque'), '--ros-args', '-p', f'config:={config}']
        controller = start_controller(ctl, env, out / f'softtorque-{name}.log', 'enabled')
    sim = start(argv, env, out / f'sim-{name}.log')
    began = time.monotonic()
    if lockstep:
        log = out / f'play-{name}.log'
        player = start([sys.executable, '-c', PLAY_SCRIPT], env, log)
        if player.wait(300) != 0:
            raise SystemExit(f'play failed: {log.read_text()}')
        began = float(log.read_text().split()[0])
    code = sim.wait()
    wall = time.monotonic() - began
    if controller is not None:
        stop(controller)
    if code != 0:
        raise SystemExit(f'the simulator exited with {code}: see {out}/sim-{name}.log')
    return mcap, wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--drive', choices=('kinematic', 'pi'), default='pi')
    parser.add_argument('--duration', type=float, default=60.0, help='s of simulated time')
    parser.add_argument('--transient', type=float, default=20.0, help='s left out of figures')
    parser.add_argument('--load', type=int, default=2, help='busy processes of the second run')
    parser.add_argument('--out', default='build/lockstep', help='directory of the MCAPs')
    args = parser.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    with held_domain() as domain, tempfile.TemporaryDirectory() as tmp:
        if domain is None:
            raise SystemExit('every ROS domain is held by another session')
        compare(args, build_ros_env(domain, Path(tmp), Path(sys.prefix)))


def compare(args, env: dict[str, str]) -> None:
    """The three runs in the ROS environment ``env`` (a domain of their own)."""
    config = write_config(Path(args.out) / 'paper.yaml', {'top_drive': {'model': args.drive}})
    cfg = load_config(config)
    speeds, severity = {}, {}
    for name, lockstep, load in (
        ('plain', False, 0),
        ('lockstep-quiet', True, 0),
        (f'lockstep-{args.load}-busy', True, args.load),
    ):
        hogs = [multiprocessing.Process(target=busy, daemon=True) for _ in range(load)]
        for hog in hogs:
            hog.start()
        try:
            mcap, wall = run(name, config, args, env, lockstep)
        finally:
            for hog in hogs:
                hog.kill()
        samples, _, rate = recorded(mcap)
        f = stick_slip_figures(cfg, samples, rate, args.transient)
        speeds[name] = np.array([s.bit_speed for s in samples])
        severity[name] = f['severity']
        periods = len(samples) - 1
        rate_text = f', {periods / wall:.0f} periods per wall s' if lockstep else ''
        print(f'{format_figures(name, f)}{rate_text}', flush=True)
    quiet, loaded = speeds['lockstep-quiet'], speeds[f'lockstep-{args.load}-busy']
    same = quiet.shape == loaded.shape
    diff = float(np.max(np.abs(quiet - loaded))) if same else float('inf')
    print(
        f'lock-step runs: {quiet.size} and {loaded.size} samples, bit speed apart by at most '
        f'{diff:.3g} rad/s; severity {severity["lockstep-quiet"] / severity["plain"]:.3f} of '
        'the plain run'
    )
    if diff > TRAJECTORY_TOLERANCE or severity['lockstep-quiet'] > 0.5 * severity['plain']:
        raise SystemExit('lock-step: not the same trajectory, or not half the plain severity')


if __name__ == '__main__':
    main()
