"""Configuration validation and the `drillstring modes` command (output and exit codes)."""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drillstring_ros import cli
from drillstring_ros.config import ConfigError, load_config
from drillstring_ros.model.modal import modal_analysis

ROOT = Path(__file__).resolve().parents[2]

BAD = {
    'unknown key': ('fluid: {densty: 1000.0}\n', 'fluid.densty'),
    'negative length': (
        'geometry:\n  sections:\n'
        '    - {name: a, length: -1.0, outer_diameter: 0.127, inner_diameter: 0.095}\n',
        'geometry.sections[0].length',
    ),
    'inner >= outer': (
        'geometry:\n  sections:\n'
        '    - {name: a, length: 100.0, outer_diameter: 0.1, inner_diameter: 0.1}\n',
        'geometry.sections[0].inner_diameter',
    ),
    'too many modes': (
        'discretization: {elements: 10, modes: {lateral: 40, torsional: 2, axial: 2}}\n',
        'discretization.modes.lateral',
    ),
    'too many torsional modes': (
        'discretization: {modes: {torsional: 57}}\n',
        'discretization.modes.torsional',
    ),
    'negative top speed': ('operation: {top_speed: -1.0}\n', 'operation.top_speed'),
    'top speed above the limit': (
        'operation: {top_speed: 12.0, max_top_speed: 10.0}\n',
        'operation.top_speed',
    ),
}


def config_error(path: Path, data: bytes) -> str:
    """The one-line ConfigError message of a config file holding ``data``."""
    path.write_bytes(data)
    with pytest.raises(ConfigError) as err:
        load_config(path)
    msg = str(err.value)
    assert '\n' not in msg
    return msg


def modes_process(*args: str) -> subprocess.CompletedProcess:
    """``drillstring modes ARGS`` as a process (stdout and stderr captured)."""
    return subprocess.run(
        [sys.executable, '-m', 'drillstring_ros.cli', 'modes', *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )


@pytest.mark.parametrize('case', list(BAD))
def test_bad_configuration_names_the_key(tmp_path, case):
    text, key = BAD[case]
    assert config_error(tmp_path / 'bad.yaml', text.encode()).startswith(key)


def test_mode_count_limit_is_the_free_dof_count(tmp_path):
    """The largest accepted counts are exactly the free DOFs of each family's block."""
    n = 10
    path = tmp_path / 'max.yaml'
    lat = 2 * (2 * (n + 1) - 3)
    modes = f'{{lateral: {lat}, torsional: {n}, axial: {n}}}'
    path.write_text(f'discretization: {{elements: {n}, modes: {modes}}}\n')
    f = modal_analysis(load_config(path)).frequencies_hz()
    assert [len(f[k]) for k in ('axial', 'torsional', 'lateral')] == [n + 1, n + 1, lat]
    assert np.all(np.isfinite(f['lateral'])) and min(f['lateral']) > 0


@pytest.fixture
def modes_only(monkeypatch):
    """The real dispatcher with just the `modes` subcommand registered."""
    monkeypatch.setattr(cli, 'COMMANDS', {'modes': cli.COMMANDS['modes']})


def test_cli_modes_json(modes_only, capsys, tmp_path):
    path = tmp_path / 'small.yaml'
    path.write_text('discretization: {modes: {lateral: 5, torsional: 2, axial: 1}}\n')
    assert cli.main(['modes', '--config', str(path), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == ['axial', 'torsional', 'lateral']
    assert [len(out[k]) for k in out] == [2, 3, 5]
    assert out['axial'][0] == 0.0 and out['torsional'][0] == 0.0
    assert out['torsional'][1] == pytest.approx(0.665, abs=1e-3)  # docs/theory.md §10, free-free
    assert out['axial'][1] == pytest.approx(1.201, abs=1e-3)
    assert all(v == sorted(v) for v in out.values())


def test_cli_modes_table(modes_only, capsys):
    assert cli.main(['modes']) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 + 167
    assert 'hook load 885.5 kN' in out[0]
    rows = [r.split() for r in out[2:]]
    assert [r[0] for r in rows].count('lateral') == 158
    assert rows[0][:3] == ['axial', '0', '0.0000'] and 'rigid body' in out[2]
    assert any('(drill collar)' in r for r in out) and any('(drill pipe)' in r for r in out)


@pytest.mark.parametrize('case', ['unknown key', 'inner >= outer'])
def test_cli_bad_config_exit_code(modes_only, capsys, tmp_path, case):
    text, key = BAD[case]
    path = tmp_path / 'bad.yaml'
    path.write_text(text)
    assert cli.main(['modes', '--config', str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert key in err and '\n' not in err


def test_cli_missing_file(modes_only, capsys, tmp_path):
    assert cli.main(['modes', '--config', str(tmp_path / 'nope.yaml')]) == 2
    assert 'nope.yaml' in capsys.readouterr().err


def test_cli_process_exit_code(tmp_path):
    """As a process: one line on stderr naming the key, exit code 2."""
    missing = [
        c
        for c in cli.COMMANDS
        if importlib.util.find_spec(f'drillstring_ros.commands.{c}') is None
    ]
    if missing:
        pytest.skip(f'cli imports every subcommand; not yet present: {missing}')
    path = tmp_path / 'bad.yaml'
    path.write_text(BAD['negative length'][0])
    proc = modes_process('--config', str(path))
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1 and 'geometry.sections[0].length' in proc.stderr


def test_cli_flags_unstable_modes(modes_only, capsys, tmp_path):
    path = tmp_path / 'nostab.yaml'
    path.write_text('stabilizers: []\ndiscretization: {modes: {lateral: 4}}\n')
    assert cli.main(['modes', '--config', str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    lateral = [r for r in lines if r.startswith('lateral')]
    assert ['UNSTABLE' in r for r in lateral] == [True, True, False, False]


UNREADABLE = {
    'not UTF-8': (b'fluid: {density: 1000.0}\n# caf\xe9 au lait\n', 'not UTF-8 text (byte 0xe9'),
    'invalid YAML': (b'fluid: {density: 1000.0\nintegrator: [1, 2\n', 'not valid YAML'),
    'tab indent': (b'fluid:\n\tdensity: 1000.0\n', 'line 2, column 1'),
}


@pytest.mark.parametrize('case', list(UNREADABLE))
def test_an_unreadable_config_file_is_one_line_naming_the_file(tmp_path, case):
    data, problem = UNREADABLE[case]
    path = tmp_path / 'bad.yaml'
    msg = config_error(path, data)
    assert msg.startswith(f'config file {path}: ') and problem in msg


@pytest.mark.parametrize('case', list(UNREADABLE))
def test_cli_unreadable_config_file_exits_2_with_one_line(tmp_path, case):
    path = tmp_path / 'bad.yaml'
    path.write_bytes(UNREADABLE[case][0])
    proc = modes_process('--config', str(path))
    assert proc.returncode == 2
    assert proc.stderr.count('\n') == 1 and str(path) in proc.stderr, proc.stderr


@pytest.mark.parametrize('flag', [[], ['--json']])
def test_cli_modes_into_a_closed_pipe_ends_silently(flag):
    """`drillstring modes | head`: the reader is gone before the output; no traceback."""
    read, write = os.pipe()
    os.close(read)  # every write into the pipe now fails with EPIPE
    try:
        proc = subprocess.run(
            [sys.executable, '-m', 'drillstring_ros.cli', 'modes', *flag],
            stdout=write,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
            timeout=120,
        )
    finally:
        os.close(write)
    assert proc.stderr == ''
    assert proc.returncode == 128 + signal.SIGPIPE


@pytest.mark.parametrize(
    'text',
    [
        'root:$6$saltsalt$SECRETHASH:19000:0:99999:7:::\ndaemon:*:19000:0:99999:7:::\n',
        'geometry: root:$6$saltsalt$SECRETHASH\n',
        'operation: {top_speed: root:$6$SECRETHASH}\n',
        'geometry: [SECRETHASH, 2]\n',
    ],
)
def test_configuration_errors_never_echo_the_file(tmp_path, capsys, text):
    path = tmp_path / 'shadow'
    path.write_text(text)
    assert cli.main(['simulate', '--config', str(path), '--duration', '0.1']) == 2
    err = capsys.readouterr().err
    assert 'configuration error' in err
    assert 'SECRET' not in err and '$6$' not in err, err
