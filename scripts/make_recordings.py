"""Write the sample recordings that ship in recordings/: a few seconds of the paper's case.

    python scripts/make_recordings.py [--duration S] [--out DIR]

writes DIR/sample.mcap (MCAP, ros2 profile) and DIR/sample.rrd (rerun), both from one run of
the default configuration through the same recorders as the node, and DIR/README.md saying
how they were made. Then it checks that a replay of the MCAP gives the rerun content of the
live recording (entity paths and row counts).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drillstring_ros import load_config  # noqa: E402
from drillstring_ros.analysis.summary import format_summary  # noqa: E402
from drillstring_ros.dynamics.evolve import run_offline  # noqa: E402
from drillstring_ros.dynamics.simulator import Simulator  # noqa: E402
from drillstring_ros.recorders.mcap.sink import McapSink  # noqa: E402
from drillstring_ros.recorders.mcap.source import McapSource  # noqa: E402
from drillstring_ros.recorders.rerun.sink import RerunSink  # noqa: E402
from drillstring_ros.stream import play  # noqa: E402

PUBLISH_RATE = 100.0  # Hz
LATERAL_RATE = 10.0  # Hz

README = """# Sample recordings

`sample.mcap` (ROS 2 bag, MCAP `ros2` profile: play it with `ros2 bag play sample.mcap`, open
it in Foxglove or `rerun sample.mcap`) and `sample.rrd` (rerun: `rerun sample.rrd`) hold the
first {duration:g} s of simulated time of the paper's case (default configuration, delta = 0,
seed {seed}), published at {publish:g} Hz with lateral profiles at {lateral:g} Hz.

Made with `{command}` (drillstring_ros {version}), which also checks
that `drillstring replay sample.mcap --rrd replay.rrd` gives the same rerun content as
`sample.rrd`. The layout of both is described in `docs/recordings.md`.

Summary of the run:

```
{summary}
```
"""


def entity_rows(path: Path) -> Counter:
    """Rows per (entity, static) in an .rrd file."""
    import rerun as rr

    rows: Counter = Counter()
    for chunk in rr.chunk.RrdReader(path).stream():
        rows[(chunk.entity_path, chunk.is_static)] += chunk.num_rows
    return rows


def main(argv: list[str] | None = None) -> int:
    """Make the recordings; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=5.0, help='simulated time, s')
    parser.add_argument('--out', type=Path, default=ROOT / 'recordings', help='output folder')
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    mcap_path, rrd_path = args.out / 'sample.mcap', args.out / 'sample.rrd'
    sim = Simulator(load_config())
    sinks = [
        McapSink(mcap_path, overwrite=True),
        RerunSink('save', rrd_path, overwrite=True, recording_id='sample'),
    ]
    summary = run_offline(sim, args.duration, sinks, PUBLISH_RATE, LATERAL_RATE)
    errors = [s.error for s in sinks if s.error]
    if errors:
        print('\n'.join(errors), file=sys.stderr)
        return 1
    source = McapSource(mcap_path)
    with tempfile.TemporaryDirectory() as tmp:
        replayed = Path(tmp) / 'replay.rrd'
        sink = RerunSink('save', replayed, recording_id='sample')
        sink.start(source.info)
        play([sink], source.events())
        sink.close()
        if entity_rows(replayed) != entity_rows(rrd_path):
            print('replay of sample.mcap differs from sample.rrd', file=sys.stderr)
            return 1
    command = 'python scripts/make_recordings.py'
    if args.duration != 5.0:
        command += f' --duration {args.duration:g}'
    # The README keeps what the recording holds; the real-time factor (which includes the
    # first run's kernel compilation) is only printed.
    recorded = {k: v for k, v in summary.items() if k not in ('real_time_factor', 'wall_time')}
    text = format_summary(recorded)
    (args.out / 'README.md').write_text(
        README.format(
            duration=args.duration,
            seed=sim.seed,
            publish=PUBLISH_RATE,
            lateral=LATERAL_RATE,
            command=command,
            version=source.info.version,
            summary=text,
        )
    )
    for path in (mcap_path, rrd_path):
        print(f'{path}: {path.stat().st_size / 1e6:.2f} MB')
    print(format_summary(summary))
    return 0


if __name__ == '__main__':
    sys.exit(main())
