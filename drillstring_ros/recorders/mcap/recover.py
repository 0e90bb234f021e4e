"""A complete MCAP file from one whose writer was killed (no summary, no footer).

A recorder flushes whole chunks (each with the schemas and channels it needs before it), so a
killed process leaves a file whose every complete record is readable in order; mcap's seeking
reader (``make_reader``) still refuses it, as it starts from the footer. :func:`recover` reads
the records in order with mcap's own stream reader until the first one that is cut off or
damaged, and writes them with mcap's writer into a new file with chunk indexes, statistics,
summary and footer (as ``mcap recover`` and ``ros2 bag reindex`` do). It streams: memory is
one chunk, whatever the file's length.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from drillstring_ros.recorders.mcap.source import TRUNCATION
from drillstring_ros.recorders.output import OutputFile


@dataclass(frozen=True)
class Recovered:
    """What :func:`recover` kept: ``messages`` of ``channels``, their last log time (ns),
    whether the input had all its data (``complete``: its data end was read; a cut in the
    summary loses nothing) and why reading stopped."""

    messages: int
    channels: int
    end_time: int
    complete: bool
    stopped: str


def recover(source: str | Path, target: str | Path, overwrite: bool = False) -> Recovered:
    """Write the readable records of the MCAP file ``source`` into a complete MCAP file
    ``target`` (refused when it exists, unless ``overwrite``; never ``source`` itself).
    OSError when a file cannot be read or written, ValueError when ``source`` is no MCAP."""
    source, target = Path(source), Path(target)
    if target.absolute() == source.absolute():
        raise ValueError(f'{target}: the output must be another file than the input')
    with source.open('rb') as stream:
        reader = StreamReader(stream, validate_crcs=True)
        records = reader.records
        try:
            first = next(records)
        except McapError:
            raise ValueError(f'{source}: not an MCAP file') from None
        output = OutputFile(target, overwrite)
        output.open()
        written = False
        try:
            output.truncate()
            with open(output.fd, 'wb', closefd=False) as out:
                writer = Writer(out)
                result = _copy(first, records, writer)
                writer.finish()
            written = True
        finally:
            output.release(used=written)  # a failed output is not left behind
    return result


def _copy(first, records, writer: Writer) -> Recovered:
    """Copy records to ``writer`` (started from the first one, the header) until the data
    end or the first record that cannot be read."""
    writer.start(profile=getattr(first, 'profile', ''), library=getattr(first, 'library', ''))
    schemas: dict[int, int] = {}
    channels: dict[int, int] = {}
    messages, end_time, complete, stopped = 0, 0, False, 'the end of the data'
    try:
        for record in records:
            if isinstance(record, Schema) and record.id not in schemas:
                schemas[record.id] = writer.register_schema(
                    record.name, record.encoding, record.data
                )
            elif isinstance(record, Channel) and record.id not in channels:
                channels[record.id] = writer.register_channel(
                    record.topic,
                    record.message_encoding,
                    schemas.get(record.schema_id, 0),
                    dict(record.metadata),
                )
            elif isinstance(record, Message) and record.channel_id in channels:
                writer.add_message(
                    channels[record.channel_id],
                    record.log_time,
                    record.data,
                    record.publish_time,
                    record.sequence,
                )
                messages += 1
                end_time = max(end_time, record.log_time)
            elif isinstance(record, Metadata):
                writer.add_metadata(record.name, dict(record.metadata))
            elif isinstance(record, DataEnd | Footer):
                complete = True
                break
    except TRUNCATION as exc:  # a record cut off by the kill
        stopped = f'a damaged or cut-off record ({type(exc).__name__})'
    return Recovered(messages, len(channels), end_time, complete, stopped)
