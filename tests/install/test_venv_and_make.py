"""The installed package as ROS and the Makefile see it: ament index, the `sim` launcher that
`ros2 run drillstring_ros sim` executes, entry points, activation script, cmake path fix, lint,
and the Makefile's clear errors (unknown target, missing compiler, too old Python)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import REPO, VENV

sys.path.insert(0, str(REPO / 'scripts'))
import fix_cmake_paths  # noqa: E402

NODE_NAME = 'drillstring_sim'
QUIET_SIM_ARGS = ['--ros-args', '-p', "mcap_path:=''", '-p', 'rerun:=off']

PREFIX_PROBE = """
from ament_index_python.packages import get_package_prefix, get_package_share_directory
print(get_package_prefix('drillstring_ros'))
print(get_package_prefix('drillstring_msgs'))
print(get_package_share_directory('drillstring_ros'))
"""


def make(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """Run make in the repository (no parallel jobs), capturing its output as text."""
    return subprocess.run(
        [shutil.which('make') or 'make', '--no-print-directory', '-C', str(REPO), *args],
        env=env or dict(os.environ),
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def test_package_prefix_resolves_to_the_venv_with_an_executable_sim(
    ros_env, venv_python, run_checked
) -> None:
    lines = run_checked([venv_python, '-c', PREFIX_PROBE], ros_env, timeout=60).split()
    assert lines == [str(VENV), str(VENV), str(VENV / 'share' / 'drillstring_ros')]
    sim = VENV / 'lib' / 'drillstring_ros' / 'sim'
    assert sim.is_file() and os.access(sim, os.X_OK)
    assert (VENV / 'share' / 'drillstring_ros' / 'package.xml').is_file()
    params = VENV / 'share' / 'drillstring_ros' / 'config' / 'sim.yaml'
    assert params.read_bytes() == (REPO / 'drillstring_ros' / 'params' / 'sim.yaml').read_bytes()


def test_sim_launcher_starts_the_node_and_stops_on_sigint(
    ros_env, venv_python, run_checked, start_process, wait_for_node
) -> None:
    prefix = run_checked([venv_python, '-c', PREFIX_PROBE], ros_env, timeout=60).split()[0]
    sim = start_process([f'{prefix}/lib/drillstring_ros/sim', *QUIET_SIM_ARGS], name='sim')
    assert wait_for_node(NODE_NAME, timeout=60.0), sim.output()
    assert sim.stop(timeout=20.0) == 0, sim.output()


def test_console_scripts_point_at_cli_and_node(ros_env, venv_python, run_checked) -> None:
    probe = (
        'from importlib.metadata import entry_points\n'
        "for ep in sorted(entry_points(group='console_scripts'), key=lambda e: e.name):\n"
        "    if ep.dist.name.replace('_', '-') == 'drillstring-ros':\n"
        '        print(ep.name, ep.value)\n'
    )
    lines = run_checked([venv_python, '-c', probe], ros_env, timeout=60).splitlines()
    assert lines == [
        'drillstring drillstring_ros.cli:main',
        'drillstring-autodriller drillstring_ros.ros.autodriller:main',
        'drillstring-driller drillstring_ros.ros.driller:main',
        'drillstring-sim drillstring_ros.ros.node:main',
        'drillstring-softtorque drillstring_ros.ros.softtorque:main',
    ]
    for name in (
        'drillstring',
        'drillstring-autodriller',
        'drillstring-driller',
        'drillstring-sim',
        'drillstring-softtorque',
    ):
        assert os.access(VENV / 'bin' / name, os.X_OK), name


def test_activate_ros_sets_the_ament_prefix_and_localhost_discovery(tmp_path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ('AMENT_PREFIX_PATH', 'VIRTUAL_ENV')}
    env['HOME'] = str(tmp_path)
    script = (
        f'. {VENV}/bin/activate-ros && echo "$AMENT_PREFIX_PATH" && '
        'echo "$ROS_AUTOMATIC_DISCOVERY_RANGE" && command -v python && '
        'python -c "from ament_index_python.packages import get_package_prefix as p; '
        "print(p('drillstring_msgs'))\""
    )
    result = subprocess.run(
        ['bash', '-c', script], env=env, capture_output=True, text=True, timeout=60, check=False
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == [
        str(VENV),
        'LOCALHOST',
        str(VENV / 'bin' / 'python'),
        str(VENV),
    ]


def test_fix_cmake_paths_rewrites_the_wheel_build_paths() -> None:
    text = (
        'INTERFACE_INCLUDE_DIRECTORIES "/opt/python/cp311-cp311/include/python3.11;'
        '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"'
    )
    fixed = fix_cmake_paths.fix_text(text, '/py/include', '/np/include')
    assert fixed == 'INTERFACE_INCLUDE_DIRECTORIES "/py/include;/np/include"'
    assert fix_cmake_paths.fix_text(fixed, '/py/include', '/np/include') == fixed


def test_every_include_directory_in_the_venv_cmake_exports_exists() -> None:
    exports = sorted(VENV.glob('share/*/cmake/export_*__rosidl_generator_pyExport.cmake'))
    assert len(exports) >= 20, 'the ROS interface packages of the wheels are missing'
    for path in exports:
        for match in re.finditer(r'INTERFACE_INCLUDE_DIRECTORIES "([^"]*)"', path.read_text()):
            for include in filter(None, match.group(1).split(';')):
                if '$' not in include:
                    assert Path(include).is_dir(), f'{path.name}: {include}'


def test_ruff_lint_and_format_pass() -> None:
    ruff = VENV / 'bin' / 'ruff'
    for args in (['check', '.'], ['format', '--check', '.']):
        result = subprocess.run(
            [str(ruff), *args], cwd=REPO, capture_output=True, text=True, timeout=120, check=False
        )
        assert result.returncode == 0, f'ruff {" ".join(args)}:\n{result.stdout}{result.stderr}'


def test_unknown_make_target_lists_the_targets() -> None:
    result = make('no-such-target')
    assert result.returncode != 0
    assert "unknown target 'no-such-target'" in result.stderr
    for target in ('setup', 'sim', 'test', 'lint', 'bench', 'clean'):
        assert re.search(rf'\b{target}\b', result.stderr.splitlines()[0]), target


# The make target that sets up each venv the suite runs in (DRILLSTRING_VENV, default .venv).
SETUP_TARGETS = {REPO / '.venv': 'setup', REPO / 'build' / 'venv-noble': 'setup-noble'}


def test_setup_with_nothing_changed_has_nothing_to_do() -> None:
    target = SETUP_TARGETS.get(VENV.resolve())
    if target is None:
        pytest.skip(f'{VENV} is not a venv of the Makefile')
    result = make('-n', target)
    assert result.returncode == 0, result.stderr
    assert 'pip install' not in result.stdout and 'cmake' not in result.stdout, result.stdout


def _assert_one_clear_line(result: subprocess.CompletedProcess, expected: str) -> None:
    assert result.returncode != 0
    errors = [line for line in result.stderr.splitlines() if line.startswith('make setup: error')]
    assert len(errors) == 1 and expected in errors[0], result.stderr
    assert 'Traceback' not in result.stdout + result.stderr


def test_missing_compiler_named_by_cc_is_one_clear_line() -> None:
    _assert_one_clear_line(make('setup', 'CC=nonexistent-cc'), "C compiler 'nonexistent-cc'")


def test_no_compiler_on_path_is_one_clear_line(tmp_path) -> None:
    bin_dir = tmp_path / 'bin'
    bin_dir.mkdir()
    tools = {tool: shutil.which(tool) for tool in ('sh', 'bash', 'mktemp', 'rm', 'find')}
    tools['python3'] = os.path.realpath(sys._base_executable)
    for tool, found in tools.items():
        if found:
            (bin_dir / tool).symlink_to(found)
    env = {**os.environ, 'PATH': str(bin_dir)}
    env.pop('CC', None)
    _assert_one_clear_line(make('setup', env=env), "C compiler 'cc' not found")


def test_broken_compiler_is_one_clear_line(tmp_path) -> None:
    broken = tmp_path / 'broken-cc'
    broken.write_text('#!/bin/sh\nexit 1\n')
    broken.chmod(0o755)
    _assert_one_clear_line(make('setup', f'CC={broken}'), 'cannot build a trivial program')


def test_too_old_python_is_one_clear_line(tmp_path) -> None:
    old = tmp_path / 'python-old'
    # An interpreter that reports version 3.10 and runs the check's code (argv: -c CODE).
    fake = 'import sys; sys.version_info = (3, 10, 12); exec(sys.argv[2])'
    old.write_text(f'#!/bin/sh\nexec {sys.executable} -c "{fake}" "$@"\n')
    old.chmod(0o755)
    _assert_one_clear_line(make('setup', f'PYTHON={old}'), 'Python >= 3.11 is required')
