"""The node's recordings when things go wrong, the node a process as a user runs it: killed by
SIGKILL at real time (what was lost, ``drillstring recover`` making the MCAP one that mcap's
seeking reader reads) and a full disk (a file-size limit) at any real-time factor."""

from __future__ import annotations

import resource
import signal
import subprocess
import time

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')
pytest.importorskip('rerun')

from mcap.reader import make_reader  # noqa: E402
from node_harness import Peer, SimProcess, sim_command  # noqa: E402

from drillstring_ros.recorders.output import EXIT_RECORDING  # noqa: E402
from drillstring_ros.recorders.rerun.loader import import_rerun  # noqa: E402

LOST_MAX = 1.0  # s of simulated (= wall, at real time) data a kill may cost


def rrd_end(path) -> float:
    """The last sim_time (s) of bit/speed in an .rrd read in order (rerun's own reader)."""
    rr = import_rerun()
    end = 0
    for chunk in rr.chunk.RrdReader(path).stream():
        if chunk.entity_path == '/bit/speed' and not chunk.is_static:
            batch = chunk.to_record_batch()
            times = batch.column(batch.schema.names.index('sim_time')).cast('int64')
            end = max(end, max(times.to_pylist()))
    return end * 1e-9


def test_sigkill_at_real_time_loses_under_a_second_and_recover_completes_the_mcap(
    tmp_path, ros_env, installed_package
):
    mcap, rrd = tmp_path / 'run.mcap', tmp_path / 'run.rrd'
    sim = SimProcess(
        sim_command(installed_package),
        ros_env,
        'real_time_factor:=1.0',
        f'mcap_path:={mcap}',
        'rerun:=save',
        f'rrd_path:={rrd}',
    )
    peer = Peer(ros_env)
    try:
        assert sim.wait_log('drillstring recover', 120.0), ''.join(sim.stderr)
        peer.wait_sim(4.0, timeout=120.0)
        time.sleep(0.37)  # between two flushes, wherever they fall
        published = peer.sim_time()
        sim.proc.send_signal(signal.SIGKILL)
        sim.proc.wait(timeout=30.0)
        time.sleep(0.2)
        published = max(published, peer.sim_time())  # what was in flight at the kill
    finally:
        peer.close()
        sim.kill()
    with mcap.open('rb') as f, pytest.raises(Exception):  # noqa: B017 (no footer)
        make_reader(f).get_summary()
    fixed = tmp_path / 'fixed.mcap'
    done = subprocess.run(
        [str(installed_package / 'bin/drillstring'), 'recover', str(mcap), '-o', str(fixed)],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    with fixed.open('rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        stamps = [m.log_time * 1e-9 for _, _, m in reader.iter_messages(topics=['/bit/state'])]
    assert {c.topic for c in summary.channels.values()} >= {'/bit/state', '/top_drive/state'}
    assert stamps == sorted(stamps) and len(stamps) == round(stamps[-1] * 100) + 1
    lost_mcap = published - stamps[-1]
    lost_rrd = published - rrd_end(rrd)
    print(f'published up to {published:.2f} s; lost: MCAP {lost_mcap:.2f} s, rrd {lost_rrd:.2f} s')
    assert 0.0 <= lost_mcap <= LOST_MAX
    assert 0.0 <= lost_rrd <= LOST_MAX


FILE_LIMIT = 300_000  # bytes: RLIMIT_FSIZE of the node, as a full disk


def limited() -> None:
    resource.setrlimit(resource.RLIMIT_FSIZE, (FILE_LIMIT, FILE_LIMIT))


@pytest.mark.parametrize('factor', [0.0, 4.0])
def test_a_full_disk_keeps_a_complete_readable_mcap_and_exits_4(
    factor, tmp_path, ros_env, installed_package
):
    mcap = tmp_path / 'run.mcap'
    argv = [
        *sim_command(installed_package),
        '--ros-args',
        '-p',
        'duration:=30.0',
        '-p',
        f'real_time_factor:={factor}',
        '-p',
        f'mcap_path:={mcap}',
    ]
    done = subprocess.run(
        argv,
        env=ros_env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        preexec_fn=limited,
    )
    assert done.returncode == EXIT_RECORDING, done.stdout + done.stderr
    assert 'File too large' in done.stdout + done.stderr
    with mcap.open('rb') as f:  # complete: summary and footer, read by mcap's seeking reader
        reader = make_reader(f)
        summary = reader.get_summary()
        stamps = [m.log_time for _, _, m in reader.iter_messages(topics=['/bit/state'])]
    assert mcap.stat().st_size <= FILE_LIMIT
    assert stamps == [round(i * 1e7) for i in range(len(stamps))]  # contiguous from 0
    kept = stamps[-1] * 1e-9
    print(f'real_time_factor {factor}: {kept:.2f} s of 30 s kept in {mcap.stat().st_size} bytes')
    assert kept >= 2.0
    assert summary.statistics.message_end_time >= stamps[-1]
