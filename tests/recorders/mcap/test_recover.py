"""drillstring recover: a cut-off MCAP (a killed writer) made complete, read back by mcap's own
seeking reader and by rosbags."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip('mcap')

import synthetic as syn  # noqa: E402
from mcap.reader import NonSeekingReader, make_reader  # noqa: E402
from rosbags.rosbag2.storage_mcap import McapReader  # noqa: E402

from drillstring_ros.cli import main  # noqa: E402
from drillstring_ros.recorders.mcap.recover import recover  # noqa: E402
from drillstring_ros.recorders.mcap.sink import McapSink  # noqa: E402
from drillstring_ros.stream import play  # noqa: E402


def recording(path: Path, duration: float = 4.0) -> Path:
    """The synthetic stream in an MCAP with small chunks (several flushes) and a summary."""
    info = syn.run_info()
    sink = McapSink(path, chunk_size=1 << 14)
    sink.start(info)
    play([sink], syn.stream(info, duration))
    sink.close()
    return path


def in_order(path: Path) -> list[tuple[str, int, bytes]]:
    """(topic, log time, data) of the messages read sequentially up to a cut-off tail."""
    found = []
    with path.open('rb') as f:
        try:
            for _, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
                found.append((channel.topic, message.log_time, message.data))
        except Exception:  # noqa: BLE001 (the cut-off tail)
            pass
    return found


def seeking(path: Path) -> list[tuple[str, int, bytes]]:
    """The same through mcap's seeking reader (the summary and chunk indexes)."""
    with path.open('rb') as f:
        reader = make_reader(f)
        return [
            (channel.topic, message.log_time, message.data)
            for _, channel, message in reader.iter_messages(log_time_order=False)
        ]


def summary_start(data: bytes) -> int:
    """The offset of a complete MCAP file's summary section, read from its footer record
    (opcode, length, summary_start, summary_offset_start, summary_crc; then the magic)."""
    footer = data[-8 - 29 :]
    return int.from_bytes(footer[9:17], 'little')


@pytest.mark.parametrize('keep', [0.3, 0.55, 0.8, 0.97, 0.995])
def test_a_cut_off_file_is_recovered_up_to_its_last_whole_chunk(tmp_path, keep):
    full = recording(tmp_path / 'full.mcap')
    data = full.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[: int(len(data) * keep)])
    with cut.open('rb') as f, pytest.raises(Exception):  # noqa: B017 (no footer)
        make_reader(f).get_summary()
    readable = in_order(cut)
    assert readable, 'the cut kept no whole chunk'
    out = tmp_path / 'fixed.mcap'
    result = recover(cut, out)
    if len(cut.read_bytes()) < summary_start(data):
        assert not result.complete and 'cut-off' in result.stopped
    else:  # cut in the summary: every message is there
        assert result.complete and readable == in_order(full)
    assert result.messages == len(readable)
    assert seeking(out) == readable
    with out.open('rb') as f:
        summary = make_reader(f).get_summary()
    assert sum(summary.statistics.channel_message_counts.values()) == len(readable)
    assert summary.statistics.message_end_time == max(t for _, t, _ in readable)
    assert {m.name for m in summary.metadata_indexes} >= {'drillstring'}
    reader = McapReader(out)  # rosbags, a second reader we did not write
    reader.open()
    try:
        assert sum(1 for _ in reader.messages(reader.connections)) == len(readable)
    finally:
        reader.close()


def test_a_complete_file_is_copied_whole(tmp_path):
    full = recording(tmp_path / 'full.mcap', duration=2.0)
    result = recover(full, tmp_path / 'copy.mcap')
    assert result.complete
    assert sorted(seeking(tmp_path / 'copy.mcap')) == sorted(seeking(full))


def test_the_command_line(tmp_path, capsys):
    full = recording(tmp_path / 'run.mcap', duration=2.0)
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    assert main(['recover', str(cut)]) == 0
    out = tmp_path / 'cut.recovered.mcap'
    assert f'written to {out}' in capsys.readouterr().out
    assert len(seeking(out)) == len(in_order(cut))
    assert main(['recover', str(cut)]) == 2  # the output exists
    assert 'exists' in capsys.readouterr().err
    assert main(['recover', str(cut), '-o', str(out), '--overwrite']) == 0
    assert main(['recover', str(cut), '-o', str(cut)]) == 2
    assert cut.stat().st_size == full.stat().st_size // 2  # the input is never touched
    text = tmp_path / 'notes.txt'
    text.write_text('secret: not an MCAP file\n')
    assert main(['recover', str(text), '-o', str(tmp_path / 'x.mcap')]) == 2
    err = capsys.readouterr().err
    assert 'not an MCAP file' in err and 'secret' not in err
    assert not (tmp_path / 'x.mcap').exists()
    assert main(['recover', str(tmp_path / 'missing.mcap')]) == 2
