"""Ask a running ``drillstring-sim`` for a what-if forecast of two scenarios and print them
side by side; optionally the same forecast offline, from the same state, to compare.

    .venv/bin/python scripts/forecast_client.py [--node drillstring_sim] [--at 30]
        [--horizon 60] [--realizations 64] [--delta 0.1] [--seed 1] [--speed hold --speed 8]
        [--offline] [--pace]

``--at`` waits until the node's simulated time reaches it; ``--speed`` (repeated) names the
scenarios: ``hold`` keeps the node's setpoints, a number (rad/s) is the top-drive setpoint
from the fork on. ``--offline`` forecasts again in this process's workers from a simulator of
the default configuration run to the fork time (the state of a node that ran the default case
from its start with no command; delta and seed of the node: ``--node-delta``, ``--node-seed``)
and says whether the figures agree exactly (or which differ, by how much). ``--pace`` prints
the node's pace (simulated over wall time of ``/clock``, 1-s windows) while the forecast runs.
"""

from __future__ import annotations

import argparse
import math
import threading
import time

import numpy as np

TABLE = '{:<10} {:>8} {:>8} {:>28} {:>28} {:>8}'


def scenarios(speeds: list[str]):
    """ForecastScenario messages of the ``--speed`` values."""
    from drillstring_msgs.msg import ForecastScenario

    out = []
    for s in speeds:
        if s == 'hold':
            out.append(ForecastScenario(name='hold'))
        else:
            out.append(
                ForecastScenario(name=f'{float(s):g} rad/s', times=[0.0], top_speed=[float(s)])
            )
    return out


def rows(bands: list[dict]) -> list[str]:
    """The comparison table of bands (dicts of ForecastBand fields), ROP in m/h."""
    lines = [
        TABLE.format(
            'scenario',
            'P(s-s)',
            'P(stall)',
            'mean ROP q (m/h)',
            'ROP at horizon q (m/h)',
            'wall s',
        )
    ]
    for b in bands:
        nq = len(b['quantiles'])
        rop = np.asarray(b['rop']).reshape(nq, -1)[:, -1] * 3600.0
        mean = np.asarray(b['mean_rop']) * 3600.0
        lines.append(
            TABLE.format(
                b['name'],
                f'{b["probability_stick_slip"]:.3f}',
                f'{b["probability_stall"]:.3f}',
                ' / '.join(f'{v:.2f}' for v in mean),
                ' / '.join(f'{v:.2f}' for v in rop),
                f'{b["wall_time"]:.1f}',
            )
        )
    return lines


FIELDS = (
    'name',
    'times',
    'quantiles',
    'bit_speed',
    'rop',
    'wob',
    'surface_torque',
    'probability_stick_slip',
    'probability_stall',
    'mean_rop',
    'wall_time',
)


def ask_node(args) -> tuple[float, list[dict], list[float]]:
    """(fork time s, bands, 1-s paces) of the forecast asked of the node."""
    import rclpy
    from drillstring_msgs.action import Forecast
    from rclpy.action import ActionClient
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock

    rclpy.init()
    node = rclpy.create_node('forecast_client')
    clock: list[tuple[float, float]] = []  # (wall s, simulated s)

    def on_clock(msg) -> None:
        clock.append((time.monotonic(), msg.clock.sec + 1e-9 * msg.clock.nanosec))

    node.create_subscription(Clock, '/clock', on_clock, 100)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    client = ActionClient(node, Forecast, f'{args.node}/forecast')
    if not client.wait_for_server(timeout_sec=60.0):
        raise SystemExit(f'no action server {args.node}/forecast')
    while not clock or clock[-1][1] < args.at:
        time.sleep(0.01)
    goal = Forecast.Goal(
        horizon=args.horizon,
        realizations=args.realizations,
        delta=args.delta,
        seed=args.seed,
        scenarios=scenarios(args.speed),
    )
    sent = time.monotonic()
    handle = _wait(client.send_goal_async(goal, feedback_callback=_progress))
    if not handle.accepted:
        raise SystemExit('goal rejected')
    result = _wait(handle.get_result_async()).result
    done = time.monotonic()
    executor.shutdown(timeout_sec=1.0)
    spinner.join(timeout=2.0)
    node.destroy_node()
    rclpy.try_shutdown()
    if not result.success:
        raise SystemExit(f'forecast failed: {result.message}')
    print(
        f'node: {result.message}, forked at t = {result.start_time:.3f} s, '
        f'{done - sent:.1f} s of wall time from the request'
    )
    bands = [{f: _plain(getattr(b, f)) for f in FIELDS} for b in result.bands]
    return result.start_time, bands, paces([c for c in clock if sent <= c[0] <= done])


def paces(clock: list[tuple[float, float]]) -> list[float]:
    """Simulated over wall time of consecutive 1-s wall windows of (wall, simulated) pairs."""
    out = []
    k = 0
    for j, (wall, sim) in enumerate(clock):
        if wall - clock[k][0] >= 1.0:
            out.append((sim - clock[k][1]) / (wall - clock[k][0]))
            k = j
    return out


def offline(args, start_time: float) -> list[dict]:
    """The same forecast from a simulator of the default case run to ``start_time``."""
    from drillstring_ros import load_config
    from drillstring_ros.dynamics.evolve import control_steps
    from drillstring_ros.dynamics.simulator import Simulator
    from drillstring_ros.studies.forecast import Limits, Scenario, check_request
    from drillstring_ros.studies.forecast_pool import Forecaster
    from drillstring_ros.studies.forecast_rows import take_snapshot
    from drillstring_ros.studies.montecarlo import with_delta

    config = with_delta(load_config(), args.node_delta, args.node_seed)
    sim = Simulator(config)  # its basis computed as the node computes its own
    steps = control_steps(sim.dt, args.rate)
    sim.periods(round(start_time * args.rate), steps)
    assert abs(sim.time - start_time) < 1e-9, (sim.time, start_time)
    cases = [
        Scenario(m.name, tuple(m.times), tuple(m.top_speed), tuple(m.wob))
        for m in scenarios(args.speed)
    ]
    request = check_request(
        args.horizon,
        args.realizations,
        args.delta,
        args.seed,
        cases,
        [],
        0.0,
        Limits.of(sim),
        args.node_delta,
    )
    forecaster = Forecaster(sim.basis, args.workers)
    try:
        t = time.perf_counter()
        bands = forecaster.run(take_snapshot(sim), request, steps)
        print(f'offline: {time.perf_counter() - t:.1f} s of wall time')
    finally:
        forecaster.close()
    return [b.fields() for b in bands]


def _plain(value):
    """A message field as a plain value (arrays as lists)."""
    return value if isinstance(value, str | float | int) else list(value)


def _largest(a, b) -> float:
    """The largest absolute difference of two values or lists of numbers (NaN: not numbers)."""
    try:
        return float(np.max(np.abs(np.subtract(a, b))))
    except (TypeError, ValueError):
        return float('nan')


def _wait(future):
    while not future.done():
        time.sleep(0.01)
    return future.result()


def _progress(feedback) -> None:
    f = feedback.feedback
    print(f'  {f.realizations_done} / {f.realizations_total} realizations', flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--node', default='drillstring_sim')
    parser.add_argument('--at', type=float, default=0.0, help='node time to fork at, s')
    parser.add_argument('--horizon', type=float, default=60.0, help='s')
    parser.add_argument('--realizations', type=int, default=64)
    parser.add_argument('--delta', type=float, default=0.1, help="NaN: the node's")
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--speed', action='append', help='hold or rad/s (repeated)')
    parser.add_argument('--offline', action='store_true')
    parser.add_argument('--pace', action='store_true')
    parser.add_argument('--node-delta', type=float, default=0.0)
    parser.add_argument('--node-seed', type=int, default=0)
    parser.add_argument('--rate', type=float, default=100.0, help="the node's publish_rate")
    parser.add_argument('--workers', type=int, default=2, help='offline worker processes')
    args = parser.parse_args()
    args.speed = args.speed or ['hold', '8']
    start, bands, pace = ask_node(args)
    print('\n'.join(rows(bands)))
    if args.pace and pace:
        print(
            f'node pace during the forecast, {len(pace)} 1-s windows: min {min(pace):.3f}, '
            f'max {max(pace):.3f}, mean {sum(pace) / len(pace):.3f}'
        )
    if args.offline:
        if math.isnan(args.delta):
            args.delta = args.node_delta
        here = offline(args, start)
        print('\n'.join(rows(here)))
        differ = [
            f'{a["name"]}.{k} (largest difference {_largest(a[k], b[k]):.3g})'
            for a, b in zip(bands, here, strict=True)
            for k in FIELDS
            if k != 'wall_time' and a[k] != b[k]
        ]
        same = not differ
        print(f'offline and node figures agree exactly: {"yes" if same else "NO"}')
        for text in differ:
            print(f'  differs: {text}')


if __name__ == '__main__':
    main()
