"""The chunk writer against mcap's own Writer: same messages, summary and indexes, read back
by mcap's seeking and non-seeking readers (CRCs checked) and by rosbags."""

from __future__ import annotations

import io

import pytest

pytest.importorskip('mcap')
rosbags = pytest.importorskip('rosbags')

from mcap.reader import NonSeekingReader, make_reader  # noqa: E402
from mcap.writer import CompressionType, Writer  # noqa: E402
from rosbags.rosbag2.storage_mcap import McapReader  # noqa: E402

from drillstring_ros.recorders.mcap.writer import ChunkWriter  # noqa: E402

COMPRESSION = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4, '': CompressionType.NONE}


def messages(n: int = 3000) -> list[tuple[int, int, bytes]]:
    """(channel, ns, data): three channels of different sizes, one late (out of order)."""
    out = []
    for k in range(n):
        ns = 1_000_000_000 + 10_000_000 * k
        out.append((1, ns, k.to_bytes(4, 'little') * 7))
        out.append((2, ns, bytes([k % 251]) * (k % 13)))
        if k % 10 == 0:
            out.append((3, ns - 5_000_000, b'late' * (k % 40)))
    return out


def write(writer, stream, chunk_messages):
    writer.start(profile='ros2', library='test')
    schema = writer.register_schema('pkg/msg/A', 'ros2msg', b'float64 x')
    for topic in ('/a', '/b', '/c'):
        writer.register_channel(topic, 'cdr', schema, {'k': topic})
    writer.add_metadata('run', {'seed': '7'})
    for i, (channel, ns, data) in enumerate(chunk_messages):
        if isinstance(writer, ChunkWriter):
            writer.add_message(channel, ns, data)
        else:
            writer.add_message(channel, ns, data, ns)
        if i % 1000 == 999:
            writer.flush()
    writer.add_metadata('end', {'n': str(len(chunk_messages))})
    writer.finish()
    return stream.getvalue()


def read_all(data: bytes, reader_class=None, **kwargs):
    stream = io.BytesIO(data)
    reader = reader_class(stream) if reader_class else make_reader(stream, validate_crcs=True)
    return [
        (c.topic, m.log_time, m.publish_time, m.sequence, m.data, s.name)
        for s, c, m in reader.iter_messages(**kwargs)
    ]


@pytest.mark.parametrize('compression', ['zstd', 'lz4', ''])
def test_reads_back_as_mcaps_own_writer(compression, tmp_path):
    ours_stream, theirs_stream = io.BytesIO(), io.BytesIO()
    ours = write(ChunkWriter(ours_stream, 20_000, compression), ours_stream, messages())
    theirs = write(
        Writer(theirs_stream, chunk_size=20_000, compression=COMPRESSION[compression]),
        theirs_stream,
        messages(),
    )
    assert read_all(ours) == read_all(theirs)
    assert read_all(ours, log_time_order=False) == read_all(theirs, log_time_order=False)
    window = {'starting_at': 2_000_000_000, 'ending_before': 9_000_000_000, 'topics': ['/c']}
    assert read_all(ours, **window) == read_all(theirs, **window)
    assert len(read_all(ours, **window)) == 70
    sequential = read_all(ours, NonSeekingReader)
    assert sequential == read_all(theirs, NonSeekingReader)
    assert len(sequential) == len(messages())

    mine = make_reader(io.BytesIO(ours)).get_summary()
    reference = make_reader(io.BytesIO(theirs)).get_summary()
    assert mine.statistics.message_count == len(messages())
    for field in (
        'message_count',
        'channel_count',
        'schema_count',
        'metadata_count',
        'message_start_time',
        'message_end_time',
        'channel_message_counts',
    ):
        assert getattr(mine.statistics, field) == getattr(reference.statistics, field), field
    assert mine.statistics.chunk_count == len(mine.chunk_indexes) > 3
    assert {c.topic: c.metadata for c in mine.channels.values()} == {
        c.topic: c.metadata for c in reference.channels.values()
    }
    assert [(m.name, m.length) for m in mine.metadata_indexes] == [
        (m.name, m.length) for m in reference.metadata_indexes
    ]
    assert [m.metadata for m in make_reader(io.BytesIO(ours)).iter_metadata()] == [
        {'seed': '7'},
        {'n': str(len(messages()))},
    ]

    path = tmp_path / 'ours.mcap'
    path.write_bytes(ours)
    reader = McapReader(path)
    reader.open()
    try:
        read = [(c.topic, t, raw) for c, t, raw in reader.messages(reader.connections)]
    finally:
        reader.close()
    assert sorted(read) == sorted((t, lt, d) for t, lt, _, _, d, _ in read_all(ours))


def test_unflushed_file_reads_sequentially_up_to_the_last_chunk():
    stream = io.BytesIO()
    writer = ChunkWriter(stream, 1 << 20)
    writer.start(profile='ros2', library='test')
    channel = writer.register_channel('/a', 'cdr', writer.register_schema('A', 'ros2msg', b''), {})
    for k in range(100):
        writer.add_message(channel, k, b'x')
    writer.flush()
    writer.add_message(channel, 100, b'not flushed')
    found = []
    with pytest.raises(Exception):  # noqa: B017 (the tail: no data end, summary or footer)
        for _, _, message in NonSeekingReader(io.BytesIO(stream.getvalue())).iter_messages(
            log_time_order=False
        ):
            found.append(message.log_time)
    assert found == list(range(100))
    assert writer.count(channel) == writer.message_count == 101
