"""`drillstring montecarlo`: files written, their numbers consistent, bad input refused."""

import argparse
import csv
import json
import subprocess

import numpy as np
import pytest
from conftest import VENV
from matplotlib.image import imread

from drillstring_ros.commands import montecarlo as cmd
from drillstring_ros.dynamics.bit.germ import germ_for


def parse(argv):
    p = argparse.ArgumentParser(prog='drillstring montecarlo')
    cmd.add_arguments(p)
    return p.parse_args(argv)


@pytest.fixture(scope='module')
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp('mc')
    cfg = d / 'cheap.yaml'
    cfg.write_text('physics: {lateral: false}\nuncertainty: {seed: 9}\n')
    args = parse(
        [
            '--delta',
            '0.1',
            '--realizations',
            '3',
            '--duration',
            '3',
            '--workers',
            '1',
            '--out',
            str(d / 'out'),
            '--config',
            str(cfg),
        ]
    )
    assert cmd.run(args) == 0
    return d / 'out'


def test_histories_on_request(tmp_path):
    cfg = tmp_path / 'cheap.yaml'
    cfg.write_text('physics: {lateral: false}\n')
    out = tmp_path / 'out'
    argv = [
        '--delta',
        '0.1',
        '--realizations',
        '2',
        '--duration',
        '3',
        '--workers',
        '1',
        '--out',
        str(out),
        '--config',
        str(cfg),
        '--histories',
    ]
    assert cmd.run(parse(argv)) == 0
    names = sorted(p.name for p in (out / 'histories').iterdir())
    assert names == ['mean_model.npz', 'realization_00000.npz', 'realization_00001.npz']
    js = json.loads((out / 'statistics.json').read_text())
    with np.load(out / 'histories' / 'realization_00001.npz') as h:
        assert len(h['time']) == 301 and h['time'][-1] == pytest.approx(3.0)
        st = h['time'] >= js['spec']['transient'] - 1e-9
        depth = h['depth'][st]
        rate = (depth[-1] - depth[0]) / (h['time'][st][-1] - h['time'][st][0])
        assert rate == pytest.approx(js['mean_rop']['values'][1], rel=1e-12)
        np.testing.assert_array_equal(h['germ'], germ_for(0.1, 0, 1))


def test_files_written(run_dir):
    names = {p.name for p in run_dir.iterdir()}
    for n in (
        'statistics.json',
        'realizations.csv',
        'spectra.csv',
        'time.csv',
        'convergence.csv',
        'spectrum_rop.png',
        'spectrum_bit_speed.png',
        'spectrum_radial.png',
        'time_rop.png',
    ):
        assert n in names
    assert imread(run_dir / 'spectrum_bit_speed.png').shape[1] > 500


def test_json_and_csv_agree(run_dir):
    js = json.loads((run_dir / 'statistics.json').read_text())
    assert js['run']['seed'] == 9 and js['delta'] == 0.1 and js['realizations'] == 3
    with (run_dir / 'realizations.csv').open() as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r['realization']) for r in rows] == [0, 1, 2]
    np.testing.assert_allclose(
        [float(r['mean_rop']) for r in rows], js['mean_rop']['values'], rtol=1e-15
    )
    with (run_dir / 'spectra.csv').open() as fh:
        table = list(csv.reader(fh))
    header, data = table[0], np.array(table[1:], dtype=float)
    col = header.index('bit_speed_q975 (rad/s)')
    np.testing.assert_allclose(data[:, col], js['spectrum']['bit_speed']['upper'], rtol=1e-15)
    np.testing.assert_allclose(data[:, 0], js['spectrum']['bit_speed']['axis'])
    assert data[-1, 0] <= 2.0
    # the mean ROP in mm/s-scale physics: a few mm/s, as the paper's figure 5
    assert 0.5e-3 < js['mean_rop']['mean'] < 12e-3


@pytest.mark.parametrize(
    ('argv', 'message'),
    [
        (
            ['--delta', '0.7', '--realizations', '2'],
            r'uncertainty\.delta',
        ),
        (['--delta', '0.1', '--realizations', '0'], 'realizations must be an integer >= 1'),
        (['--delta', '0.1', '--realizations', '1000000000000'], 'realizations must be at most'),
        (['--delta', '0.1', '--realizations', '2', '--duration', '-1'], 'duration must be'),
        (['--delta', '0.1', '--realizations', '2', '--duration', 'nan'], 'duration must be'),
        (['--delta', '0.1', '--realizations', '2', '--workers', '0'], 'workers must be'),
        (['--delta', '0.1', '--realizations', '2', '--seed', '-1'], 'seed must be'),
        (['--delta', '0.1', '--realizations', '2', '--scheduler', 'localhost'], 'scheduler'),
        (['--delta', '0.1', '--realizations', '2', '--sample-dt', '0.003'], 'sample_dt'),
        (
            ['--delta', '0.1', '--realizations', '2', '--duration', '3', '--sample-dt', '0.5'],
            'sample_dt',
        ),
    ],
)
def test_bad_input_is_a_clear_value_error(argv, message, tmp_path):
    with pytest.raises(ValueError, match=message):
        cmd.run(parse([*argv, '--out', str(tmp_path)]))
    assert not any(tmp_path.iterdir())  # refused before anything runs or is written


def test_missing_required_option_exits_2():
    with pytest.raises(SystemExit) as exc:
        parse(['--delta', '0.1'])
    assert exc.value.code == 2


def test_cli_reports_bad_input_on_one_line(monkeypatch, capsys, tmp_path):
    from drillstring_ros import cli

    monkeypatch.setattr(cli, 'COMMANDS', {'montecarlo': 'Monte Carlo'})
    code = cli.main(
        ['montecarlo', '--delta', '0.9', '--realizations', '2', '--out', str(tmp_path)]
    )
    err = capsys.readouterr().err
    assert code == 2
    assert (
        err.count('\n') == 1
        and 'uncertainty.delta' in err
        and err.startswith('drillstring montecarlo')
    )


def test_workers_import_the_installed_package_whatever_the_working_directory(tmp_path):
    """From a directory holding a ``drillstring_ros`` of its own (a checkout's root), the
    workers still run the installed package: the fork server starts with the safe path."""
    decoy = tmp_path / 'drillstring_ros' / 'dynamics'  # what the fork server preloads, empty
    decoy.mkdir(parents=True)
    for module in (decoy.parent / '__init__.py', decoy / '__init__.py', decoy / 'batch.py'):
        module.write_text('')
    cfg = tmp_path / 'cheap.yaml'
    cfg.write_text('physics: {lateral: false}\n')
    argv = [str(VENV / 'bin' / 'drillstring'), 'montecarlo', '--delta', '0.1']
    argv += ['--realizations', '2', '--duration', '0.5', '--workers', '2', '--batch', '1']
    argv += ['--config', str(cfg), '--no-progress', '--out', str(tmp_path / 'out')]
    done = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert '2 realizations ok, 0 failed' in done.stdout, done.stdout + done.stderr
