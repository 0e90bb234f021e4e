"""rerun imported with a log filter that drops its warning about an .rrd saved without footer.

An .rrd footer is a manifest of every chunk, which rerun keeps in memory until the recording is
closed: 1.5 to 1.8 kB per chunk; the node sends 60-odd chunks (entities) per send, every 0.5 s
at real time. The node's recordings have no end, so they are saved without footer;
rerun reads such an .rrd in order (``rerun rrd verify --check-footers false``), and
``rerun rrd optimize`` writes one with a footer. rerun reads its log filter (``RUST_LOG``,
default warn) once, when it is imported, and warns about the missing footer on every start
unless the filter says otherwise. The rerun SDK's allocator (mimalloc) keeps freed pages
resident for a while by default; at real time that kept the node growing by about 0.15 MB/min
(+8.9 MB in an hour); with ``MIMALLOC_PURGE_DELAY=0`` (pages returned at once, also read at
import) it stayed flat over 10 minutes (node 336 to 337 MB, no CPU cost seen).
"""

from __future__ import annotations

import os
import sys

QUIET_FILE_SINK = 're_log_encoding::rrd::file_sink=error'
PURGE_DELAY = 'MIMALLOC_PURGE_DELAY'  # ms mimalloc keeps freed pages before returning them


def import_rerun():
    """The rerun module; before its first import ``RUST_LOG`` gets QUIET_FILE_SINK (after
    rerun's default level, warn, when unset) and PURGE_DELAY is 0 unless set."""
    if 'rerun_bindings' not in sys.modules:
        os.environ.setdefault(PURGE_DELAY, '0')
        current = os.environ.get('RUST_LOG')
        if current is None:
            os.environ['RUST_LOG'] = f'warn,{QUIET_FILE_SINK}'
        elif 'file_sink' not in current:
            os.environ['RUST_LOG'] = f'{current},{QUIET_FILE_SINK}'
    import rerun

    return rerun
