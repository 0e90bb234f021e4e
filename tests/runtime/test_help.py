"""``--help`` and ``-h`` of every executable, run as a user runs them: usage on stdout, exit 0,
nothing started (no node in the graph, no stepping log)."""

from __future__ import annotations

import subprocess

import pytest

from drillstring_ros.cli import COMMANDS
from drillstring_ros.messages import schemas
from drillstring_ros.runtime.options import SPECS
from drillstring_ros.runtime.usage import SERVICES

NODES = {
    'drillstring-sim': 'bin/drillstring-sim',
    'sim': 'lib/drillstring_ros/sim',
    'driller': 'lib/drillstring_ros/driller',
    'drillstring-driller': 'bin/drillstring-driller',
    'softtorque': 'lib/drillstring_ros/softtorque',
    'drillstring-softtorque': 'bin/drillstring-softtorque',
}


def run(argv: list[str], env: dict[str, str], cwd) -> subprocess.CompletedProcess:
    return subprocess.run(
        argv, env=env, cwd=cwd, capture_output=True, text=True, timeout=120, check=False
    )


@pytest.mark.parametrize('flag', ['--help', '-h'])
@pytest.mark.parametrize('name', sorted(NODES))
def test_node_executables_print_usage_and_start_nothing(
    name, flag, ros_env, installed_package, tmp_path
):
    argv = [str(installed_package / NODES[name]), flag]
    done = run([*argv, '--ros-args', '-p', 'real_time_factor:=1.0'], ros_env, tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith('usage: ')
    assert '[INFO]' not in done.stdout + done.stderr  # no node was created
    if 'sim' not in name:
        assert 'top_drive/state' in done.stdout and 'Parameters' in done.stdout
        return
    for spec in SPECS:
        assert f'  {spec.name} (' in done.stdout
    assert 'rad/s' in done.stdout and 'in [0, 1000]' in done.stdout  # units and ranges
    for topic in schemas.TOPICS:
        assert f'  {topic.node_name} ' in done.stdout
    for service, _, _ in SERVICES:
        assert f'  {service} ' in done.stdout
    assert 'drillstring recover' in done.stdout
    for code in ('0', '1', '2', '4'):  # every exit code of the node
        assert f'\n  {code}  ' in done.stdout


@pytest.mark.parametrize('command', [None, *COMMANDS])
def test_every_drillstring_command_prints_usage(command, ros_env, installed_package, tmp_path):
    argv = [str(installed_package / 'bin/drillstring'), *([command] if command else []), '-h']
    done = run(argv, ros_env, tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f'usage: drillstring {command or ""}'.rstrip())
    assert 'options:' in done.stdout
