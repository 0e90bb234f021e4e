"""A chunked MCAP writer whose per-message cost is two byte appends.

``mcap``'s own ``Writer`` builds a record object and several ``struct`` calls per message;
here a message is one precompiled header pack appended to the chunk in progress (a
``bytearray``) and its time and offset appended to its channel's index. The rest of the file
is written with ``mcap``'s record classes, so the layout is the one its reader expects: the
header, metadata records, chunks (the first one also holds the schemas and channels, so a
file without summary is readable sequentially), each followed by its message indexes, then at
``finish()`` the data end, the summary (schemas, channels, statistics, chunk and metadata
indexes, summary offsets), the footer and the closing magic.
"""

from __future__ import annotations

import os
import struct
import zlib
from collections import deque
from collections.abc import Callable
from typing import BinaryIO

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC

from drillstring_ros.recorders.mcap.index import PackedChunkIndexes

# Message record up to its data: opcode, length, channel, sequence, log and publish time.
_MESSAGE = struct.Struct('<BQHIQQ')
_MESSAGE_FIELDS = _MESSAGE.size - 9
# Message index record up to its entries: opcode, length, channel, entries byte length.
_INDEX = struct.Struct('<BQHI')
SALVAGE_CHUNK = 1 << 16  # bytes of the chunks a failed chunk is written again in
# The last chunks a writer can take back after a write failure, to make room for the summary.
RECENT_CHUNKS = 64


def compressor(name: str) -> Callable[[bytes], bytes]:
    """The chunk compression ``name`` ('zstd', 'lz4' or '' for none) as a function."""
    if name == 'zstd':
        import zstandard

        return zstandard.ZstdCompressor().compress
    if name == 'lz4':
        import lz4.frame

        return lz4.frame.compress
    if name == '':
        return bytes
    raise ValueError(f'unknown MCAP chunk compression {name!r}')


class ChunkWriter:
    """Writes an MCAP file to ``stream`` in chunks of about ``chunk_size`` bytes (before
    compression ``compression``: 'zstd', 'lz4' or '')."""

    def __init__(
        self, stream: BinaryIO, chunk_size: int = 1 << 20, compression: str = 'zstd'
    ) -> None:
        self._stream = stream
        self._chunk_size = chunk_size
        self._compression = compression
        self._compress = compressor(compression)
        self._chunk = bytearray()
        self._index: dict[int, list[int]] = {}  # channel -> [time, offset, time, offset, ...]
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self.chunk_indexes = PackedChunkIndexes()  # encoded as they come (a long run's memory)
        self._metadata_indexes: list[MetadataIndex] = []
        self.channel_counts: dict[int, int] = {}
        self.start_time = 0
        self.end_time = 0
        self.committed = 0  # file offset after the last record written whole
        self._reserving = False
        # the last chunks, not yet in chunk_indexes: (index, messages per channel, times before)
        self._recent: deque[tuple[ChunkIndex, dict[int, int], int, int]] = deque()

    @property
    def message_count(self) -> int:
        """Messages written so far (the chunk in progress included)."""
        return sum(self.channel_counts.values()) + sum(len(i) for i in self._index.values()) // 2

    def count(self, channel_id: int) -> int:
        """Messages of a channel written so far (the chunk in progress included)."""
        return self.channel_counts[channel_id] + len(self._index[channel_id]) // 2

    def start(self, profile: str, library: str) -> None:
        """The magic and the header record."""
        builder = RecordBuilder()
        Header(profile, library).write(builder)
        self._write(MCAP0_MAGIC + builder.end())

    def _write(self, data: bytes) -> None:
        """All of ``data`` (an unbuffered file may take part of it), then ``committed`` is the
        end of it: the offset up to which the file holds whole records."""
        self._put(data)
        end = self._stream.tell()
        if self._reserving:  # salvage: write only what leaves room for the summary after it
            self._put(bytes(self._summary_room()))
            self._truncate(end)
        self.committed = end

    def _put(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            view = view[self._stream.write(view) :]

    def _summary_room(self) -> int:
        """Bytes the summary, footer and the rosbag2 metadata may need, with a margin."""
        recent = 200 * len(self._recent)
        return self.chunk_indexes.nbytes + recent + sum(len(s.data) for s in self._schemas) + 16384

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """A schema (written with the next chunk); its id."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._chunk += _record(schema)
        return schema.id

    def register_channel(
        self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]
    ) -> int:
        """A channel (written with the next chunk); its id."""
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=metadata,
        )
        self._channels.append(channel)
        self._chunk += _record(channel)
        self._index[channel.id] = []
        self.channel_counts[channel.id] = 0
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A metadata record, written at once (after the chunks before it)."""
        self._write_chunk()
        offset = self._stream.tell()
        record = _record(Metadata(name=name, metadata=data))
        self._write(record)
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=len(record), name=name))

    def add_message(self, channel_id: int, ns: int, data: bytes) -> None:
        """A message of a channel, logged and published at ``ns``, sequence 0."""
        chunk = self._chunk
        index = self._index[channel_id]
        index.append(ns)
        index.append(len(chunk))
        chunk += _MESSAGE.pack(Opcode.MESSAGE, _MESSAGE_FIELDS + len(data), channel_id, 0, ns, ns)
        chunk += data
        if len(chunk) >= self._chunk_size:
            self._write_chunk()

    def flush(self) -> None:
        """Write the chunk in progress (if it holds messages) and flush the stream."""
        self._write_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """The last chunk, data end, summary, footer and magic (the stream stays open)."""
        self._write_chunk()
        builder = RecordBuilder()
        DataEnd(0).write(builder)
        self._write(builder.end())
        summary_start = self._stream.tell()
        groups = [
            (Opcode.SCHEMA, self._schemas),
            (Opcode.CHANNEL, self._channels),
            (Opcode.STATISTICS, [self._statistics()]),
            (Opcode.CHUNK_INDEX, [*self.chunk_indexes, *(r[0] for r in self._recent)]),
            (Opcode.ATTACHMENT_INDEX, []),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        offsets = []
        for opcode, records in groups:
            start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(opcode, summary_start + start, builder.count - start))
        offsets_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(
            struct.pack('<BQQQ', Opcode.FOOTER, 20, summary_start, offsets_start), crc
        )
        footer = _record(Footer(summary_start, offsets_start, crc))
        self._write(summary + footer + MCAP0_MAGIC)
        while self._recent:
            self.chunk_indexes.append(self._recent.popleft()[0])

    def _statistics(self) -> Statistics:
        return Statistics(
            message_count=sum(self.channel_counts.values()),
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=0,
            metadata_count=len(self._metadata_indexes),
            chunk_count=self.chunks,
            message_start_time=self.start_time,
            message_end_time=self.end_time,
            channel_message_counts=dict(self.channel_counts),
        )

    def _write_chunk(self) -> None:
        """The chunk in progress and its message indexes, if it holds messages."""
        used = {c: i for c, i in self._index.items() if i}
        if not used:
            return
        start = min(min(i[0::2]) for i in used.values())
        end = max(max(i[0::2]) for i in used.values())
        data = bytes(self._chunk)
        compressed = self._compress(data)
        chunk = _record(
            Chunk(
                message_start_time=start,
                message_end_time=end,
                uncompressed_size=len(data),
                uncompressed_crc=zlib.crc32(data),
                compression=self._compression,
                data=compressed,
            )
        )
        chunk_offset = self._stream.tell()
        index_offset = chunk_offset + len(chunk)
        indexes = bytearray()
        offsets = {}
        for channel, entries in used.items():
            offsets[channel] = index_offset + len(indexes)
            size = 8 * len(entries)
            indexes += _INDEX.pack(Opcode.MESSAGE_INDEX, 6 + size, channel, size)
            indexes += struct.pack(f'<{len(entries)}Q', *entries)
        self._write(chunk + indexes)
        # only a chunk written whole is counted and indexed (a failed one stays in progress)
        counts = {channel: len(entries) // 2 for channel, entries in used.items()}
        times = (self.start_time, self.end_time)
        self.start_time = min(self.start_time, start) if self.chunks else start
        self.end_time = max(self.end_time, end)
        for channel, entries in used.items():
            self.channel_counts[channel] += counts[channel]
            entries.clear()
        index = ChunkIndex(
            message_start_time=start,
            message_end_time=end,
            chunk_start_offset=chunk_offset,
            chunk_length=len(chunk),
            message_index_offsets=offsets,
            message_index_length=len(indexes),
            compression=self._compression,
            compressed_size=len(compressed),
            uncompressed_size=len(data),
        )
        self._recent.append((index, counts, *times))
        if len(self._recent) > RECENT_CHUNKS:
            self.chunk_indexes.append(self._recent.popleft()[0])
        self._chunk = bytearray()

    @property
    def chunks(self) -> int:
        """Chunks written whole so far."""
        return len(self.chunk_indexes) + len(self._recent)

    def drop_last_chunk(self) -> bool:
        """Take the last chunk written back out of the file (room for the summary after a
        write failure); False when none of the recent ones is left."""
        if not self._recent:
            return False
        index, counts, self.start_time, self.end_time = self._recent.pop()
        for channel, n in counts.items():
            self.channel_counts[channel] -= n
        offset = index.chunk_start_offset
        self._metadata_indexes = [m for m in self._metadata_indexes if m.offset < offset]
        self._truncate(offset)
        self.committed = offset
        return True

    def salvage(self, piece: int = SALVAGE_CHUNK) -> None:
        """After a failed write (disk full): cut the file back to its last whole record and
        write the chunk in progress again in chunks of about ``piece`` bytes as far as they
        fit with room for the summary after them, so that ``finish`` fits; at most what
        did not fit is lost. The stream must be an unbuffered regular file."""
        self._truncate(self.committed)
        chunk, pending = self._chunk, self._index
        entries = sorted(
            (offset, channel, ns)
            for channel, index in pending.items()
            for ns, offset in zip(index[0::2], index[1::2], strict=True)
        )
        prefix = entries[0][0] if entries else len(chunk)
        self._chunk = bytearray(chunk[:prefix])  # schemas and channels not yet written
        self._index = {channel: [] for channel in pending}
        size, self._chunk_size, self._reserving = self._chunk_size, piece, True
        try:
            ends = [offset for offset, _, _ in entries[1:]] + [len(chunk)]
            for (offset, channel, ns), stop in zip(entries, ends, strict=True):
                self.add_message(channel, ns, bytes(chunk[offset + _MESSAGE.size : stop]))
            self._write_chunk()
        except OSError:  # no room for more: the pieces written stay
            self._truncate(self.committed)
            self._chunk, self._index = bytearray(), {channel: [] for channel in pending}
        finally:
            self._chunk_size, self._reserving = size, False

    def _truncate(self, offset: int) -> None:
        """Cut the file back to ``offset``."""
        os.ftruncate(self._stream.fileno(), offset)
        self._stream.seek(offset)


def _record(record: object) -> bytes:
    """One record (an ``mcap.records`` instance) as bytes."""
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()
