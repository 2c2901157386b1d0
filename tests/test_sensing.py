"""The sensors (``sensing``): against independent computations through the Python
surface (the delay's exact shift, the noise's mean and variance, a constant bias), and
the info keeping the true state (the checkers, the vector env and pickle contract with
them on: test_conditions.py)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import auv_gym
from auv_gym.errors import ConfigError
from auv_gym.registry import ENV_IDS, SPECS

PITCH_SCALE = 0.5  # AUVPitch-v0's observation.pitch_scale: obs[2] = seen pitch / 0.5


def pitch_only(**channel) -> dict:
    """AUVPitch-v0 sensors that measure every channel exactly but the pitch (index 2)."""
    section = {k: [0.0] * 6 for k in ("noise_std", "bias_std", "bias_drift", "delay", "sample_period",
                                      "filter_time_constant")}
    for key, value in channel.items():
        section[key][2] = value
    return {"sensing": {"enabled": True, **section}}


def seen_and_true_pitch(cfg: dict, steps: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    env = gym.make("AUVPitch-v0", **cfg)
    obs, info = env.reset(seed=seed)
    seen, true = [obs[2] * PITCH_SCALE], [info["pitch"]]
    for k in range(steps):
        obs, _, terminated, truncated, info = env.step(np.array([0.3 * np.sin(0.2 * k)], np.float32))
        seen.append(obs[2] * PITCH_SCALE)
        true.append(info["pitch"])
        if terminated or truncated:
            obs, info = env.reset()
            seen.append(obs[2] * PITCH_SCALE)
            true.append(info["pitch"])
    return np.asarray(seen, np.float64), np.asarray(true)


def test_the_delay_is_an_exact_shift_of_the_true_pitch():
    seen, true = seen_and_true_pitch(pitch_only(delay=0.1), 60)  # 0.1 s: two agent steps
    np.testing.assert_allclose(seen[2:], true[:-2], rtol=0, atol=1e-7)  # float32 observations
    np.testing.assert_allclose(seen[:2], true[0], rtol=0, atol=1e-7)  # before t = 0: the initial state
    assert np.abs(np.diff(true)).max() > 1e-3  # the pitch moved, so the shift is seen


def test_the_noise_has_its_mean_and_variance():
    std = 0.01
    seen, true = seen_and_true_pitch(pitch_only(noise_std=std), 3000, seed=2)
    noise = seen - true
    n = noise.size
    assert abs(noise.mean()) < 4 * std / np.sqrt(n)
    assert abs(noise.var(ddof=1) - std**2) < 4 * std**2 * np.sqrt(2 / n) + 1e-10  # + float32 rounding


def test_a_bias_is_constant_within_an_episode_and_drawn_anew_in_the_next():
    seen, true = seen_and_true_pitch(pitch_only(bias_std=0.05), 30, seed=3)
    offset = seen - true
    np.testing.assert_allclose(offset, offset[0], atol=1e-7)
    assert abs(offset[0]) > 1e-4
    other, other_true = seen_and_true_pitch(pitch_only(bias_std=0.05), 30, seed=4)
    assert abs((other - other_true)[0] - offset[0]) > 1e-4


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_off_by_default_and_bad_values_name_their_key(env_id):
    section = auv_gym.default_config(env_id)["sensing"]
    assert section["enabled"] is SPECS[env_id].realistic  # on in -v2
    n = len(section["noise_std"])
    for key, bad in (("noise_std", -0.1), ("delay", 1.5), ("sample_period", 61.0)):
        with pytest.raises(ConfigError) as err:
            gym.make(env_id, sensing={key: [0.0] * (n - 1) + [bad]})
        assert err.value.field == f"sensing.{key}[{n - 1}]"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_sensors_change_what_is_seen_and_the_info_keeps_the_true_state(env_id, condition_on, condition_off):
    cfg = condition_on(env_id, "sensing")
    env = gym.make(env_id, **cfg)
    plain = gym.make(env_id, **{**cfg, **condition_off(env_id, "sensing")})
    a, info_a = env.reset(seed=3)
    b, info_b = plain.reset(seed=3)
    assert not np.array_equal(a, b)  # the agent sees the measurements
    np.testing.assert_array_equal(info_a["state"], info_b["state"])  # the info, the true state

