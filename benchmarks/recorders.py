"""Cost of the recorders per published sample, against the real-time budget.

The stream is the node's default one: samples at 100 Hz (budget 10 ms of wall time each at
real-time factor 1), a lateral profile every 10th sample. Prints the cost of each sink per
sample, CPU time of every thread of the process (rerun encodes and writes on threads of its
own), and as a fraction of the budget, then the real-time factor of a simulation without and
with both recorders opened as ``drillstring simulate`` opens them (``open_sinks``: each on a
writer thread of its own).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tests'))

import synthetic as syn  # noqa: E402

from drillstring_ros.recorders.mcap.sink import McapSink  # noqa: E402
from drillstring_ros.recorders.rerun.sink import RerunSink  # noqa: E402
from drillstring_ros.stream import play  # noqa: E402

PUBLISH_RATE = 100.0
DURATION = 60.0  # s of synthetic stream
REPEATS = 3  # the best of, against the load of a shared machine


def cost_per_sample(make_sinks, events) -> float:
    """CPU time (s, every thread) per published sample of feeding ``events`` to started
    sinks, close included (start, which imports rerun and opens the file, is not)."""
    info = syn.run_info(publish_rate=PUBLISH_RATE)
    sinks = make_sinks()
    for sink in sinks:
        sink.start(info)
    start = time.process_time()
    samples = play(sinks, events)
    for sink in sinks:
        sink.close()
        assert sink.error is None, sink.error
    return (time.process_time() - start) / samples


def simulation_rtf(tmp: Path, duration: float = 2.0) -> tuple[float, float]:
    """Best real-time factor of the default simulation without and with both recorders."""
    from drillstring_ros import load_config
    from drillstring_ros.dynamics.evolve import run_info, run_offline
    from drillstring_ros.dynamics.simulator import Simulator
    from drillstring_ros.recorders.sinks import open_sinks

    run_offline(Simulator(load_config()), 0.2)  # compile the kernels first
    plain, recorded = [], []
    for _ in range(REPEATS):
        plain.append(run_offline(Simulator(load_config()), duration)['real_time_factor'])
        sim = Simulator(load_config())
        mcap, rrd = str(tmp / 'sim.mcap'), str(tmp / 'sim.rrd')
        opened = open_sinks(run_info(sim, 100.0, 10.0), mcap, 'save', rrd, overwrite=True)
        rtf = run_offline(sim, duration, [o.sink for o in opened])['real_time_factor']
        recorded.append(rtf)
    return max(plain), max(recorded)


def main() -> None:
    os.environ.setdefault('XDG_CONFIG_HOME', tempfile.mkdtemp())
    info = syn.run_info(publish_rate=PUBLISH_RATE)
    events = list(syn.stream(info, DURATION))
    budget = 1.0 / PUBLISH_RATE
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cases = {
            'mcap': lambda: [McapSink(tmp / 'a.mcap', overwrite=True)],
            'rerun (save)': lambda: [RerunSink('save', tmp / 'a.rrd', overwrite=True)],
            'mcap + rerun': lambda: [
                McapSink(tmp / 'b.mcap', overwrite=True),
                RerunSink('save', tmp / 'b.rrd', overwrite=True),
            ],
        }
        print(f'{len(events)} events, {DURATION:g} s of a {PUBLISH_RATE:g} Hz stream')
        for name, make in cases.items():
            cost = min(cost_per_sample(make, events) for _ in range(REPEATS))
            print(
                f'{name:14s} {cost * 1e6:8.1f} CPU us/sample = {cost / budget:6.4f} of the '
                f'real-time budget ({budget * 1e3:g} ms)'
            )
        plain, recorded = simulation_rtf(tmp)
        print(
            f'simulation real-time factor: {plain:.2f} without, {recorded:.2f} with recorders '
            f'(ratio {recorded / plain:.3f})'
        )


if __name__ == '__main__':
    main()
