"""Closed loop through the ROS graph: ``drillstring-sim`` and a controller node as separate
processes, each run recorded to MCAP, the figures read back from the recording.

``softtorque`` mode (the default): at each point of ``--points`` (``paper``: the paper case;
``250kN-8``, ``250kN-15``: the two worst points of the stick-slip map, WOB 250 kN at 8 and
15 rad/s), a run with the plain setpoint and one with the ``softtorque`` node closing the loop
top_drive/state -> top_drive/speed_cmd; stick-slip figures after ``--transient`` s, a Markdown
table and a bit-speed plot. ``wob-step`` mode: the ``driller`` node plays a WOB step
100 -> 150 kN at 3 rad/s (no stick-slip, so the mean ROP is the bit-rock law's); mean WOB, bit
speed and ROP before and after, against the law, and a plot. Simulator and controller read one
configuration file (written to ``--out``: the top drive of ``--drive``, the point's WOB and
speed). The simulator is paced at ``--real-time-factor``.

    .venv/bin/python scripts/controls_ros.py [--drive pi] [--points paper,250kN-8,250kN-15]
        [--duration 60] [--transient 20] [--plot docs/controls/x.png]
    .venv/bin/python scripts/controls_ros.py --mode wob-step [--plot docs/controls/y.png]
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from drillstring_ros import load_config
from drillstring_ros.dynamics.bit.law import BitLaw, forward_rop
from drillstring_ros.recorders.mcap.source import McapSource
from drillstring_ros.stream import Command, Metrics, Published, WobCommand
from drillstring_ros.studies.controls import (
    format_figures,
    plot_points,
    plot_wob_step,
    stick_slip_figures,
)

BIN = Path(sys.executable).parent
READY_TIMEOUT = 120.0  # s of wall time for a controller to come up
POINTS = {  # operation keys of each point
    'paper': {},
    '250kN-8': {'initial_wob': 250.0e3, 'top_speed': 8.0},
    '250kN-15': {'initial_wob': 250.0e3, 'top_speed': 15.0},
}
WOB_STEP = {  # the driller scenario: N, rad/s, s
    'wob': (100.0e3, 150.0e3),
    'top_speed': 3.0,
    'step_time': 10.0,
    'ramp': 5.0,
    'duration': 45.0,
    'before': (5.0, 10.0),
    'after': (25.0, 45.0),
}


def start(argv: list[str], env: dict[str, str], log: Path) -> subprocess.Popen:
    with open(log, 'wb') as out:
        return subprocess.Popen(argv, env=env, stdout=out, stderr=subprocess.STDOUT)


def stop(proc: subprocess.Popen) -> int:
    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(20.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


def start_controller(argv: list[str], env: dict[str, str], log: Path, ready: str):
    """Start a controller node and wait for ``ready`` in its output."""
    proc = start(argv, env, log)
    end = time.monotonic() + READY_TIMEOUT
    while ready not in log.read_text(errors='replace'):
        if time.monotonic() > end or proc.poll() is not None:
            raise SystemExit(f'{argv[0]} did not start:\n{log.read_text()}')
        time.sleep(0.1)
    return proc


def run_sim(name: str, config: Path, duration: float, args, env, controller=None) -> Path:
    """One simulator run of ``duration`` s on ``config``; stops ``controller`` after it;
    returns the MCAP path."""
    out = Path(args.out)
    mcap = out / f'{name}.mcap'
    mcap.unlink(missing_ok=True)
    argv = [str(BIN / 'drillstring-sim'), '--ros-args']
    for p in (
        f'config_file:={config}',
        f'duration:={duration}',
        f'real_time_factor:={args.real_time_factor}',
        f'mcap_path:={mcap}',
    ):
        argv += ['-p', p]
    log = out / f'sim-{name}.log'
    code = start(argv, env, log).wait()
    if controller is not None:
        stop(controller)
    if code != 0:
        raise SystemExit(f'the simulator exited with {code}: see {log}')
    text = log.read_text(errors='replace')
    for pattern in (r'real-time factor\s+[\d.]+', r'commands: \d+ accepted, \d+ rejected'):
        found = re.search(pattern, text)
        print(f'    {name}: {found.group(0) if found else "?"}', flush=True)
    return mcap


def write_config(path: Path, content: dict) -> Path:
    path.write_text(yaml.safe_dump(content))
    return path


def recorded(path: Path) -> tuple[list, list, float]:
    """The published samples, the commands and the publish rate (Hz) of a recording."""
    source = McapSource(path)
    events = list(source.events())
    samples = [e.sample for e in events if isinstance(e, Published)]
    return samples, events, source.info.publish_rate


def clipped(speeds: list[float], cfg) -> str:
    """How many commands (rad/s) there are, and the share at 0 and at max_top_speed."""
    if not speeds:
        return 'no commands'
    a = np.array(speeds)
    return (
        f'{a.size} commands, {100 * np.mean(a <= 0.0):.1f} % at 0 and '
        f'{100 * np.mean(a >= cfg.operation.max_top_speed):.1f} % at '
        f'{cfg.operation.max_top_speed:g} rad/s'
    )


def softtorque_mode(args, env) -> None:
    out = Path(args.out)
    runs, rows = {}, []
    print(f'{args.drive} drive, figures after t = {args.transient:g} s of {args.duration:g} s:')
    for point in args.points.split(','):
        config = write_config(
            out / f'{point}.yaml', {'top_drive': {'model': args.drive}, 'operation': POINTS[point]}
        )
        cfg = load_config(config)
        runs[point] = {}
        for law in ('plain', 'softtorque'):
            controller = None
            if law == 'softtorque':
                argv = [
                    str(BIN / 'drillstring-softtorque'),
                    '--ros-args',
                    '-p',
                    f'config:={config}',
                ]
                controller = start_controller(
                    argv, env, out / f'softtorque-{point}.log', 'enabled'
                )
            mcap = run_sim(f'{point}-{law}', config, args.duration, args, env, controller)
            samples, events, rate = recorded(mcap)
            speeds = [e.speed for e in events if isinstance(e, Command) and e.accepted]
            f = stick_slip_figures(cfg, samples, rate, args.transient)
            runs[point][law] = samples
            rows.append((point, law, f))
            print(f'  {point:9s} {format_figures(law, f)}; {clipped(speeds, cfg)}', flush=True)
    print(
        '\n| point | law | bit speed (rad/s) | severity | stalled | mean ROP | top speed (rad/s) |'
    )
    print('|---|---|---|---|---|---|---|')
    for point, law, f in rows:
        print(
            f'| {point} | {law} | {f["bit_min"]:.3f} .. {f["bit_max"]:.3f} | '
            f'{f["severity"]:.3f} | {100 * f["stall_fraction"]:.1f} % | '
            f'{1e3 * f["mean_rop"]:.3f} mm/s | {f["top_min"]:.3f} .. {f["top_max"]:.3f} |'
        )
    if args.plot:
        plot_points(runs, args.plot)
        print(f'wrote {args.plot}')


def wob_step_mode(args, env) -> None:
    out = Path(args.out)
    sc = WOB_STEP
    w0, w1 = sc['wob']
    config = write_config(
        out / 'wob-step.yaml',
        {
            'top_drive': {'model': args.drive},
            'operation': {'initial_wob': w0, 'top_speed': sc['top_speed']},
        },
    )
    schedule = write_config(
        out / 'wob-step-schedule.yaml',
        {
            'steps': [
                {'time': 0.0, 'top_speed': sc['top_speed'], 'wob': w0},
                {'time': sc['step_time'], 'wob': w1, 'ramp': sc['ramp']},
            ]
        },
    )
    cfg = load_config(config)
    argv = [str(BIN / 'drillstring-driller'), '--ros-args', '-p', f'schedule:={schedule}']
    driller = start_controller(argv, env, out / 'driller.log', 'steps)')
    mcap = run_sim('wob-step', config, sc['duration'], args, env, driller)
    samples, events, _ = recorded(mcap)
    law = BitLaw.from_config(cfg.bit_rock).params
    a = np.array([(s.time, s.wob, s.rop, s.bit_speed, s.hook_load) for s in samples])
    print(f'WOB step {w0 / 1e3:g} -> {w1 / 1e3:g} kN at {sc["step_time"]:g} s through driller:')
    print('| window | mean WOB | mean bit speed | mean ROP | law at the mean WOB and bit speed |')
    print('|---|---|---|---|---|')
    for lo, hi in (sc['before'], sc['after']):
        k = (a[:, 0] > lo) & (a[:, 0] <= hi)
        wob, rop, w = a[k, 1].mean(), a[k, 2].mean(), a[k, 3].mean()
        print(
            f'| {lo:g}..{hi:g} s | {wob / 1e3:.3f} kN | {w:.3f} rad/s | {3600 * rop:.3f} m/h | '
            f'{3600 * forward_rop(wob, w, law):.3f} m/h |'
        )
    metrics = [e for e in events if isinstance(e, Metrics)]
    last = metrics[-1]
    print(
        f'last drillstring/metrics ({last.stamp:g} s, window {last.values["window"]:.2f} s): '
        f'mean WOB {last.values["mean_wob"] / 1e3:.3f} kN, mean ROP '
        f'{3600 * last.values["mean_rop"]:.3f} m/h, severity {last.values["severity"]:.4f}'
    )
    wob_cmds = [e for e in events if isinstance(e, WobCommand) and e.accepted]
    print(
        f'{len(wob_cmds)} WOB commands recorded, hook load {a[0, 4] / 1e3:.3f} -> '
        f'{a[-1, 4] / 1e3:.3f} kN'
    )
    if args.plot:
        plot_wob_step(samples, metrics, args.plot)
        print(f'wrote {args.plot}')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--mode', choices=('softtorque', 'wob-step'), default='softtorque')
    parser.add_argument('--drive', choices=('kinematic', 'pi'), default='pi')
    parser.add_argument('--points', default='paper,250kN-8,250kN-15', help=f'of {list(POINTS)}')
    parser.add_argument('--duration', type=float, default=60.0, help='s of simulated time')
    parser.add_argument('--transient', type=float, default=20.0, help='s left out of figures')
    parser.add_argument('--real-time-factor', type=float, default=1.0)
    parser.add_argument('--domain', type=int, default=23, help='ROS_DOMAIN_ID of the runs')
    parser.add_argument('--out', default='recordings/controls', help='directory of the MCAPs')
    parser.add_argument('--plot', help='PNG of the bit speed')
    args = parser.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=str(args.domain),
        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
        AMENT_PREFIX_PATH=str(BIN.parent),
    )
    if args.mode == 'softtorque':
        softtorque_mode(args, env)
    else:
        wob_step_mode(args, env)


if __name__ == '__main__':
    main()
