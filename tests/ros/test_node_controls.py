"""The controls testbed on the graph: WOB commands in, stick-slip metrics out, both recorded.

The node runs as its own process as fast as it can (real_time_factor 0); this test process
publishes ``drawworks/wob_cmd`` and reads ``drillstring/metrics``, ``bit/state`` and
/diagnostics; the MCAP is read back by rosbags, which builds its types from msg_defs/msg.
"""

from __future__ import annotations

import math
import signal
from itertools import pairwise
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')
pytest.importorskip('rosbags')

from msg_types import drillstring_typestore  # noqa: E402
from node_harness import CFG, Peer, SimProcess, sim_command  # noqa: E402
from rosbags.rosbag2.storage_mcap import McapReader  # noqa: E402

from drillstring_ros.analysis.metrics import default_window  # noqa: E402
from drillstring_ros.messages import schemas as sc  # noqa: E402
from drillstring_ros.stream import METRIC_FIELDS  # noqa: E402

WINDOW = default_window(CFG)  # s, two first torsional periods
WOB0 = CFG.operation.initial_wob  # N
TARGET = 150.0e3  # N
RAMP = (TARGET - WOB0) / CFG.operation.wob_rate  # s of simulated time at the rate limit
BAD = [math.nan, math.inf, -1.0, CFG.operation.max_wob + 1.0]


def read_back(path: Path) -> dict[str, list]:
    """(log time s, message) per topic, decoded by rosbags from the package's .msg files."""
    store = drillstring_typestore()
    reader = McapReader(path)
    reader.open()
    got: dict[str, list] = {}
    try:
        wanted = [c for c in reader.connections if c.topic in (sc.WOB_CMD.name, sc.METRICS.name)]
        for conn, ns, raw in reader.messages(wanted):
            got.setdefault(conn.topic, []).append(
                (ns * 1e-9, store.deserialize_cdr(raw, conn.msgtype))
            )
    finally:
        reader.close()
    return got


def test_wob_commands_move_the_mean_wob_and_metrics_are_published_and_recorded(
    tmp_path, ros_env, installed_package
):
    path = tmp_path / 'controls.mcap'
    sim = SimProcess(
        sim_command(installed_package), ros_env, 'real_time_factor:=0.0', f'mcap_path:={path}'
    )
    peer = Peer(ros_env)
    try:
        assert peer.wait_until(lambda: peer.wob_cmd.get_subscription_count() > 0, 120.0)
        # the paper case before any command: stick-slip, WOB at its initial value
        # (the metrics subscription may match after the first reports: wait for a full window)
        assert peer.wait_until(lambda: any(t >= WINDOW + 0.5 for t, _ in peer.metrics), 120.0), (
            ''.join(sim.stderr)
        )
        with peer.lock:
            full = [m for t, m in peer.metrics if t >= WINDOW + 0.5]
        for m in full:
            print(f'before: severity {m.severity:.3f}, mean WOB {m.mean_wob:.1f} N')
            assert m.window == pytest.approx(WINDOW, abs=0.02)
            assert m.severity > 0.1
            assert 0.0 <= m.stall_fraction <= 1.0
            assert m.mean_wob == pytest.approx(WOB0, rel=0.02)
            assert m.mean_rop > 0.0 and m.mean_surface_torque > 0.0 and m.mse > 0.0
        t_cmd = peer.sim_time()
        peer.send_wob(TARGET)
        for v in BAD:
            peer.send_wob(v)
        peer.wait_sim(t_cmd + 1.0 + RAMP + WINDOW + 1.0, timeout=120.0)
        n_diag = len(peer.diag)
        assert int(peer.diagnostic('wob_commands_accepted', after=n_diag, timeout=20.0)) == 1
        assert int(peer.diagnostic('wob_commands_rejected')) == len(BAD)
        t_end = peer.sim_time()
        with peer.lock:
            settled = [(t, m) for t, m in peer.metrics if t >= t_cmd + 1.0 + RAMP + WINDOW]
            received = list(peer.metrics)
            hook = [m.hook_load for t, m in peer.top if t >= t_cmd + 1.0 + RAMP]
            hook0 = [m.hook_load for t, m in peer.top if t <= t_cmd]
        assert settled, 'no metrics over a window after the ramp'
        for _, m in settled:
            print(f'after: severity {m.severity:.3f}, mean WOB {m.mean_wob:.1f} N')
            assert m.mean_wob == pytest.approx(TARGET, rel=0.03)
        # the static state moved by the WOB step: the hook carries 50 kN less
        assert hook and hook0
        assert hook0[-1] - hook[-1] == pytest.approx(TARGET - WOB0, rel=1e-6)
        assert any('wob_cmd' in line and 'rejected' in line for line in sim.stderr)
        sim.proc.send_signal(signal.SIGINT)
        code, out, err = sim.finish(timeout=60.0)
    finally:
        peer.close()
        sim.kill()
    assert code == 0, err
    assert 'WOB commands: 1 accepted, 4 rejected' in out
    got = read_back(path)
    commands = got[sc.WOB_CMD.name]
    # as received: the peer sends them with an empty header
    assert [(m.header.frame_id, m.header.stamp.sec) for _, m in commands] == [('', 0)] * (
        1 + len(BAD)
    )
    values = [m.wob for _, m in commands]
    assert values[0] == TARGET and math.isnan(values[1]) and values[2:] == BAD[1:]
    assert all(t_cmd - 1e-9 <= t <= t_end for t, _ in commands)
    # the recorded metrics are the published ones, once per simulated second
    recorded = {round(t, 6): m for t, m in got[sc.METRICS.name]}
    assert len(recorded) >= math.floor(t_end)
    for t, m in received:
        r = recorded[round(t, 6)]
        assert r.header.frame_id == sc.FRAME_STRING
        for field in METRIC_FIELDS:
            assert getattr(r, field) == getattr(m, field), field
    stamps = sorted(recorded)
    assert all(b - a == pytest.approx(1.0, abs=1e-6) for a, b in pairwise(stamps))
