"""The fork server of the local Monte Carlo workers: started once, as early as possible.

The workers fork from a server process that has imported the simulator stack once (about
0.6 s of imports here). ``start_server`` starts it and returns at once, so that a command that
starts it first overlaps those imports with its own start-up (configuration, modal basis).
"""

from __future__ import annotations

import os
from multiprocessing import forkserver, get_context
from multiprocessing.context import BaseContext

PRELOAD = ['drillstring_ros.dynamics.batch.rows']  # what every worker runs on


def start_server() -> BaseContext:
    """The fork server's context, the server started (once per process) with Python's safe
    path: it starts as ``python -c``, which would put the working directory first on its
    sys.path, so that a checkout's ``drillstring_ros`` (run from the repository root) would
    shadow the installed package in every worker."""
    ctx = get_context('forkserver')
    ctx.set_forkserver_preload(PRELOAD)
    before = os.environ.get('PYTHONSAFEPATH')
    os.environ['PYTHONSAFEPATH'] = '1'
    try:
        forkserver.ensure_running()
    finally:
        if before is None:
            del os.environ['PYTHONSAFEPATH']
        else:
            os.environ['PYTHONSAFEPATH'] = before
    return ctx
