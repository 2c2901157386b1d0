"""What is particular to ``AUVDepth-v0`` through its Python surface: documented spaces and
info, the paper scenario, the dead zone, the reward, episode length, divergence.

The contract every env keeps (the Gymnasium and SB3 checkers, seeding and determinism,
bad actions, episode bookkeeping, pickling) is in ``test_contract_single.py``, run on
every registered env.
"""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_gym.envs.depth import AUVDepthEnv
from auv_gym.errors import ResetNeededError

B_MINUS = np.array([-2.5, -2.5, -1.2])
B_PLUS = np.array([2.0, 2.0, 1.0])
ACTION_SCALE = np.array([20.0, 200.0, 50.0])


# --------------------------------------------------------------------------- spaces


def test_spaces_have_the_documented_sizes():
    env = gymnasium.make("AUVDepth-v0")
    assert isinstance(env.unwrapped, AUVDepthEnv)
    assert env.action_space == spaces.Box(-1.0, 1.0, (3,), np.float32)
    # 9 + 3 preview times by default, clipped to +-observation.clip (5).
    assert env.observation_space == spaces.Box(-5.0, 5.0, (12,), np.float32)
    env.close()


def test_make_forwards_scenario_and_config():
    env = gymnasium.make("AUVDepth-v0", scenario="paper", plant={"mass": 33.0})
    assert env.unwrapped.config["plant"]["mass"] == 33.0
    assert env.unwrapped.config["reference"]["profile"] == "constant"
    env.close()


# --------------------------------------------------------------------------- info


def _check_info(info, info_shapes):
    assert set(info_shapes) <= set(info)
    for key, shape in info_shapes.items():
        value = info[key]
        if shape is not None:
            assert isinstance(value, np.ndarray), key
            assert value.shape == shape, key
            assert value.dtype == np.float64, key
            assert np.all(np.isfinite(value)), key
    for key in ("time", "depth", "depth_ref", "pitch"):
        assert isinstance(info[key], float), key
    assert isinstance(info["episode_seed"], int)
    assert info["termination"] is None or isinstance(info["termination"], str)
    assert info["depth"] == info["state"][1]
    assert info["pitch"] == info["state"][2]


def test_info_keys_and_shapes(make_env, scenario, info_shapes):
    env = make_env(scenario)
    _, reset_info = env.reset(seed=3)
    _check_info(reset_info, info_shapes)
    assert reset_info["time"] == 0.0
    assert reset_info["termination"] is None

    *_, step_info = env.step(np.array([0.1, -0.2, 0.3], dtype=np.float32))
    _check_info(step_info, info_shapes)


# --------------------------------------------------------------------------- paper scenario


def test_paper_initial_state(make_env):
    env = make_env("paper")
    obs, info = env.reset(seed=0)
    x, z, theta, u, w, q = info["state"]
    assert (z, u, w, q) == (2.0, 2.0, 0.02, 0.04)
    assert theta == 0.0 and x == 0.0
    assert info["depth"] == 2.0 and info["depth_ref"] == 0.0 and info["pitch"] == 0.0
    # Scaled observation of the documented table: e_z / 2, (zdot_d - zdot) / 1 with
    # zdot = w at theta = 0, theta / 0.5, q / 0.5, u - u_d, w / 0.5, preview, previous action.
    expected = [-1.0, -0.02, 0.0, 0.08, 0.0, 0.04, -1.0, -1.0, -1.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(obs, np.array(expected, dtype=np.float32), rtol=0, atol=1e-7)
    # The paper scenario has no randomness: every seed gives the same start.
    obs2, info2 = env.reset(seed=99)
    assert np.array_equal(obs, obs2) and np.array_equal(info["state"], info2["state"])


def test_paper_dead_zone_applied_to_command(make_env):
    env = make_env("paper")
    env.reset(seed=0)
    actions = [
        [0.5, 0.5, 0.5],
        [-0.5, -0.5, -0.5],
        [0.11, 0.011, 0.021],  # just above b+
        [-0.13, -0.013, -0.025],  # just below b-
        [0.1, 0.01, 0.02],  # exactly b+
        [-0.125, -0.0125, -0.024],  # exactly b-
        [0.05, -0.005, 0.01],  # inside the zone
        [1.0, -1.0, 0.0],
    ]
    for action in actions:
        action = np.array(action)
        *_, info = env.step(action)
        np.testing.assert_allclose(info["tau_command"], action * ACTION_SCALE, rtol=1e-15, atol=0)
        expected = info["tau_command"] - np.clip(info["tau_command"], B_MINUS, B_PLUS)
        np.testing.assert_allclose(info["tau_applied"], expected, rtol=1e-12, atol=1e-12)


def test_small_heave_action_absorbed_by_dead_zone(make_env):
    env = make_env("paper")
    env.reset(seed=0)
    *_, info = env.step(np.array([0.0, 0.005, 0.0]))  # 1 N < b+ = 2 N
    assert info["tau_command"][1] == pytest.approx(1.0)
    assert np.array_equal(info["tau_applied"], np.zeros(3))


def test_reward_matches_documented_formula(make_env):
    env = make_env("paper")
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    prev = np.zeros(3)
    for _ in range(60):
        action = rng.uniform(-0.3, 0.3, 3)
        _, reward, terminated, truncated, info = env.step(action)
        _, z, theta, u, _, _ = info["state"]
        e = info["depth_ref"] - z
        expected = (
            1.0
            - 0.4 * min(abs(e) / 4.0, 1.0)
            - 0.2 * (1.0 - np.exp(-((e / 0.1) ** 2)))
            - 0.1 * min(abs(theta) / 0.5, 1.0)
            - 0.1 * min(abs(u - 2.0) / 1.0, 1.0)
            - 0.1 * float(action @ action) / 3.0
            - 0.1 * float((action - prev) @ (action - prev)) / 12.0
        )
        assert reward == pytest.approx(expected, abs=1e-12)
        prev = action
        if terminated or truncated:
            break


# --------------------------------------------------------------------------- episode end


def test_truncation_after_400_steps(make_env, wide_envelope):
    env = make_env("paper", envelope=wide_envelope)
    env.reset(seed=0)
    zero = np.zeros(3, dtype=np.float32)
    for i in range(1, 401):
        _, _, terminated, truncated, info = env.step(zero)
        assert terminated is False
        if i < 400:
            assert truncated is False, f"truncated early at step {i}"
    assert truncated is True
    assert info["time"] == pytest.approx(20.0, abs=1e-9)
    assert info["termination"] is None
    with pytest.raises(ResetNeededError) as exc_info:
        env.step(zero)
    assert isinstance(exc_info.value, ValueError)
    # A reset starts over.
    _, info = env.reset()
    assert info["time"] == 0.0
    env.step(zero)


def test_random_episodes_rewards_and_termination_reasons(make_env, termination_reasons):
    env = make_env("randomized")
    for seed in range(3):
        env.reset(seed=seed)
        env.action_space.seed(seed)
        for _ in range(400):
            _, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert 0.0 <= reward <= 1.0
            if terminated:
                assert info["termination"] in termination_reasons
            else:
                assert info["termination"] is None
            if terminated or truncated:
                break


# --------------------------------------------------------------------------- actions


def test_observation_holds_the_clipped_previous_action(make_env):
    # Clipping itself (any env, any configuration) is in test_contract_single.py.
    env = make_env("randomized")
    env.reset(seed=11)
    obs, *_ = env.step(np.array([5.0, -7.0, 100.0]))
    assert np.array_equal(obs[-3:], np.array([1.0, -1.0, 1.0], dtype=np.float32))


@settings(max_examples=25, deadline=None)
@given(
    action=st.lists(
        st.floats(min_value=-1e12, max_value=1e12, allow_nan=False, allow_infinity=False),
        min_size=3,
        max_size=3,
    )
)
def test_any_finite_action_equals_its_clipped_value(action):
    raw = AUVDepthEnv("randomized")
    clipped = AUVDepthEnv("randomized")
    raw.reset(seed=2)
    clipped.reset(seed=2)
    obs_a, r_a, term_a, trunc_a, info_a = raw.step(np.array(action))
    obs_b, r_b, term_b, trunc_b, info_b = clipped.step(np.clip(action, -1.0, 1.0))
    assert np.array_equal(obs_a, obs_b)
    assert r_a == r_b and term_a is term_b and trunc_a is trunc_b
    assert np.array_equal(info_a["tau_command"], info_b["tau_command"])
    assert np.array_equal(info_a["state"], info_b["state"])


# --------------------------------------------------------------------------- divergence


def test_divergence_terminates_with_finite_observation(make_env, scenario):
    env = make_env(scenario, action={"scale": [1e300, 1e300, 1e300]})
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.ones(3))
    assert terminated is True and truncated is False
    assert info["termination"] == "diverged"
    assert obs.dtype == np.float32
    assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
    assert np.all(np.isfinite(info["state"]))
    # A diverged step gets the minimum reward, 1 - sum(weights) = 0 by default.
    assert reward == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ResetNeededError):
        env.step(np.zeros(3))
    obs, _ = env.reset()
    assert np.all(np.isfinite(obs))
