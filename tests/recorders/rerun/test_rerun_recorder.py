"""rerun recorder: the .rrd read back by rerun itself (CLI verify, chunk reader)."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import textwrap
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

rr = pytest.importorskip('rerun')

import synthetic as syn  # noqa: E402

from drillstring_ros.recorders.rerun.layout import exaggeration_for, nice_factor  # noqa: E402
from drillstring_ros.recorders.rerun.rig import BLOCK, MWD_SERIES, SURFACE_SERIES  # noqa: E402
from drillstring_ros.recorders.rerun.sink import (  # noqa: E402
    LATERAL_SERIES,
    METRIC_SERIES,
    SERIES,
    RerunSink,
)
from drillstring_ros.stream import Published, play  # noqa: E402

DURATION = 6.0


@pytest.fixture(autouse=True)
def rerun_home(tmp_path, monkeypatch):
    """Keep rerun's config and analytics out of the real home."""
    monkeypatch.setenv('HOME', str(tmp_path))
    monkeypatch.setenv('XDG_CONFIG_HOME', str(tmp_path / '.config'))


def rerun_cli() -> list[str]:
    """The rerun CLI of this Python environment (the SDK ships it)."""
    return [sys.executable, '-m', 'rerun']


def entity_rows(path: Path) -> tuple[Counter, Counter]:
    """Rows per entity path in an .rrd: (temporal, static)."""
    temporal, static = Counter(), Counter()
    for chunk in rr.chunk.RrdReader(path).stream():
        (static if chunk.is_static else temporal)[chunk.entity_path] += chunk.num_rows
    return temporal, static


def column(path: Path, entity: str, component: str) -> tuple[np.ndarray, list]:
    """(sim_time ns, values) of one component of one entity, sorted by time."""
    times, values = [], []
    for chunk in rr.chunk.RrdReader(path).stream():
        if chunk.entity_path != entity or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        comp = next(n for n in names if n.endswith(component))
        times.extend(batch.column(names.index('sim_time')).cast('int64').to_pylist())
        values.extend(batch.column(names.index(comp)).to_pylist())
    order = np.argsort(times, kind='stable')
    return np.array(times)[order], [values[i] for i in order]


def expected_rows(events) -> Counter:
    """What the layout promises for a stream (see docs/recordings.md)."""
    samples = [e for e in events if isinstance(e, Published)]
    n, n_lat = len(samples), sum(e.lateral for e in samples)
    rows = Counter({f'/{k}': n for k in SERIES})
    for entity in ['lateral/radial', 'scene/string', 'scene/contacts', *LATERAL_SERIES]:
        rows[f'/{entity}'] = n_lat
    previous, changes = None, 0
    for e in samples:
        if e.lateral:
            if previous is None or not np.array_equal(previous, e.sample.contact):
                changes += 1
            previous = e.sample.contact
    rows['/events/contact'] = changes
    rows['/events/commands'] = 6
    rows['/top_drive/command'] = rows['/drawworks/command'] = 1
    rows['/drawworks/block_command'] = 1
    for entity in [*SURFACE_SERIES, BLOCK]:
        rows[f'/{entity}'] = n
    for entity in MWD_SERIES:  # 1 s windows received 0.5 s late: the last is not yet received
        rows[f'/{entity}'] = int(DURATION) - 1
    for entity in METRIC_SERIES:
        rows[f'/{entity}'] = int(DURATION)
    keys = ['real_time_factor', 'iterations', 'rejected_commands', 'logging', 'paused']
    for key in keys + ['control_periods']:
        rows[f'/diagnostics/{key}'] = int(DURATION)
    return rows


def record(path: Path, duration: float = DURATION, **kwargs):
    info = syn.run_info()
    events = list(syn.stream(info, duration))
    sink = RerunSink('save', path, **kwargs)
    sink.start(info)
    play([sink], events)
    sink.close()
    return sink, events, info


def test_rrd_verifies_and_holds_the_layout(tmp_path):
    path = tmp_path / 'live.rrd'
    sink, events, _ = record(path)
    assert sink.error is None
    verify = subprocess.run(
        rerun_cli() + ['rrd', 'verify', str(path)], capture_output=True, text=True, timeout=120
    )
    assert verify.returncode == 0, verify.stdout + verify.stderr
    temporal, static = entity_rows(path)
    expected = expected_rows(events)
    assert temporal == expected
    assert temporal == Counter({f'/{k}': v for k, v in sink.rows.items()})
    assert expected['/events/contact'] > 2  # the synthetic contact comes and goes
    assert {'/scene/borehole', '/lateral/gap', '/bit/speed'} <= set(static)
    assert len(rr.chunk.RrdReader(path).blueprints()) == 1


def test_series_values_and_sim_time(tmp_path):
    path = tmp_path / 'live.rrd'
    _, events, info = record(path, duration=2.0)
    samples = [e.sample for e in events if isinstance(e, Published)]
    times, values = column(path, '/bit/speed', 'Scalars:scalars')
    np.testing.assert_array_equal(times, [round(s.time * 1e9) for s in samples])
    np.testing.assert_array_equal(np.concatenate(values), [s.bit_speed for s in samples])
    _, hook = column(path, '/top_drive/hook_load', 'Scalars:scalars')
    np.testing.assert_array_equal(np.concatenate(hook), [s.hook_load for s in samples])
    # The 3D string: (f y, f z, -x) with the exaggeration factor of the label.
    f = exaggeration_for(info)
    assert f == 500.0
    lat_times, strips = column(path, '/scene/string', 'LineStrips3D:strips')
    first = next(s for s in samples if round(s.time * 1e9) == lat_times[0])
    points = np.array(strips[0][0])
    np.testing.assert_allclose(points[:, 0], f * first.lateral_y, rtol=1e-6)
    np.testing.assert_allclose(points[:, 2], -info.node_x, rtol=1e-6)
    _, labels = column(path, '/scene/string', 'LineStrips3D:labels')
    assert labels[0] == ['lateral x500']
    # Every lateral sample is one row of the string and of its contact points, in order.
    lateral = [s for s in samples if round(s.time * 1e9) in set(lat_times)]
    assert len(lateral) == len(lat_times) == len(strips)
    contact_times, contacts = column(path, '/scene/contacts', 'Points3D:positions')
    np.testing.assert_array_equal(contact_times, lat_times)
    for sample, strip, touching in zip(lateral, strips, contacts, strict=True):
        np.testing.assert_allclose(np.array(strip[0])[:, 1], f * sample.lateral_z, rtol=1e-6)
        expected = np.column_stack([f * sample.lateral_y, f * sample.lateral_z, -info.node_x])
        np.testing.assert_allclose(
            np.array(touching).reshape(-1, 3), expected[sample.contact], rtol=1e-6
        )


def test_nice_factor():
    assert [nice_factor(v) for v in (0.3, 1.0, 3.0, 533.3, 999.0, 1000.0, 2.1e4)] == [
        1.0,
        1.0,
        2.0,
        500.0,
        500.0,
        1000.0,
        2.0e4,
    ]


def test_full_disk_sets_error_without_raising_and_a_bad_path_is_refused(tmp_path):
    info = syn.run_info()
    sink = RerunSink('save', Path('/dev/full'), overwrite=True)
    sink.start(info)
    play([sink], syn.stream(info, 1.0))
    sink.close()
    sink.close()
    assert sink.error is not None
    with pytest.raises(FileNotFoundError):
        RerunSink('save', tmp_path / 'missing' / 'x.rrd').start(info)
    with pytest.raises(ValueError, match='mode'):
        RerunSink('bogus')
    with pytest.raises(ValueError, match='path'):
        RerunSink('save')


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def test_connect_mode_streams_to_a_running_server(tmp_path):
    """A rerun server on 127.0.0.1 saving what it receives; the sink connects to it."""
    port, out = free_port(), tmp_path / 'served.rrd'
    server = subprocess.Popen(
        rerun_cli() + ['--bind', '127.0.0.1', '--port', str(port), '--save', str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            with socket.socket() as s:
                if s.connect_ex(('127.0.0.1', port)) == 0:
                    break
            time.sleep(0.2)
        info = syn.run_info()
        events = list(syn.stream(info, 2.0))
        sink = RerunSink('connect', addr=f'rerun+http://127.0.0.1:{port}/proxy')
        sink.start(info)
        play([sink], events)
        sink.close()
        assert sink.error is None
        time.sleep(1.0)
    finally:
        os.killpg(server.pid, 15)
        server.wait(timeout=30)
    temporal, _ = entity_rows(out)
    assert temporal['/bit/speed'] == sum(isinstance(e, Published) for e in events)
    assert temporal == Counter({f'/{k}': v for k, v in sink.rows.items()})


def test_spawn_without_a_display_sets_error(tmp_path, monkeypatch):
    """The spawned viewer cannot open a window: the sink reports it and does not raise."""
    for name in ('DISPLAY', 'WAYLAND_DISPLAY', 'WAYLAND_SOCKET'):
        monkeypatch.delenv(name, raising=False)
    info = syn.run_info()
    sink = RerunSink('spawn', port=free_port())
    sink.start(info)
    play([sink], syn.stream(info, 0.5))
    sink.close()
    assert sink.error is not None and 'viewer' in sink.error


def test_rerun_is_imported_only_when_used(tmp_path, monkeypatch):
    root = Path(__file__).resolve().parents[3]
    code = (
        'import sys\n'
        'import drillstring_ros.recorders.rerun.sink as m\n'
        'sink = m.RerunSink("save", "x.rrd")\n'
        'assert "rerun" not in sys.modules, "imported at module load"\n'
    )
    env = dict(os.environ, PYTHONPATH=str(root))
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    monkeypatch.setitem(sys.modules, 'rerun', None)  # as if rerun-sdk were not installed
    with pytest.raises(ImportError):
        RerunSink('save', tmp_path / 'x.rrd').start(syn.run_info())


FAILED_STARTS = textwrap.dedent(
    """
    import sys
    import synthetic as syn
    from drillstring_ros.recorders.rerun.sink import RerunSink

    sink = RerunSink('connect', addr='not a url')
    sink.start(syn.run_info())
    sink.close()
    print(sink.error is not None, flush=True)
    sink = RerunSink('save', sys.argv[1])
    try:
        sink.start(syn.run_info())
    except OSError as exc:
        print(type(exc).__name__, flush=True)
    sink.close()
    """
)


def test_a_failed_start_leaves_no_rerun_warning(tmp_path):
    """rerun warns 'Dropping data in MemorySink' when a stream that buffered data is dropped:
    nothing is sent before the output is connected."""
    env = dict(
        os.environ,
        PYTHONPATH=str(Path(__file__).resolve().parents[2])
        + os.pathsep
        + os.environ.get('PYTHONPATH', ''),
    )
    for name in ('DISPLAY', 'WAYLAND_DISPLAY', 'WAYLAND_SOCKET'):
        env.pop(name, None)
    out = subprocess.run(
        [sys.executable, '-c', FAILED_STARTS, str(tmp_path / 'missing' / 'x.rrd')],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['True', 'FileNotFoundError']
    assert 'MemorySink' not in out.stderr and 'WARN' not in out.stderr, out.stderr
