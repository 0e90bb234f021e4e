"""``drillstring simulate`` and ``drillstring stickslip`` from the command line."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from drillstring_ros.config import load_config
from drillstring_ros.dynamics.bit.law import steady_state


def drillstring(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, '-m', 'drillstring_ros.cli', *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_simulate_json_summary(tmp_path):
    cfg = tmp_path / 'at.yaml'
    cfg.write_text(
        'physics: {lateral: false}\noperation: {initial_twist: true}\n'
        'damping: {alpha: 0.0, beta: 0.5}\n'
    )
    out = drillstring(
        'simulate', '--config', str(cfg), '--duration', '10', '--transient', '5', '--json'
    )
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    rop, _ = steady_state(load_config().bit_rock, 100e3, 5.215)
    assert summary['mean_rop'] == pytest.approx(rop, rel=1e-3)
    assert summary['mean_wob'] == pytest.approx(100e3, rel=1e-4)
    assert summary['bit_speed_min'] <= 5.215 <= summary['bit_speed_max']
    assert summary['stick_slip_severity'] < 0.005
    assert summary['samples'] == 500
    assert summary['real_time_factor'] > 0
    assert summary['depth'] == pytest.approx(10 * rop, rel=2e-2)


def test_simulate_human_summary_of_the_paper_case():
    out = drillstring('simulate', '--duration', '3')
    assert out.returncode == 0, out.stderr
    for word in ('mean ROP', 'mean WOB', 'bit speed range', 'real-time factor'):
        assert word in out.stdout


@pytest.mark.parametrize(
    ('args', 'message'),
    [
        (['simulate', '--duration', '-1'], 'outside'),
        (['simulate', '--duration', '0'], 'positive'),
        (['simulate', '--delta', '0.9'], 'uncertainty.delta'),
        (['simulate', '--rate', '1e6'], 'publish_rate'),
        (['simulate', '--rate', '1e-9'], 'publish_rate'),
        (['simulate', '--rate', 'nan'], 'finite'),
        (['simulate', '--rate', '300'], 'multiple of dt'),
        (['simulate', '--lateral-rate', '200'], 'exceeds publish_rate'),
        (['simulate', '--config', '/nonexistent.yaml'], 'nonexistent'),
        (['stickslip', '--wob', 'abc'], 'comma-separated'),
        (['stickslip', '--duration', '10', '--transient', '20'], 'transient < duration'),
        (['stickslip', '--transient', '-1'], 'transient < duration'),
    ],
)
def test_bad_input_gives_a_one_line_error(args, message):
    out = drillstring(*args)
    assert out.returncode == 2
    assert message in out.stderr
    assert 'Traceback' not in out.stderr


def test_an_existing_recording_is_kept_unless_overwrite(tmp_path):
    mcap, rrd = tmp_path / 'run.mcap', tmp_path / 'run.rrd'
    mcap.write_bytes(b'an earlier recording')
    out = drillstring('simulate', '--duration', '0.1', '--rrd', str(rrd), '--mcap', str(mcap))
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and str(mcap) in lines[0] and 'overwrite' in lines[0], out.stderr
    assert mcap.read_bytes() == b'an earlier recording' and not rrd.exists()
    args = ('simulate', '--duration', '0.1', '--mcap', str(mcap), '--overwrite')
    out = drillstring(*args)
    assert out.returncode == 0, out.stderr
    assert mcap.read_bytes()[:8] == b'\x89MCAP0\r\n'


def test_unknown_config_key_is_named(tmp_path):
    cfg = tmp_path / 'bad.yaml'
    cfg.write_text('fluid: {densty: 1000}\n')
    out = drillstring('simulate', '--config', str(cfg))
    assert out.returncode == 2
    assert 'fluid.densty' in out.stderr


def test_stickslip_map_files(tmp_path):
    out = drillstring(
        'stickslip',
        '--axial-torsional',
        '--wob',
        '50000,200000',
        '--speed',
        '5.215',
        '--duration',
        '30',
        '--transient',
        '15',
        '--workers',
        '1',
        '--out',
        str(tmp_path),
    )
    assert out.returncode == 0, out.stderr
    rows = (tmp_path / 'stick_slip_map.csv').read_text().splitlines()
    assert len(rows) == 3
    low, high = (dict(zip(rows[0].split(','), r.split(','), strict=True)) for r in rows[1:])
    assert float(low['amplitude']) < 0.1 < float(high['amplitude'])
    assert (tmp_path / 'stick_slip_map.png').stat().st_size > 10_000
