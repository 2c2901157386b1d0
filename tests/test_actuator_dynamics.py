"""The actuator lag and rate limit (``actuator_dynamics``): against independent
computations (the continuous first-order step response, a ramp at the rate limit), and
the env contract with it on (the checkers, the native vector env against single envs on
every kernel, a mid-episode pickle)."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import SyncVectorEnv

import auv_gym
from auv_gym.errors import ConfigError
from auv_gym.registry import ENV_IDS, SPECS

LAGGED = {"actuator_dynamics": {"enabled": True, "rate_limited": True}}


def lagged_config(env_id: str) -> dict:
    """The lag and rate limit on, under the env's last paper controller where it has one."""
    bases = [c for c in SPECS[env_id].controllers if not c.endswith("-tuned")]
    return {**LAGGED, "base_controller": bases[-1]} if bases else dict(LAGGED)


def test_the_applied_moment_follows_the_continuous_step_response():
    tau = 0.2
    no_band = {"b_minus": [-1e-9] * 3, "b_plus": [1e-9] * 3, "randomize": False}
    env = gym.make("AUVPitch-v0", dead_zone=no_band, actuator_dynamics={
        "enabled": True, "time_constant": [1.0, 1.0, tau], "rate_limited": False, "rate_limit": [1.0, 1.0, 1.0]})
    env.reset(seed=0)
    applied, command = [], 0.0
    for _ in range(20):
        *_, info = env.step(np.array([0.5], np.float32))
        applied.append(info["tau_applied"][2])
        command = info["tau_command"][2]
    t = 0.05 * np.arange(1, 21)  # the lag starts at rest; the command is held from t = 0
    np.testing.assert_allclose(applied, command * (1.0 - np.exp(-t / tau)) - 1e-9, rtol=1e-9)
    assert command != 0.0


def test_the_rate_limit_makes_a_ramp_of_that_slope():
    rate = 10.0  # units per s, far below what the lag alone would move
    env = gym.make("ROVPositioning-v1", thrusters={"dead_zone": {"enabled": False, "randomize": False}},
                   actuator_dynamics={"enabled": True, "time_constant": [1e-3] * 8, "rate_limited": True,
                                      "rate_limit": [rate] * 8})
    env.reset(seed=1)
    for k in range(1, 4):
        *_, info = env.step(np.array([1.0, -1.0, 1.0, 0.5], np.float32))
        u, thrust = info["thrust_command"], info["thrust_applied"]
        slope = np.where(u > 0, 1.0, 0.8)  # the default right and left slopes m_r, m_l
        ramp = np.minimum(np.abs(u), rate * 0.05 * k)
        np.testing.assert_allclose(thrust, np.sign(u) * slope * ramp, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_off_by_default_and_bad_constants_name_their_key(env_id):
    section = auv_gym.default_config(env_id)["actuator_dynamics"]
    assert section["enabled"] is False and section["rate_limited"] is False
    n = len(section["time_constant"])
    for key in ("time_constant", "rate_limit"):
        with pytest.raises(ConfigError) as err:
            gym.make(env_id, actuator_dynamics={key: [0.1] * (n - 1) + [0.0]})
        assert err.value.field == f"actuator_dynamics.{key}[{n - 1}]"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_lagged_env_passes_the_checkers_and_changes_the_trajectory(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    cfg = lagged_config(env_id)
    env = gym.make(env_id, **cfg)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped)
    plain = gym.make(env_id, **{k: v for k, v in cfg.items() if k != "actuator_dynamics"})
    a, _ = env.reset(seed=3)
    b, _ = plain.reset(seed=3)
    np.testing.assert_array_equal(a, b)
    action = np.full(env.action_space.shape, 0.5, np.float32)
    assert not np.array_equal(env.step(action)[0], plain.step(action)[0])


@pytest.mark.parametrize("kernel", ["auto", "portable", "scalar"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_native_vector_env_matches_single_envs_with_the_lag_on(env_id, kernel, assert_same_vector_reset,
                                                                  run_vector_pair):
    cfg = lagged_config(env_id)
    native = gym.make_vec(env_id, num_envs=5, vectorization_mode="vector_entry_point", kernel=kernel, **cfg)
    reference = SyncVectorEnv([lambda: gym.make(env_id, **cfg) for _ in range(5)])
    assert_same_vector_reset(native.reset(seed=11), reference.reset(seed=11))
    run_vector_pair(native, reference, n_steps=15)  # observations, rewards, flags and info


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_mid_episode_pickle_continues_the_lag_bit_for_bit(env_id):
    env = gym.make(env_id, **lagged_config(env_id))
    env.reset(seed=4)
    action = np.full(env.action_space.shape, -0.7, np.float32)
    for _ in range(3):
        env.step(action)
    copy = pickle.loads(pickle.dumps(env))
    for _ in range(3):
        np.testing.assert_array_equal(env.step(action)[0], copy.step(action)[0])
