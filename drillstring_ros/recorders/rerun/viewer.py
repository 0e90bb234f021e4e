"""A local rerun viewer for the recorder's ``spawn`` mode, started as a process of its own."""

from __future__ import annotations

import socket
import subprocess
import sys
import time


def spawn_viewer(port: int, timeout: float = 15.0, grace: float = 1.0) -> subprocess.Popen:
    """Start a rerun viewer listening on 127.0.0.1:port (detached from our stdin).

    Waits until it accepts connections and is still running ``grace`` s later; raises
    RuntimeError when it exits first (no display, port taken) or does not come up in time.
    """
    cmd = [sys.executable, '-m', 'rerun', '--bind', '127.0.0.1', '--port', str(port)]
    viewer = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + timeout
    while viewer.poll() is None and time.monotonic() < deadline:
        with socket.socket() as probe:
            if probe.connect_ex(('127.0.0.1', port)) == 0:
                break
        time.sleep(0.1)
    else:
        if viewer.poll() is None:
            raise RuntimeError(f'rerun viewer not listening on 127.0.0.1:{port} after {timeout} s')
    try:
        code = viewer.wait(grace)
    except subprocess.TimeoutExpired:
        return viewer
    raise RuntimeError(f'rerun viewer exited with code {code} (no display?)')
