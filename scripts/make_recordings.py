"""Write the sample recordings that ship in recordings/: a few seconds of the paper's case.

    python scripts/make_recordings.py [--duration S] [--out DIR]

runs the node (``drillstring-sim`` of this interpreter's venv) at real time on the default
configuration, stamped from the wall clock, recording DIR/sample.mcap (MCAP, ros2 profile:
every topic the node publishes, metrics and diagnostics included) and DIR/sample.rrd (rerun),
and writes DIR/README.md saying how they were made. Then it checks that a replay of the MCAP
gives the rerun content of the live recording (entity paths and row counts).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drillstring_ros import load_config  # noqa: E402
from drillstring_ros.recorders.mcap.source import McapSource  # noqa: E402
from drillstring_ros.recorders.rerun.sink import RerunSink  # noqa: E402
from drillstring_ros.stream import play  # noqa: E402

PUBLISH_RATE = 100.0  # Hz
LATERAL_RATE = 10.0  # Hz

README = """# Sample recordings

`sample.mcap` (ROS 2 bag, MCAP `ros2` profile: `ros2 bag play sample.mcap`, or Foxglove with
`layouts/foxglove_layout.json`) and `sample.rrd` (rerun: `rerun sample.rrd`) hold the first
{duration:g} s of simulated time of the paper's case (default configuration, delta = 0, seed
{seed}), published by the node at real time at {publish:g} Hz with lateral profiles at
{lateral:g} Hz, stamped from the wall clock of the run (`stamp_origin:=wall`), with every topic
the node publishes (metrics and diagnostics too, for the Foxglove layout's panels).
`rerun sample.mcap` alone shows an empty viewport: `drillstring replay sample.mcap` gives the
live layout.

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
    node = Path(sys.executable).parent / 'drillstring-sim'
    params = {
        'duration': args.duration,
        'real_time_factor': 1.0,
        'publish_rate': PUBLISH_RATE,
        'lateral_rate': LATERAL_RATE,
        'stamp_origin': 'wall',
        'mcap_path': mcap_path,
        'rerun': 'save',
        'rrd_path': rrd_path,
        'overwrite': True,
    }
    argv = [str(node), '--ros-args']
    for name, value in params.items():
        argv += ['-p', f'{name}:={value}']
    env = dict(os.environ, AMENT_PREFIX_PATH=str(Path(sys.executable).parents[1]))
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    run = subprocess.run(argv, env=env, capture_output=True, text=True, check=False)
    if run.returncode != 0:
        print(run.stdout + run.stderr, file=sys.stderr)
        return 1
    summary = run.stdout[run.stdout.index('mean ROP') :].split('\nreal-time factor')[0]  # figures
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
    # The README keeps what the recording holds; the real-time factor is only printed.
    (args.out / 'README.md').write_text(
        README.format(
            duration=args.duration,
            seed=load_config().uncertainty.seed,
            publish=PUBLISH_RATE,
            lateral=LATERAL_RATE,
            command=command,
            version=source.info.version,
            summary=summary.rstrip(),
        )
    )
    for path in (mcap_path, rrd_path):
        print(f'{path}: {path.stat().st_size / 1e6:.2f} MB')
    print(run.stdout)
    return 0


if __name__ == '__main__':
    sys.exit(main())
