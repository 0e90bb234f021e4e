"""The node with a cold numba cache (a colcon install, whose first start compiles the kernels):
it says once in its log that it compiles them and how long it took; with the cache then warm it
says nothing. The cache is a fresh NUMBA_CACHE_DIR."""

from __future__ import annotations

import re

import pytest

pytest.importorskip('rclpy')
pytest.importorskip('drillstring_msgs')

from node_harness import SimProcess, sim_command  # noqa: E402

COMPILED = re.compile(r'compiled the numba kernels in ([0-9.]+) s')


@pytest.mark.timeout(1800)  # two starts, the first compiling every kernel on a loaded machine
def test_a_cold_cache_is_compiled_and_said_once_a_warm_one_says_nothing(
    tmp_path, ros_env, installed_package
):
    cache = tmp_path / 'numba'
    env = ros_env | {'NUMBA_CACHE_DIR': str(cache)}
    logs = []
    for _ in ('cold', 'warm'):
        sim = SimProcess(
            sim_command(installed_package), env, 'duration:=0.1', 'real_time_factor:=0'
        )
        try:
            code, _, err = sim.finish(timeout=1500.0)
        finally:
            sim.kill()
        assert code == 0, err
        logs.append(err.splitlines())
    cold, warm = logs
    compiling = [line for line in cold if 'compiling the numba kernels' in line]
    assert len(compiling) == 1 and str(cache) in compiling[0], cold
    (seconds,) = [float(m.group(1)) for m in map(COMPILED.search, cold) if m]
    assert seconds > 0.0
    cached = {path.name.split('-')[0] for path in cache.rglob('*.nbi')}
    # the kernels are cached now, the node's and those of `drillstring simulate`
    assert {'newmark.run_steps', 'periods.run_periods'} <= cached, cached
    assert not [line for line in warm if 'numba kernels' in line], warm
