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

import struct
import zlib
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
        self._stream.write(MCAP0_MAGIC + builder.end())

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
        self._stream.write(record)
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
        self._stream.write(builder.end())
        summary_start = self._stream.tell()
        groups = [
            (Opcode.SCHEMA, self._schemas),
            (Opcode.CHANNEL, self._channels),
            (Opcode.STATISTICS, [self._statistics()]),
            (Opcode.CHUNK_INDEX, self.chunk_indexes),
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
        self._stream.write(summary + footer + MCAP0_MAGIC)

    def _statistics(self) -> Statistics:
        return Statistics(
            message_count=sum(self.channel_counts.values()),
            schema_count=len(self._schemas),
            channel_count=len(self._channels),
            attachment_count=0,
            metadata_count=len(self._metadata_indexes),
            chunk_count=len(self.chunk_indexes),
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
        self.start_time = min(self.start_time, start) if self.chunk_indexes else start
        self.end_time = max(self.end_time, end)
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
            self.channel_counts[channel] += len(entries) // 2
            entries.clear()
        self._stream.write(chunk)
        self._stream.write(indexes)
        self.chunk_indexes.append(
            ChunkIndex(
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
        )
        self._chunk = bytearray()


def _record(record: object) -> bytes:
    """One record (an ``mcap.records`` instance) as bytes."""
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()
