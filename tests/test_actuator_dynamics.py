"""The actuator lag and rate limit (``actuator_dynamics``): against independent
computations (the continuous first-order step response, a ramp at the rate limit), (the checkers, the vector env and
pickle contract with it on: test_conditions.py)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import auv_gym
from auv_gym.errors import ConfigError
from auv_gym.registry import ENV_IDS, SPECS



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
    # On by default exactly in the realistic scenario (the -v2 envs); never rate limited.
    assert section["enabled"] is SPECS[env_id].realistic and section["rate_limited"] is False
    n = len(section["time_constant"])
    for key in ("time_constant", "rate_limit"):
        with pytest.raises(ConfigError) as err:
            gym.make(env_id, actuator_dynamics={key: [0.1] * (n - 1) + [0.0]})
        assert err.value.field == f"actuator_dynamics.{key}[{n - 1}]"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_lag_changes_the_trajectory(env_id, condition_on, condition_off):
    cfg = condition_on(env_id, "actuator_dynamics")
    env = gym.make(env_id, **cfg)
    plain = gym.make(env_id, **{**cfg, **condition_off(env_id, "actuator_dynamics")})
    a, _ = env.reset(seed=3)
    b, _ = plain.reset(seed=3)
    np.testing.assert_array_equal(a, b)
    action = np.full(env.action_space.shape, 0.5, np.float32)
    assert not np.array_equal(env.step(action)[0], plain.step(action)[0])

