"""rerun imported with a log filter that drops its warning about an .rrd saved without footer.

rerun reads its log filter (``RUST_LOG``, default warn) once, when it is imported; the recorder
saves without footer (see :mod:`~drillstring_ros.recorders.rerun_sink`) and rerun warns about
that on every start unless the filter says otherwise.
"""

from __future__ import annotations

import os
import sys

QUIET_FILE_SINK = 're_log_encoding::rrd::file_sink=error'


def import_rerun():
    """The rerun module; before its first import ``RUST_LOG`` gets QUIET_FILE_SINK (after
    rerun's default level, warn, when unset)."""
    if 'rerun_bindings' not in sys.modules:
        current = os.environ.get('RUST_LOG')
        if current is None:
            os.environ['RUST_LOG'] = f'warn,{QUIET_FILE_SINK}'
        elif 'file_sink' not in current:
            os.environ['RUST_LOG'] = f'{current},{QUIET_FILE_SINK}'
    import rerun

    return rerun
