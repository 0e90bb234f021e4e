"""The SoftTorque principle through the Python API, no ROS: the paper case with the plain
setpoint and with the torque-feedback law, bit-speed range and stick-slip figures after the
start-up transient; optionally a plot of the bit speed (docs/controls.md).

    .venv/bin/python scripts/softtorque_api.py [--duration 60] [--drive pi]
        [--wob 250e3 --top-speed 8] [--plot docs/controls/x.png]

``--drive`` picks the top drive (``kinematic``: the paper's; ``pi``: the rotor with its speed
loop); ``--wob`` and ``--top-speed`` set the initial WOB (N) and the top speed (rad/s) of a
point of the stick-slip map (the paper case when absent). To see what limits the law:
``--max-top-speed`` (rad/s, operation.max_top_speed: the upper clip of the command) and
``--gain`` (the correction ``gain HP(T) / Z``; 1 = the law, a wave absorbed at the top);
``--delay`` (control periods between a state and the command that answers it, as on the ROS
graph).
"""

from __future__ import annotations

import argparse
import math

from drillstring_ros import load_config
from drillstring_ros.config import replace
from drillstring_ros.controllers.softtorque import SoftTorque
from drillstring_ros.model.torsion import first_frequency, impedance
from drillstring_ros.studies.controls import (
    format_figures,
    plot_bit_speed,
    run_with_law,
    stick_slip_figures,
)

RATE = 100.0  # control periods per s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=60.0, help='s of simulated time')
    parser.add_argument('--transient', type=float, default=20.0, help='s left out of figures')
    parser.add_argument('--plot', help='PNG of the bit speed, plain and with the law')
    parser.add_argument('--drive', choices=('kinematic', 'pi'), default='kinematic')
    parser.add_argument('--wob', type=float, help='N, initial WOB (operation.initial_wob)')
    parser.add_argument('--top-speed', type=float, help='rad/s, operation.top_speed')
    parser.add_argument('--max-top-speed', type=float, help='rad/s, operation.max_top_speed')
    parser.add_argument('--gain', type=float, default=1.0, help='of the correction HP(T) / Z')
    parser.add_argument('--delay', type=int, default=0, help='control periods of the command')
    args = parser.parse_args()
    operation = {}
    if args.max_top_speed is not None:
        operation['max_top_speed'] = args.max_top_speed
    if args.wob is not None:
        operation['initial_wob'] = args.wob
    if args.top_speed is not None:
        operation['top_speed'] = args.top_speed
    cfg = replace(load_config(), top_drive={'model': args.drive}, operation=operation)
    law = SoftTorque.from_config(cfg)
    law.impedance /= args.gain
    print(
        f'Z = {impedance(cfg):.1f} N m s/rad, first torsional mode '
        f'{first_frequency(cfg) / (2 * math.pi):.4f} Hz, high-pass corner '
        f'{law.corner / (2 * math.pi):.4f} Hz, control period {1e3 / RATE:.0f} ms, '
        f'{args.drive} drive, WOB {cfg.operation.initial_wob / 1e3:g} kN, top speed '
        f'{cfg.operation.top_speed:g} rad/s, command within [0, {law.max_speed:g}] rad/s, gain '
        f'{args.gain:g}, delay {args.delay} control periods'
    )
    runs = {
        'plain setpoint': run_with_law(cfg, args.duration, RATE, None),
        'softtorque': run_with_law(cfg, args.duration, RATE, law, args.delay),
    }
    print(f'after t = {args.transient:g} s of {args.duration:g} s:')
    for name, samples in runs.items():
        print('  ' + format_figures(name, stick_slip_figures(cfg, samples, RATE, args.transient)))
    if args.plot:
        plot_bit_speed(runs, args.plot, top_of='softtorque')
        print(f'wrote {args.plot}')


if __name__ == '__main__':
    main()
