"""The env contract under each realistic condition (the actuator lag, the sensors, the
events, the sea), written once: Gymnasium's and SB3's checkers, the native vector env against
single envs on every kernel, and a mid-episode pickle, for every registered env. Each condition's own checks against
independent computations live in its file (test_actuator_dynamics.py, test_sensing.py,
test_events.py; the sea's in rust/auv-core/tests/sea.rs)."""

from __future__ import annotations

import pickle
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import SyncVectorEnv

from auv_gym.registry import ENV_IDS


# Each condition alone, every other process pinned off; "nominal": every one off (the
# -v2 envs' default, every one on, is what the contract tests run).
CONDITIONS = ("nominal", "actuator_dynamics", "sensing", "events", "sea")


@pytest.mark.parametrize("condition", CONDITIONS)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_checkers_pass(env_id, condition, condition_on):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, **condition_on(env_id, condition))
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped)


@pytest.mark.parametrize("kernel", ["auto", "portable", "scalar"])
@pytest.mark.parametrize("condition", CONDITIONS)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_native_vector_env_matches_single_envs(env_id, condition, kernel, condition_on,
                                                  assert_same_vector_reset, run_vector_pair):
    cfg = condition_on(env_id, condition)
    native = gym.make_vec(env_id, num_envs=5, vectorization_mode="vector_entry_point", kernel=kernel, **cfg)
    reference = SyncVectorEnv([lambda: gym.make(env_id, **cfg) for _ in range(5)])
    assert_same_vector_reset(native.reset(seed=11), reference.reset(seed=11))
    run_vector_pair(native, reference, n_steps=15)  # observations, rewards, flags and info


@pytest.mark.parametrize("condition", CONDITIONS)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_mid_episode_pickle_continues_bit_for_bit(env_id, condition, condition_on):
    env = gym.make(env_id, **condition_on(env_id, condition))
    env.reset(seed=4)
    action = np.full(env.action_space.shape, -0.7, np.float32)
    for _ in range(8):  # past the events' times
        env.step(action)
    copy = pickle.loads(pickle.dumps(env))
    for _ in range(8):
        np.testing.assert_array_equal(env.step(action)[0], copy.step(action)[0])
