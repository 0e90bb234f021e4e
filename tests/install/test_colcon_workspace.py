"""The repository is also a ROS 2 workspace: ``colcon build --paths . msg_defs`` (colcon from
PyPI, in the venv) builds drillstring_msgs and drillstring_ros against the venv's ROS into a
temporary directory, and the colcon-installed ``sim`` is what the sourced workspace runs."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest
from conftest import REPO, run_command

NODE_NAME = 'drillstring_sim'

SOURCED_PROBE = """
import drillstring_msgs.msg, drillstring_ros
from ament_index_python.packages import get_package_prefix
print(get_package_prefix('drillstring_ros'))
print(get_package_prefix('drillstring_msgs'))
print(drillstring_ros.__file__)
print(drillstring_msgs.msg.__file__)
"""


def sourced_env(install: Path, env: dict[str, str]) -> dict[str, str]:
    """The environment after ``source <install>/setup.bash`` on top of ``env``."""
    result = subprocess.run(
        ['bash', '-c', f'source {install}/setup.bash && env -0'],
        env=env,
        capture_output=True,
        timeout=60,
        check=True,
    )
    pairs = (item.split(b'=', 1) for item in result.stdout.split(b'\0') if b'=' in item)
    return {key.decode(): value.decode() for key, value in pairs}


@pytest.fixture(scope='module')
def colcon_install(ros_env_module, tmp_path_factory) -> Path:
    """Build both packages with colcon once for the module; returns the install base."""
    workspace = tmp_path_factory.mktemp('colcon')
    install = workspace / 'install'
    argv = [
        'colcon',
        '--log-base',
        str(workspace / 'log'),
        'build',
        '--paths',
        '.',
        'msg_defs',
        '--build-base',
        str(workspace / 'build'),
        '--install-base',
        str(install),
        '--parallel-workers',
        '1',
    ]
    output = run_command(argv, {**ros_env_module, 'MAKEFLAGS': '-j2'}, timeout=600, cwd=REPO)
    assert 'Summary: 2 packages finished' in output, output
    return install


def test_colcon_builds_both_packages_into_the_install_base(colcon_install: Path) -> None:
    for name in ('sim', 'driller', 'softtorque', 'autodriller'):
        launcher = colcon_install / 'drillstring_ros' / 'lib' / 'drillstring_ros' / name
        assert launcher.is_file() and os.access(launcher, os.X_OK), name
    share = colcon_install / 'drillstring_ros' / 'share'
    assert (share / 'ament_index' / 'resource_index' / 'packages' / 'drillstring_ros').is_file()
    assert (share / 'drillstring_ros' / 'package.xml').is_file()
    assert (share / 'drillstring_ros' / 'config' / 'sim.yaml').is_file()
    assert (share / 'drillstring_ros' / 'config' / 'wob_step_schedule.yaml').is_file()
    msgs = colcon_install / 'drillstring_msgs' / 'share' / 'drillstring_msgs' / 'msg'
    assert (msgs.parent / 'action' / 'Forecast.action').is_file()
    assert sorted(p.name for p in msgs.glob('*.msg')) == [
        'BitState.msg',
        'BlockCommand.msg',
        'DrawworksState.msg',
        'ForecastBand.msg',
        'ForecastScenario.msg',
        'LateralDisplacement.msg',
        'MwdReport.msg',
        'StickSlipMetrics.msg',
        'SurfaceMeasurements.msg',
        'TopDriveCommand.msg',
        'TopDriveState.msg',
        'WobCommand.msg',
    ]


def test_the_sourced_workspace_resolves_to_the_colcon_install(
    colcon_install: Path, ros_env, venv_python, run_checked
) -> None:
    env = sourced_env(colcon_install, ros_env)
    lines = run_checked([venv_python, '-c', SOURCED_PROBE], env, timeout=60).split()
    assert lines[:2] == [
        str(colcon_install / 'drillstring_ros'),
        str(colcon_install / 'drillstring_msgs'),
    ]
    for module_file in lines[2:]:
        assert Path(module_file).is_relative_to(colcon_install), module_file


def numba_cache(install: Path) -> dict[str, int]:
    """numba's cache files in the install tree -> their modification time, ns."""
    return {str(p): p.stat().st_mtime_ns for p in install.rglob('*.nb[ic]')}


def test_the_documented_warm_up_compiles_the_kernels_into_the_install_once(
    colcon_install: Path, ros_env, run_checked
) -> None:
    """The README's `ros2 run drillstring_ros drillstring simulate --duration 0.01` after a
    colcon build: numba writes its cache next to the installed modules, and a second run
    loads it (no cache file is rewritten)."""
    env = sourced_env(colcon_install, ros_env)
    cli = colcon_install / 'drillstring_ros' / 'lib' / 'drillstring_ros' / 'drillstring'
    assert not numba_cache(colcon_install)
    run_checked([str(cli), 'simulate', '--duration', '0.01'], env, timeout=300)
    cached = numba_cache(colcon_install)
    modules = {Path(name).name.split('.')[0] for name in cached}
    assert {'element', 'projection', 'newmark', 'law'} <= modules, sorted(modules)
    run_checked([str(cli), 'simulate', '--duration', '0.01'], env, timeout=300)
    assert numba_cache(colcon_install) == cached


def test_the_colcon_built_sim_starts_the_node(
    colcon_install: Path, ros_env, start_process, wait_for_node
) -> None:
    env = sourced_env(colcon_install, ros_env)
    sim = colcon_install / 'drillstring_ros' / 'lib' / 'drillstring_ros' / 'sim'
    process = start_process(
        [str(sim), '--ros-args', '-p', "mcap_path:=''", '-p', 'rerun:=off'], env=env, name='sim'
    )
    assert wait_for_node(NODE_NAME, timeout=60.0, env=env), process.output()
    assert process.stop(timeout=20.0) == 0, process.output()


def test_colcon_skips_the_upstream_copies(ros_env) -> None:
    """interfaces/COLCON_IGNORE: searched for packages below the repository's folders, colcon
    finds drillstring_msgs and not the copies of tf2_msgs and simulation_interfaces (on a ROS
    install those come from rosdep)."""
    argv = ['colcon', 'list', '--names-only', '--base-paths', 'interfaces', 'msg_defs']
    output = run_command(argv, ros_env, 120, cwd=REPO)
    assert output.split() == ['drillstring_msgs'], output
