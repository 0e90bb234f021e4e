"""Opening the recorders of a run (MCAP, rerun) from its settings, for the node and the CLI."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

from drillstring_ros.recorders.threaded import ThreadedSink
from drillstring_ros.stream import RunInfo, Sink


class SinkError(Exception):
    """A recorder cannot start; the message is one line naming the recorder and its target."""


class OpenSink(NamedTuple):
    """A started recorder: ``kind`` ('mcap' or 'rerun'), ``where`` it writes, the sink (on a
    writer thread of its own, see ``recorders.threaded``)."""

    kind: str
    where: str
    sink: Sink


def open_sinks(
    info: RunInfo,
    mcap_path: str = '',
    rerun: str = 'off',
    rrd_path: str = '',
    rerun_addr: str = '',
    clock: bool = True,
    overwrite: bool = False,
    footer: bool = False,
) -> list[OpenSink]:
    """Start the recorders asked for ('' / 'off': none). ``rerun`` is off, save, spawn or
    connect; an existing output file is refused unless ``overwrite``; ``footer`` gives the
    .rrd a footer (a run of bounded length: rerun holds the footer in memory until close).

    Every recorder is opened (checked and locked, see ``recorders.output``) before any is
    started, so a refusal leaves every existing file untouched; SinkError (one line) when one
    cannot open or start, the others are then closed. Each writes on a thread of its own."""
    wanted = []
    if mcap_path:
        wanted.append(('mcap', str(Path(mcap_path).absolute())))
    if rerun != 'off':
        where = {
            'save': str(Path(rrd_path).absolute()) if rrd_path else '',
            'spawn': 'a new viewer',
            'connect': rerun_addr or 'the local viewer',
        }
        wanted.append(('rerun', where[rerun]))
    sinks: list[OpenSink] = []
    try:
        for kind, where in wanted:
            sink = ThreadedSink(
                _sink(
                    kind, mcap_path, rerun, rrd_path, rerun_addr, clock, overwrite, footer, where
                )
            )
            sinks.append(OpenSink(kind, where, sink))
            _attempt(kind, where, sink.open)
        for kind, where, sink in sinks:
            _attempt(kind, where, lambda sink=sink: sink.start(info))
            if sink.error:  # sinks record I/O failures instead of raising
                raise SinkError(f'{kind} recording to {where}: {sink.error}')
    except SinkError:
        for opened in sinks:
            opened.sink.close()
        raise
    return sinks


def recovery_hint(sinks: list[OpenSink]) -> str:
    """What to run on the MCAP recordings of ``sinks`` if the process is killed ('' if none)."""
    paths = [opened.where for opened in sinks if opened.kind == 'mcap']
    return ''.join(
        f'; if this process is killed, `drillstring recover {path}` makes its MCAP complete'
        for path in paths
    )


def _sink(
    kind: str,
    mcap_path: str,
    rerun: str,
    rrd_path: str,
    rerun_addr: str,
    clock: bool,
    overwrite: bool,
    footer: bool,
    where: str,
) -> Sink:
    """A recorder of ``kind``, not yet opened; SinkError when its package is missing."""
    try:
        if kind == 'mcap':
            from drillstring_ros.recorders.mcap.sink import McapSink

            return McapSink(mcap_path, clock=clock, overwrite=overwrite)
        from drillstring_ros.recorders.rerun.sink import RerunSink

        return RerunSink(
            rerun, rrd_path or None, rerun_addr or None, overwrite=overwrite, footer=footer
        )
    except ImportError as exc:
        raise SinkError(f'{kind} recording to {where}: needs {exc.name}: {exc}') from None


def _attempt(kind: str, where: str, action: Callable[[], None]) -> None:
    """Run ``action`` (open or start a sink); its failure as a one-line SinkError."""
    try:
        action()
    except (OSError, ValueError, RuntimeError) as exc:
        raise SinkError(f'{kind} recording to {where}: {exc}') from None
