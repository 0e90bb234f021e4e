"""drillstring replay: an MCAP into rerun gives the same content as the live run that wrote it."""

from __future__ import annotations

import argparse
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip('mcap_ros2')
rr = pytest.importorskip('rerun')

import synthetic as syn  # noqa: E402
from test_rerun_recorder import column, entity_rows, expected_rows, rerun_cli  # noqa: E402

from drillstring_ros import cli  # noqa: E402
from drillstring_ros.commands import replay  # noqa: E402
from drillstring_ros.messages import schemas as sc  # noqa: E402
from drillstring_ros.recorders.mcap.sink import McapSink  # noqa: E402
from drillstring_ros.recorders.mcap.source import McapSource  # noqa: E402
from drillstring_ros.recorders.rerun.sink import RerunSink  # noqa: E402
from drillstring_ros.stream import Published, play  # noqa: E402

DURATION = 6.0


@pytest.fixture(autouse=True)
def rerun_home(tmp_path, monkeypatch):
    monkeypatch.setenv('HOME', str(tmp_path))
    monkeypatch.setenv('XDG_CONFIG_HOME', str(tmp_path / '.config'))


def components(path: Path) -> dict[str, set[str]]:
    """Component columns logged per entity (archetype and field)."""
    found: dict[str, set[str]] = {}
    for chunk in rr.chunk.RrdReader(path).stream():
        names = {n for n in chunk.to_record_batch().schema.names if ':' in n}
        found.setdefault(chunk.entity_path, set()).update(names)
    return found


def run_replay(*argv: str) -> int:
    parser = argparse.ArgumentParser()
    replay.add_arguments(parser)
    return replay.run(parser.parse_args(list(argv)))


def live_run(tmp_path: Path, chunk_size: int = 1 << 20):
    """The synthetic stream into both recorders at once, as the node does."""
    info = syn.run_info()
    events = list(syn.stream(info, DURATION))
    mcap, rrd = tmp_path / 'run.mcap', tmp_path / 'live.rrd'
    sinks = [McapSink(mcap, chunk_size=chunk_size), RerunSink('save', rrd)]
    for sink in sinks:
        sink.start(info)
    play(sinks, events)
    for sink in sinks:
        sink.close()
        assert sink.error is None
    return mcap, rrd, events, info


def test_replay_equals_the_live_run(tmp_path, capsys):
    mcap, live, events, info = live_run(tmp_path)
    out = tmp_path / 'replay.rrd'
    assert run_replay(str(mcap), '--rrd', str(out)) == 0
    assert 'replayed 600 samples' in capsys.readouterr().out
    verify = subprocess.run(
        rerun_cli() + ['rrd', 'verify', str(out)], capture_output=True, text=True, timeout=120
    )
    assert verify.returncode == 0, verify.stdout + verify.stderr
    live_rows, live_static = entity_rows(live)
    replay_rows, replay_static = entity_rows(out)
    assert replay_rows == live_rows == expected_rows(events)
    assert replay_static == live_static
    assert components(out) == components(live)
    for entity in ['/bit/speed', '/bit/tob', '/top_drive/setpoint', '/lateral/max_radial']:
        t_live, v_live = column(live, entity, 'Scalars:scalars')
        t_replay, v_replay = column(out, entity, 'Scalars:scalars')
        np.testing.assert_array_equal(t_live, t_replay)
        np.testing.assert_array_equal(np.concatenate(v_live), np.concatenate(v_replay))
    source = McapSource(mcap)
    assert source.complete and not source.truncated
    np.testing.assert_array_equal(source.info.node_x, info.node_x)
    np.testing.assert_array_equal(source.info.gap, info.gap)
    assert source.info.config == info.config


def test_replay_default_output_next_to_the_recording(tmp_path):
    mcap, _, _, _ = live_run(tmp_path)
    assert run_replay(str(mcap)) == 0
    temporal, _ = entity_rows(mcap.with_suffix('.rrd'))
    assert temporal['/bit/speed'] == round(DURATION * 100)


def test_replay_of_a_killed_recording(tmp_path):
    """No summary (recorder killed): replayed up to the last complete record."""
    mcap, _, _, _ = live_run(tmp_path, chunk_size=20_000)
    data = mcap.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[: len(data) * 2 // 3])
    source = McapSource(cut)
    assert not source.complete
    samples = sum(isinstance(e, Published) for e in source.events())
    assert source.truncated
    assert 0.3 * DURATION * 100 < samples < DURATION * 100
    out = tmp_path / 'cut.rrd'
    assert run_replay(str(cut), '--rrd', str(out)) == 0
    assert entity_rows(out)[0]['/bit/speed'] == samples


def test_replay_of_a_foreign_recording(tmp_path):
    """A bag written by mcap_ros2's own writer, without our metadata or setpoint channel."""
    from mcap_ros2.writer import Writer

    info = syn.run_info()
    path = tmp_path / 'foreign.mcap'
    samples = [e for e in syn.stream(info, 2.0) if isinstance(e, Published)]
    with path.open('wb') as f:
        writer = Writer(f)
        schemas = {
            t.name: writer.register_msgdef(t.msgtype, sc.schema_text(t.msgtype))
            for t in (sc.BIT_STATE, sc.TOP_DRIVE_STATE, sc.LATERAL)
        }
        for event in samples:
            s, ns = event.sample, round(event.sample.time * 1e9)
            stamp = {'sec': ns // 10**9, 'nanosec': ns % 10**9}
            head = {'stamp': stamp, 'frame_id': ''}
            writer.write_message(
                sc.BIT_STATE.name,
                schemas[sc.BIT_STATE.name],
                {
                    'header': head,
                    'speed': s.bit_speed,
                    'rop': s.rop,
                    'wob': s.wob,
                    'torque': s.torque,
                    'depth': s.depth,
                    'on_bottom': s.on_bottom,
                },
                log_time=ns,
            )
            writer.write_message(
                sc.TOP_DRIVE_STATE.name,
                schemas[sc.TOP_DRIVE_STATE.name],
                {
                    'header': head,
                    'speed': s.top_speed,
                    'torque': s.top_torque,
                    'hook_load': s.hook_load,
                },
                log_time=ns,
            )
            if event.lateral:
                writer.write_message(
                    sc.LATERAL.name,
                    schemas[sc.LATERAL.name],
                    {
                        'header': head,
                        'x': info.node_x.tolist(),
                        'y': s.lateral_y.tolist(),
                        'z': s.lateral_z.tolist(),
                        'radial': s.radial.tolist(),
                        'contact': s.contact.tolist(),
                    },
                    log_time=ns,
                )
        writer.finish()
    source = McapSource(path)
    np.testing.assert_array_equal(source.info.node_x, info.node_x)
    assert source.info.borehole_radius == pytest.approx(0.15)
    out = tmp_path / 'foreign.rrd'
    assert run_replay(str(path), '--rrd', str(out)) == 0
    temporal, _ = entity_rows(out)
    assert temporal['/bit/speed'] == len(samples)
    assert temporal['/scene/string'] == sum(e.lateral for e in samples)
    assert Counter(k for k in temporal if k.startswith('/events/commands')) == Counter()


def test_replay_rejects_a_file_that_is_not_mcap(tmp_path):
    bad = tmp_path / 'bad.mcap'
    bad.write_text('not a recording')
    with pytest.raises(ValueError, match='not an MCAP'):
        run_replay(str(bad))
    with pytest.raises(ValueError, match='no such'):
        run_replay(str(tmp_path / 'missing.mcap'))


SAMPLE = Path(__file__).resolve().parents[3] / 'recordings'


@pytest.mark.skipif(not (SAMPLE / 'sample.mcap').is_file(), reason='no shipped sample recording')
def test_shipped_sample_replays_as_its_rrd(tmp_path):
    """recordings/sample.mcap (a simulation) replays into the content of recordings/sample.rrd."""
    out = tmp_path / 'sample_replay.rrd'
    assert run_replay(str(SAMPLE / 'sample.mcap'), '--rrd', str(out)) == 0
    live_rows, live_static = entity_rows(SAMPLE / 'sample.rrd')
    replay_rows, replay_static = entity_rows(out)
    assert replay_rows == live_rows and replay_static == live_static
    from rosbags.rosbag2.storage_mcap import McapReader

    reader = McapReader(SAMPLE / 'sample.mcap')
    reader.open()
    counts = {c.topic: c.msgcount for c in reader.connections}
    reader.close()
    assert live_rows['/bit/speed'] == counts['/bit/state'] > 100
    assert live_rows['/scene/string'] == counts['/drillstring/lateral'] > 10
    t_live, v_live = column(SAMPLE / 'sample.rrd', '/bit/wob', 'Scalars:scalars')
    t_replay, v_replay = column(out, '/bit/wob', 'Scalars:scalars')
    np.testing.assert_array_equal(t_live, t_replay)
    np.testing.assert_array_equal(np.concatenate(v_live), np.concatenate(v_replay))


def test_drillstring_replay_command_line(tmp_path):
    """`drillstring replay` end to end: output file, exit codes, one-line errors."""
    import os
    import sys

    mcap, _, _, _ = live_run(tmp_path)
    root = Path(__file__).resolve().parents[3]
    env = dict(os.environ, PYTHONPATH=str(root) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    cmd = [sys.executable, '-m', 'drillstring_ros.cli', 'replay']
    out = tmp_path / 'cli.rrd'
    ok = subprocess.run(
        cmd + [str(mcap), '--rrd', str(out)], capture_output=True, text=True, env=env, timeout=300
    )
    assert ok.returncode == 0, ok.stderr
    assert entity_rows(out)[0]['/bit/speed'] == round(DURATION * 100)
    bad = tmp_path / 'bad.mcap'
    bad.write_text('nope')
    failed = subprocess.run(cmd + [str(bad)], capture_output=True, text=True, env=env, timeout=300)
    assert failed.returncode == 2
    assert failed.stderr.strip().count('\n') == 0
    assert 'not an MCAP file' in failed.stderr
    both = subprocess.run(
        cmd + [str(mcap), '--rrd', str(out), '--spawn'],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert both.returncode == 2 and 'not allowed with' in both.stderr


def test_replay_refuses_an_existing_output_unless_overwrite(tmp_path, capsys):
    mcap = live_run(tmp_path)[0]
    out = tmp_path / 'replay.rrd'
    out.write_bytes(b'keep me')
    assert cli.main(['replay', str(mcap), '--rrd', str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and str(out) in err and 'overwrite' in err
    assert out.read_bytes() == b'keep me'
    assert cli.main(['replay', str(mcap), '--rrd', str(out), '--overwrite']) == 0
    assert out.stat().st_size > 1000


def test_replay_without_rerun_is_one_line(tmp_path, capsys, monkeypatch):
    mcap = live_run(tmp_path)[0]
    monkeypatch.setitem(sys.modules, 'rerun', None)  # as if rerun-sdk were not installed
    assert cli.main(['replay', str(mcap), '--rrd', str(tmp_path / 'out.rrd')]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'rerun-sdk' in err, err
    assert not (tmp_path / 'out.rrd').exists()
