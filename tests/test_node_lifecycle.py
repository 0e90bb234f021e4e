"""The node's life as a process: signals, duration, startup errors, pace and speed."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')

from mcap.reader import make_reader  # noqa: E402
from node_harness import CFG, PARAMS_FILE, SimProcess, node_with_peer, sim_command  # noqa: E402


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_signal_shuts_down_cleanly_within_two_seconds(
    signum, tmp_path, ros_env, installed_package
):
    path = tmp_path / 'run.mcap'
    sim = SimProcess(
        sim_command(installed_package), ros_env, 'real_time_factor:=1.0', f'mcap_path:={path}'
    )
    try:
        assert sim.wait_log('stepping', 120.0), ''.join(sim.stderr)
        time.sleep(1.5)
        t0 = time.monotonic()
        sim.proc.send_signal(signum)
        code, out, err = sim.finish(timeout=10.0)
        elapsed = time.monotonic() - t0
    finally:
        sim.kill()
    print(f'{signal.Signals(signum).name}: exit {code} after {elapsed:.3f} s')
    assert code == 0, err
    assert elapsed < 2.0
    assert 'Traceback' not in err and 'Traceback' not in out
    assert 'summary' in out and str(path) in out
    # the recording is finalized: the summary section of the MCAP reader we did not write
    with path.open('rb') as f:
        summary = make_reader(f).get_summary()
    counts = {
        summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()
    }
    simulated = float(out.split(' s simulated')[0].split()[-1])
    assert counts['/bit/state'] >= 100 * simulated
    assert summary.statistics.message_end_time == pytest.approx(simulated * 1e9, abs=2e7)


def offline_speed(duration: float) -> tuple[float, float]:
    """Simulated s per wall s and per CPU s of the simulator alone, as ``drillstring simulate``
    runs it (the same loop as the node's stepping thread, without ROS)."""
    from drillstring_ros.runs import run_offline, single_thread_blas
    from drillstring_ros.simulator import Simulator

    single_thread_blas()  # as the node does
    sim = Simulator(CFG)
    sim.step(0.01)  # JIT compilation and caches, also left out by the node
    cpu = time.thread_time()
    rtf = run_offline(sim, duration)['real_time_factor']
    return rtf, duration / (time.thread_time() - cpu)


def test_free_running_speed_close_to_the_offline_simulator(ros_env, installed_package):
    """Interleaved pairs (node run, offline run). The wall-clock figures of this shared virtual
    machine drift by +-15 % between identical runs (host steal), so the assert is on CPU time
    of the stepping thread (simulated s per CPU s, the node's own figure), median of the pairs;
    the wall-clock real-time factors are printed beside it."""
    duration = 40.0  # s: at 20-30x real time a shorter run is mostly start-up noise
    rows = []
    for _ in range(5):
        rtf, per_cpu = offline_speed(duration)
        sim = SimProcess(
            sim_command(installed_package), ros_env, f'duration:={duration}', 'real_time_factor:=0'
        )
        code, out, err = sim.finish(timeout=300.0)
        assert code == 0, err
        node_rtf = float(out.split('real-time factor')[1].split()[0])
        node_cpu = float(out.split('per CPU s of the stepping thread:')[1].split()[0])
        rows.append((node_rtf / rtf, node_cpu / per_cpu))
    wall = sorted(r[0] for r in rows)[len(rows) // 2]
    cpu = sorted(r[1] for r in rows)[len(rows) // 2]
    print(f'node / offline speed, median of {len(rows)} pairs: wall {wall:.3f}, CPU {cpu:.3f}')
    assert cpu >= 0.8


def test_real_time_factor_one_held_over_thirty_seconds(ros_env, installed_package):
    params = ('real_time_factor:=1.0', 'lateral_rate:=10.0')
    with node_with_peer(sim_command(installed_package), ros_env, *params) as (sim, peer):
        assert peer.wait_until(lambda: len(peer.clock) > 200, 120.0), ''.join(sim.stderr)
        with peer.lock:
            wall0, clock0 = peer.clock[-1]
        time.sleep(30.0)
        with peer.lock:
            wall1, clock1 = peer.clock[-1]
        achieved = (clock1 - clock0) / (wall1 - wall0)
        reported = float(peer.diagnostic('real_time_factor_achieved'))
        overruns = peer.diagnostic('pace_overruns')
    print(
        f'real-time factor over {wall1 - wall0:.1f} s: {achieved:.4f} '
        f'(node: {reported:.4f}, {overruns} pace overruns)'
    )
    assert abs(achieved - 1.0) < 0.03
    # the node's own figure covers its last diagnostics window (about 1 s), where a catch-up
    # after a stall of the loaded machine shows: a looser bound than the 30 s one
    assert abs(reported - 1.0) < 0.15


def test_duration_stops_with_a_summary_and_startup_errors_are_one_line(ros_env, installed_package):
    env, command = ros_env, sim_command(installed_package)
    sim = SimProcess(command, env, 'duration:=1.5', 'real_time_factor:=0', params_file=PARAMS_FILE)
    code, out, err = sim.finish(timeout=120.0)
    assert code == 0, err
    for text in ('1.500 s simulated', 'mean ROP', 'mean WOB', 'bit speed', 'real-time factor'):
        assert text in out
    startup_errors = [
        ('delta:=0.9', 'delta'),
        ('rerun:=sideways', 'rerun'),
        ('duration:=soon', 'duration'),
        ('config_file:=/nonexistent/cfg.yaml', '/nonexistent/cfg.yaml'),
        ('mcap_path:=/nonexistent/run.mcap', '/nonexistent/run.mcap'),
    ]
    for param, word in startup_errors:
        code, out, err = SimProcess(command, env, param).finish(timeout=60.0)
        assert code == 2, (param, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and word in lines[0] and 'Traceback' not in err, (param, err)


def test_solver_failure_finalizes_the_recording_and_exits_nonzero(
    tmp_path, ros_env, installed_package
):
    config = tmp_path / 'stiff.yaml'
    config.write_text('integrator: {max_iterations: 1, tolerance: 1.0e-14}\n')
    path = tmp_path / 'failed.mcap'
    sim = SimProcess(
        sim_command(installed_package),
        ros_env,
        f'config_file:={config}',
        f'mcap_path:={path}',
        'duration:=2.0',
    )
    code, out, err = sim.finish(timeout=120.0)
    assert code == 1
    assert 'stopped by: solver error' in out and 'did not converge' in err
    assert 'Traceback' not in err
    with path.open('rb') as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count > 0


def test_ros2_run_executable_with_the_installed_params_file(ros_env, monkeypatch):
    """What ``ros2 run drillstring_ros sim`` executes: <prefix>/lib/drillstring_ros/sim."""
    from ament_index_python.packages import get_package_prefix

    monkeypatch.setenv('AMENT_PREFIX_PATH', ros_env['AMENT_PREFIX_PATH'])
    prefix = Path(get_package_prefix('drillstring_ros'))
    exe = prefix / 'lib' / 'drillstring_ros' / 'sim'
    params = prefix / 'share' / 'drillstring_ros' / 'config' / 'sim.yaml'
    assert exe.is_file() and params.is_file()
    sim = SimProcess(
        [str(exe)], ros_env, 'duration:=0.5', 'real_time_factor:=0', params_file=params
    )
    code, out, err = sim.finish(timeout=120.0)
    assert code == 0, err
    assert '0.500 s simulated' in out
