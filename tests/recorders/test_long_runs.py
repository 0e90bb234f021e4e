"""Recorders over long runs: what they keep in memory until close stays small per chunk."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import textwrap
import tracemalloc
from pathlib import Path

import pytest

pytest.importorskip('mcap')

import synthetic as syn  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap.writer import CompressionType, Writer  # noqa: E402

from drillstring_ros.recorders.mcap.index import pack_chunk_indexes  # noqa: E402
from drillstring_ros.recorders.mcap.sink import McapSink  # noqa: E402
from drillstring_ros.stream import play  # noqa: E402

CHANNELS = 6  # as many as the node's recordings have topics per chunk


def write_mcap(packed: bool, chunks: int) -> bytes:
    """An MCAP of ``chunks`` chunks of one message per channel, written by mcap's Writer."""
    out = io.BytesIO()
    writer = Writer(out, compression=CompressionType.NONE)
    if packed:
        pack_chunk_indexes(writer)
    writer.start(profile='ros2', library='test')
    schema = writer.register_schema('s', 'ros2msg', b'float64 x')
    ids = [writer.register_channel(f'/t{c}', 'cdr', schema) for c in range(CHANNELS)]
    for k in range(chunks):
        for channel in ids:
            writer.add_message(channel, k * 10_000_000, bytes(16), k * 10_000_000)
        writer.flush()
    writer.finish()
    return out.getvalue()


def test_packed_chunk_indexes_write_the_same_file():
    """The summary from encoded chunk indexes is byte for byte the one of mcap's own list."""
    plain, packed = write_mcap(False, 50), write_mcap(True, 50)
    assert packed == plain
    summary = make_reader(io.BytesIO(packed)).get_summary()
    assert len(summary.chunk_indexes) == 50
    assert sorted(summary.chunk_indexes[0].message_index_offsets) == list(range(1, 7))


def test_packed_chunk_indexes_need_an_empty_writer_list():
    writer = Writer(io.BytesIO())
    pack_chunk_indexes(writer)
    with pytest.raises(TypeError):
        pack_chunk_indexes(writer)  # already replaced
    with pytest.raises(TypeError):
        pack_chunk_indexes(object())


def test_mcap_recorder_keeps_about_a_record_per_chunk(tmp_path):
    """A flush after every sample (flush_interval 0) ends a chunk each time: the memory the
    recorder keeps grows by the encoded chunk index only (mcap's ChunkIndex objects took
    about 0.9 kB with six channels, 0.57 kB with three)."""
    sink = McapSink(tmp_path / 'run.mcap', flush_interval=0.0)
    info = syn.run_info()
    sink.start(info)
    events = list(syn.stream(info, 30.0))
    play([sink], events[:200])
    tracemalloc.start()
    try:
        before, chunks = tracemalloc.get_traced_memory()[0], len(sink.chunk_indexes)
        play([sink], events[200:])
        grown = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    chunks = len(sink.chunk_indexes) - chunks
    sink.close()
    assert sink.error is None
    assert chunks > 2000
    assert sink.chunk_indexes.nbytes <= 150 * len(sink.chunk_indexes)
    assert grown < 200 * chunks, f'{grown / chunks:.0f} B per chunk'
    with open(tmp_path / 'run.mcap', 'rb') as f:
        assert len(make_reader(f).get_summary().chunk_indexes) == len(sink.chunk_indexes)


SENDS = textwrap.dedent(
    """
    import sys
    import synthetic as syn
    from drillstring_ros.recorders.sinks import open_sinks
    from drillstring_ros.recorders.rerun.sink import RerunSink
    from drillstring_ros.stream import play

    def rss_kb():
        for line in open('/proc/self/status'):
            if line.startswith('VmRSS:'):
                return int(line.split()[1])

    [opened] = open_sinks(syn.run_info(), rerun='save', rrd_path=sys.argv[1] + '.node.rrd')
    footer = opened.sink.sink.footer
    opened.sink.close()
    # The node's recorder, sending every 10 samples: about 15 chunks per send.
    sink = RerunSink('save', sys.argv[1], footer=footer, batch=10, flush_interval=1e9)
    info = syn.run_info()
    sink.start(info)
    events = list(syn.stream(info, 60.0))
    play([sink], events[:1000])
    before = rss_kb()
    play([sink], events[1000:])
    grown = rss_kb() - before
    sink.close()
    print(footer, sink.error, grown)
    """
)


def python(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    """This Python run with ``args`` in ``env``, its output captured."""
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, env=env, timeout=300
    )


def test_node_rrd_without_footer_keeps_memory_flat(tmp_path):
    """The node's .rrd (open_sinks' default) has no footer: 500 sends of about 15 chunks grow
    the process by less than 2 MB (0.6 MB measured; 11.6 MB with the footer, whose manifest
    takes 1.5 kB per chunk); rerun says nothing about it, and its verifier reads the file
    without footer check."""
    pytest.importorskip('rerun')
    rrd = tmp_path / 'long.rrd'
    env = dict(
        os.environ,
        HOME=str(tmp_path),
        XDG_CONFIG_HOME=str(tmp_path / '.config'),
        PYTHONPATH=str(Path(__file__).resolve().parents[1]),
    )
    env.pop('RUST_LOG', None)
    out = python(env, '-c', SENDS, str(rrd))
    assert out.returncode == 0, out.stderr
    footer, error, grown_kb = out.stdout.split()
    assert (footer, error) == ('False', 'None')
    assert int(grown_kb) < 2048, f'grew {grown_kb} kB'
    assert 'WARN' not in out.stderr, out.stderr
    verify = python(env, '-m', 'rerun', 'rrd', 'verify', '--check-footers', 'false', str(rrd))
    assert verify.returncode == 0, verify.stdout + verify.stderr
