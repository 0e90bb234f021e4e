"""The gymnasium environments: gymnasium's own checks, registration, the vector env's rows
against single envs run alone (bit for bit), the reward against the package's sliding metrics
of a plain Simulator run, seeds, resets, bad input and a solver failure."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers.vector import NormalizeObservation, RecordEpisodeStatistics

import drillstring_ros as ds
from drillstring_ros.analysis.metrics import SlidingMetrics
from drillstring_ros.dynamics.simulator import Simulator
from drillstring_ros.envs import ENV_ID, DrillStringEnv, DrillStringVectorEnv
from drillstring_ros.envs.rows import BLAS, GROUND_TRUTH, SURFACE

DELTA = 0.1
SHORT = {'episode_length': 0.4, 'delta': DELTA}  # 4 control periods of 0.1 s


def test_gymnasium_check_env_passes():
    env = DrillStringEnv(**SHORT)
    with warnings.catch_warnings():
        # The advice for normalized action spaces and bounded observations (the spaces are SI)
        # and for render modes (the envs render nothing).
        warnings.filterwarnings('ignore', message='.*(normalized|infinity|render modes)')
        check_env(env)
    assert env.control_period == pytest.approx(0.1)


def test_make_and_make_vec_build_the_envs():
    env = gym.make(ENV_ID, **SHORT)
    assert isinstance(env.unwrapped, DrillStringEnv)
    by_module = gym.make(f'drillstring_ros.envs:{ENV_ID}', **SHORT)  # gymnasium imports it
    assert isinstance(by_module.unwrapped, DrillStringEnv)
    vec = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode='vector_entry_point', **SHORT)
    assert isinstance(vec, DrillStringVectorEnv) and vec.num_envs == 3
    assert vec.metadata['autoreset_mode'] == AutoresetMode.NEXT_STEP
    assert vec.single_action_space == env.action_space
    assert vec.action_space.shape == (3, 1) and vec.observation_space.shape == (3, 3)
    assert env.action_space.high[0] == ds.load_config().operation.max_top_speed


def actions_of(step: int, rows: int) -> np.ndarray:
    """Different setpoints per row and per step, rad/s."""
    return np.array([[4.0 + 0.7 * r + 0.3 * (step % 3)] for r in range(rows)])


def test_vector_rows_are_single_envs_run_alone_bit_for_bit():
    """Through an autoreset: 6 steps of episodes of 4 (the fifth step resets every sub-env)."""
    rows, steps = 3, 6
    vec = DrillStringVectorEnv(rows, **SHORT)
    obs, info = vec.reset(seed=11)
    trace = [(obs.copy(), None, None, None, info)]
    for k in range(steps):
        obs, reward, terminated, truncated, info = vec.step(actions_of(k, rows))
        trace.append((obs.copy(), reward.copy(), terminated, truncated, info))
    assert trace[4][3].all() and not trace[5][3].any() and (trace[5][1] == 0.0).all()
    assert trace[5][4]['_seed'].all() and not trace[5][4]['_rop'].any()
    for r in range(rows):
        env = DrillStringEnv(**SHORT)
        obs, info = env.reset(seed=11 + r)
        assert np.array_equal(obs, trace[0][0][r]) and info['seed'] == trace[0][4]['seed'][r]
        for k in range(steps):
            if k == 4:  # the autoreset step: the vector env drew the seed
                obs, _ = env.reset(seed=int(trace[5][4]['seed'][r]))
                assert np.array_equal(obs, trace[5][0][r])
                continue
            obs, reward, terminated, truncated, info = env.step(actions_of(k, rows)[r])
            want_obs, want_reward, _, want_truncated, want_info = trace[k + 1]
            assert np.array_equal(obs, want_obs[r]), (r, k)
            assert reward == want_reward[r] and truncated == want_truncated[r]
            assert info['severity'] == want_info['severity'][r]
    assert len({tuple(trace[3][0][r]) for r in range(rows)}) == rows  # the rows differ


@pytest.fixture
def one_blas_thread():
    """The plain run on one BLAS thread, as the env's: the same arithmetic, bit for bit."""
    with BLAS.limit(limits=1, user_api='blas'):
        yield


def test_the_reward_is_the_rop_and_the_severity_of_a_plain_run(one_blas_thread):
    """The severity against ``SlidingMetrics`` fed every step of a Simulator run alone."""
    config = ds.load_config()
    period, window, setpoint = 0.1, 0.25, 6.0
    env = DrillStringEnv(
        episode_length=1.0, ground_truth=True, severity_weight=0.5, window=window, delta=DELTA
    )
    obs, _ = env.reset(seed=3, options={'setpoint': setpoint})
    sim = Simulator(config)
    sim.reset(seed=3, realization=0, delta=DELTA)
    sim.set_setpoint(setpoint)
    dt = config.integrator.dt
    metrics = SlidingMetrics.from_config(config, 1.0 / dt, window)
    metrics.add(sim.sample())
    assert [*SURFACE, *GROUND_TRUTH] == list(env.unwrapped.rows.signals)
    for k in range(1, 7):
        samples = [sim.step(k * period - (39 - j) * dt) for j in range(40)]
        metrics.add_many(samples)
        obs, reward, _, _, info = env.step(np.array([setpoint]))
        want = metrics.result()
        assert info['severity'] == pytest.approx(want.severity, rel=1e-12)
        assert info['rop'] == pytest.approx(np.mean([s.rop for s in samples]), rel=1e-12)
        s = samples[-1]
        assert obs.tolist() == [s.top_speed, s.top_torque, s.hook_load, s.bit_speed, s.wob, s.rop]
        assert info['reward_rop'] == info['rop'] / env.unwrapped.rows.rop_scale
        assert info['reward_severity'] == -0.5 * info['severity']
        assert reward == info['reward_rop'] + info['reward_severity']


def test_the_rop_scale_is_the_initial_rop_of_the_mean_law():
    env = DrillStringEnv(ground_truth=True)
    obs, _ = env.reset(seed=0)
    assert obs[-1] == pytest.approx(env.rows.rop_scale, rel=1e-12)


def test_same_seed_same_realization_other_seed_other():
    env = DrillStringEnv(**SHORT)
    germs = []
    for seed in (5, 5, 6):
        env.reset(seed=seed)
        germs.append(env.rows.batch.sims[0].germ.copy())
    assert np.array_equal(germs[0], germs[1]) and not np.array_equal(germs[0], germs[2])
    env.reset(seed=5, options={'delta': 0.0})
    assert np.array_equal(env.rows.batch.sims[0].germ, np.eye(2))


def test_bad_input_is_refused_or_clipped():
    env = DrillStringEnv(**SHORT)
    for seed in (-1, 2**32, 1.5, True):
        with pytest.raises(ValueError, match='seed must be an integer'):
            env.reset(seed=seed)
    with pytest.raises(RuntimeError, match='reset'):
        env.step(np.array([5.0]))
    env.reset(seed=1)
    for bad in (np.nan, np.inf):
        with pytest.raises(ValueError, match='finite'):
            env.step(np.array([bad]))
    with pytest.raises(ValueError, match='shape'):
        env.step(np.array([5.0, 1.0]))
    obs, *_, info = env.step(np.array([1e3]))  # clipped to max_top_speed
    assert info['clipped'] and env.rows.batch.sims[0].sample().top_setpoint == 30.0
    with pytest.raises(ValueError, match='unknown reset options'):
        env.reset(seed=1, options={'wob': 1.0})
    with pytest.raises(ValueError, match='delta'):
        env.reset(seed=1, options={'delta': 0.9})
    with pytest.raises(ValueError, match='multiple of dt'):
        DrillStringEnv(control_period=0.1013)
    vec = DrillStringVectorEnv(4, **SHORT)
    with pytest.raises(ValueError, match=r'\[0, 4294967292\]'):
        vec.reset(seed=2**32 - 3)


def test_a_solver_failure_truncates_its_sub_env_and_the_others_run_on():
    vec = DrillStringVectorEnv(3, episode_length=1.0, delta=DELTA)
    vec.reset(seed=2)
    alone = DrillStringVectorEnv(3, episode_length=1.0, delta=DELTA)
    alone.reset(seed=2)
    vec.step(np.full((3, 1), 5.0))
    alone.step(np.full((3, 1), 5.0))
    vec.rows.batch.rows.q[1, :] = np.nan  # a state no step can recover from
    obs, _, terminated, truncated, info = vec.step(np.full((3, 1), 5.0))
    want, *_ = alone.step(np.full((3, 1), 5.0))
    assert truncated.tolist() == [False, True, False] and not terminated.any()
    assert info['_failure'].tolist() == [False, True, False]
    assert info['failure'][1].startswith('SolverError')
    assert np.array_equal(obs[[0, 2]], want[[0, 2]])
    obs, reward, _, truncated, info = vec.step(np.full((3, 1), 5.0))  # the autoreset
    assert reward[1] == 0.0 and not truncated.any() and 'failure' not in info
    assert np.all(np.isfinite(obs))


def test_gymnasium_vector_wrappers_count_the_episodes():
    # NormalizeObservation accepts only the NEXT_STEP and DISABLED autoreset modes.
    vec = RecordEpisodeStatistics(NormalizeObservation(DrillStringVectorEnv(2, **SHORT)))
    vec.reset(seed=0)
    total = np.zeros(2)
    for k in range(4):
        _, reward, _, truncated, info = vec.step(actions_of(k, 2))
        total += reward
    assert truncated.all()
    assert np.allclose(info['episode']['r'], total) and info['episode']['l'].tolist() == [4, 4]
