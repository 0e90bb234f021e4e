"""The chunk indexes of an MCAP file in progress, kept as their encoded records.

A writer keeps one chunk index per chunk until it writes them in the summary at ``finish``.
``mcap``'s ``Writer`` keeps them as ``ChunkIndex`` objects, about 0.9 kB each with six
channels; the records themselves are 137 bytes. The recorder ends a chunk at every flush
(every 0.5 s of wall time), 7200 chunks per hour: 6.6 MB as objects, 1 MB as records.
:class:`PackedChunkIndexes` takes the writer's list's place and keeps the records only.
"""

from __future__ import annotations

from collections.abc import Iterator

from mcap.data_stream import RecordBuilder
from mcap.records import ChunkIndex


class EncodedRecords:
    """Records already encoded: ``write`` puts the bytes into a record builder."""

    def __init__(self, data: bytes) -> None:
        self.data = data

    def write(self, builder: RecordBuilder) -> None:
        """Append the encoded records to ``builder``."""
        builder.write(self.data)


class PackedChunkIndexes:
    """The chunk indexes appended by an MCAP writer, encoded as they arrive (the writer
    finishes a chunk index before it appends it). Iterating gives one object whose ``write``
    writes all of them, as the writer's summary does with each index in turn."""

    def __init__(self) -> None:
        self._records = bytearray()
        self._count = 0

    def append(self, index: ChunkIndex) -> None:
        """Encode one chunk index."""
        builder = RecordBuilder()
        index.write(builder)
        self._records += builder.end()
        self._count += 1

    def __len__(self) -> int:
        return self._count

    def __iter__(self) -> Iterator[EncodedRecords]:
        if self._count:
            yield EncodedRecords(bytes(self._records))

    @property
    def nbytes(self) -> int:
        """Bytes of the encoded records."""
        return len(self._records)


def pack_chunk_indexes(writer: object) -> PackedChunkIndexes:
    """Replace the chunk-index list of an ``mcap.writer.Writer`` (before its first chunk) by a
    :class:`PackedChunkIndexes`; returns it. Raises TypeError on a writer without that list."""
    name = '_Writer__chunk_indices'
    current = getattr(writer, name, None)
    if not isinstance(current, list) or current:
        raise TypeError(f'{type(writer).__name__} has no empty chunk-index list to replace')
    packed = PackedChunkIndexes()
    setattr(writer, name, packed)
    return packed
