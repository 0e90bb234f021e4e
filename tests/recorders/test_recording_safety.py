"""Recordings are never destroyed: existing outputs refused, one process per output, losses seen.

Both file recorders (MCAP and rerun 'save') go through recorders/output.py; every test runs on
both. The second process of the lock test is a real one, synchronised on its output lines.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip('mcap')
rr = pytest.importorskip('rerun')

import synthetic as syn  # noqa: E402

from drillstring_ros.recorders.mcap.sink import McapSink  # noqa: E402
from drillstring_ros.recorders.output import (  # noqa: E402
    EXIT_RECORDING,
    RecordingRefused,
    exit_code,
    failures,
)
from drillstring_ros.recorders.rerun.sink import RerunSink  # noqa: E402
from drillstring_ros.stream import play  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
OLD = b'an earlier recording that must survive\n'


@pytest.fixture(autouse=True)
def rerun_home(tmp_path, monkeypatch):
    """Keep rerun's config and analytics out of the real home."""
    monkeypatch.setenv('HOME', str(tmp_path))
    monkeypatch.setenv('XDG_CONFIG_HOME', str(tmp_path / '.config'))


def make(kind: str, path: Path, **kwargs):
    return McapSink(path, **kwargs) if kind == 'mcap' else RerunSink('save', path, **kwargs)


def env_with_tests() -> dict:
    return dict(
        os.environ, PYTHONPATH=str(ROOT / 'tests') + os.pathsep + os.environ.get('PYTHONPATH', '')
    )


KINDS = ['mcap', 'rrd']


@pytest.mark.parametrize('kind', KINDS)
def test_an_existing_file_is_refused_in_one_line_and_left_untouched(tmp_path, kind):
    path = tmp_path / f'run.{kind}'
    path.write_bytes(OLD)
    sink = make(kind, path)
    with pytest.raises(RecordingRefused) as refused:
        sink.start(syn.run_info())
    sink.close()
    message = str(refused.value)
    assert '\n' not in message and str(path) in message and 'overwrite' in message
    assert path.read_bytes() == OLD
    assert isinstance(refused.value, OSError)  # callers report OSError as bad input


@pytest.mark.parametrize('kind', KINDS)
def test_overwrite_replaces_an_existing_file(tmp_path, kind):
    path = tmp_path / f'run.{kind}'
    path.write_bytes(OLD)
    sink = make(kind, path, overwrite=True)
    info = syn.run_info()
    sink.start(info)
    play([sink], syn.stream(info, 1.0))
    sink.close()
    assert sink.error is None
    data = path.read_bytes()
    assert not data.startswith(OLD[:8]) and len(data) > 1000
    if kind == 'rrd':
        assert sum(c.num_rows for c in rr.chunk.RrdReader(path).stream()) > 100


HOLDER = textwrap.dedent(
    """
    import sys
    import synthetic as syn
    from drillstring_ros.recorders.mcap.sink import McapSink
    from drillstring_ros.recorders.rerun.sink import RerunSink

    path = sys.argv[2]
    sink = McapSink(path) if sys.argv[1] == 'mcap' else RerunSink('save', path)
    sink.start(syn.run_info())
    print('recording', flush=True)
    sys.stdin.read()  # until the test closes our stdin
    sink.close()
    print('closed', sink.error, flush=True)
    """
)


@pytest.mark.parametrize('kind', KINDS)
def test_a_second_process_on_the_same_path_is_refused_even_with_overwrite(tmp_path, kind):
    path = tmp_path / f'run.{kind}'
    holder = subprocess.Popen(
        [sys.executable, '-c', HOLDER, kind, str(path)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env=env_with_tests(),
    )
    try:
        assert holder.stdout.readline().strip() == 'recording'
        before = path.read_bytes()
        second = make(kind, path, overwrite=True)
        with pytest.raises(RecordingRefused, match='another process') as refused:
            second.open()
        second.close()
        assert '\n' not in str(refused.value) and str(path) in str(refused.value)
        # the refused open truncated nothing: what the holder had written is still there (the
        # holder's recorder may append meanwhile: rerun's file sink writes from a thread of
        # its own, seen to add bytes after `before` was read on a loaded machine)
        after = path.read_bytes()
        assert len(after) >= len(before) and after[: len(before)] == before
    finally:
        holder.stdin.close()
        tail = holder.stdout.read()
        holder.wait(timeout=60)
        holder.stdout.close()
    assert holder.returncode == 0 and tail.strip() == 'closed None'
    # Once the first process closed, the path can be taken over.
    third = make(kind, path, overwrite=True)
    third.open()
    third.close()


def test_a_refused_second_sink_leaves_the_existing_first_file_untouched(tmp_path):
    """Open every sink before starting any: the MCAP allowed to overwrite keeps its old bytes
    when the rerun output is refused."""
    mcap, rrd = tmp_path / 'run.mcap', tmp_path / 'run.rrd'
    mcap.write_bytes(OLD)
    rrd.write_bytes(OLD)
    sinks = [McapSink(mcap, overwrite=True), RerunSink('save', rrd)]
    with pytest.raises(RecordingRefused, match='run.rrd'):
        for sink in sinks:
            sink.open()
    for sink in sinks:
        sink.close()
    assert mcap.read_bytes() == OLD and rrd.read_bytes() == OLD
    # A new file created by open() for a run that never started is removed again.
    fresh = tmp_path / 'fresh.mcap'
    sinks = [McapSink(fresh), RerunSink('save', rrd)]
    with pytest.raises(RecordingRefused):
        for sink in sinks:
            sink.open()
    for sink in sinks:
        sink.close()
    assert not fresh.exists() and rrd.read_bytes() == OLD


FILLER = textwrap.dedent(
    """
    import os, resource, signal, sys
    import synthetic as syn
    from drillstring_ros.recorders.mcap.sink import McapSink
    from drillstring_ros.recorders.output import exit_code, failures
    from drillstring_ros.recorders.rerun.sink import RerunSink
    from drillstring_ros.stream import Published

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (150_000, 150_000))
    info = syn.run_info()
    path = sys.argv[2]
    if sys.argv[1] == 'mcap':
        sink = McapSink(path, chunk_size=16_000)
    else:
        sink = RerunSink('save', path, batch=100)
    sink.start(info)
    samples = 0
    for event in syn.stream(info, 60.0):
        if isinstance(event, Published):
            sink.write(event.sample, event.lateral)
            samples += 1
            if sink.error:
                break
    sink.close()
    print(samples, flush=True)
    print(failures([sink])[0] if failures([sink]) else '', flush=True)
    os._exit(exit_code([sink]))  # as the node: no interpreter teardown (see rerun_sink._FAILED)
    """
)


@pytest.mark.parametrize('kind', KINDS)
def test_disk_full_mid_run_is_reported_and_gives_the_recording_exit_code(tmp_path, kind):
    path = tmp_path / f'full.{kind}'
    out = subprocess.run(
        [sys.executable, '-c', FILLER, kind, str(path)],
        capture_output=True,
        text=True,
        env=env_with_tests(),
        timeout=300,
    )
    assert out.returncode == EXIT_RECORDING, out.stdout + out.stderr
    samples, error = out.stdout.splitlines()
    # Detected mid-run: well before the 6000 samples of the stream.
    assert 0 < int(samples) < 6000
    assert error and '\n' not in error
    assert path.stat().st_size <= 150_000


def test_exit_code_and_failures_of_healthy_and_failed_sinks(tmp_path):
    info = syn.run_info()
    good = McapSink(tmp_path / 'good.mcap')
    full = McapSink('/dev/full', overwrite=True)
    for sink in (good, full):
        sink.start(info)
    play([good, full], syn.stream(info, 1.0))
    for sink in (good, full):
        sink.close()
    assert failures([good]) == [] and exit_code([good]) == 0
    assert failures([good, full]) == [full.error] and exit_code([good, full]) == EXIT_RECORDING
    assert EXIT_RECORDING not in (0, 1, 2, 3)  # distinct from success, solver failure, bad input
