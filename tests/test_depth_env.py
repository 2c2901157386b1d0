"""``AUVDepth-v0`` through its Python surface: API conformance, spaces, info, seeding, dynamics contracts."""

from __future__ import annotations

import copy
import pickle
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces
from hypothesis import given, settings
from hypothesis import strategies as st

import auv_gym
from auv_gym.envs.depth import AUVDepthEnv
from auv_gym.errors import ResetNeededError

B_MINUS = np.array([-2.5, -2.5, -1.2])
B_PLUS = np.array([2.0, 2.0, 1.0])
ACTION_SCALE = np.array([20.0, 200.0, 50.0])


# --------------------------------------------------------------------------- API checkers


def test_gymnasium_env_checker_passes_without_warnings(scenario):
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("AUVDepth-v0", scenario=scenario)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_sb3_env_checker_passes_without_warnings(scenario):
    # CI installs stable-baselines3 (the `train` extra); skip only on bare local setups.
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")

    env = gymnasium.make("AUVDepth-v0", scenario=scenario)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []
    env.close()


# --------------------------------------------------------------------------- registration and spaces


def test_registered_on_import():
    assert "AUVDepth-v0" in gymnasium.registry
    assert "AUVDepth-v0" in auv_gym.ENV_IDS
    # Truncation is the env's own (episode_time), not a TimeLimit wrapper's.
    assert gymnasium.spec("AUVDepth-v0").max_episode_steps is None


@pytest.mark.parametrize("env_id", ["AUVDepth-v0", "auv_gym:AUVDepth-v0"])
def test_make_spaces_and_first_observation(env_id):
    env = gymnasium.make(env_id)
    assert isinstance(env.unwrapped, AUVDepthEnv)
    assert env.action_space == spaces.Box(-1.0, 1.0, (3,), np.float32)
    obs_space = env.observation_space
    assert isinstance(obs_space, spaces.Box)
    assert obs_space.dtype == np.float32
    assert obs_space.shape == (12,)  # 9 + 3 preview times by default
    assert np.all(obs_space.low == -5.0) and np.all(obs_space.high == 5.0)

    obs, info = env.reset(seed=0)
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32
    assert obs_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.dtype == np.float32 and obs_space.contains(obs)
    assert isinstance(reward, float)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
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
    assert set(step_info) == set(reset_info)
    assert step_info["time"] == pytest.approx(env.control_dt)
    assert step_info["episode_seed"] == reset_info["episode_seed"]


# --------------------------------------------------------------------------- seeding and determinism


def test_same_seed_same_actions_bit_identical(make_env, rollout, assert_same_transitions, wide_envelope):
    # A full 400-step episode (the wide envelope forbids early termination), then the
    # automatic reset without a seed and part of a second episode.
    a = rollout(make_env("randomized", envelope=wide_envelope), seed=123, n_steps=450, action_range=0.3)
    b = rollout(make_env("randomized", envelope=wide_envelope), seed=123, n_steps=450, action_range=0.3)
    assert_same_transitions(a, b)

    # The first episode ran to truncation and a second, different one followed.
    assert len(a[400]) == 5 and a[400][3] is True and a[400][2] is False
    assert len(a[401]) == 2  # the unseeded reset
    assert a[401][1]["episode_seed"] != a[0][1]["episode_seed"]
    assert a[401][1]["time"] == 0.0


def test_same_seed_bit_identical_with_terminations(make_env, rollout, assert_same_transitions):
    # Full-range random actions end episodes early: several unseeded resets in a row.
    a = rollout(make_env("randomized"), seed=7, n_steps=600)
    b = rollout(make_env("randomized"), seed=7, n_steps=600)
    assert sum(len(t) == 2 for t in a) >= 2
    assert_same_transitions(a, b)


def test_different_seeds_differ(make_env):
    env = make_env("randomized")
    obs0, info0 = env.reset(seed=0)
    obs1, info1 = env.reset(seed=1)
    assert info0["episode_seed"] != info1["episode_seed"]
    assert not np.array_equal(obs0, obs1)
    assert not np.array_equal(info0["state"], info1["state"])


def test_reset_with_same_seed_repeats_episode(make_env, rollout, assert_same_transitions):
    env = make_env("randomized")
    first = rollout(env, seed=42, n_steps=120)
    env.reset()  # an unseeded episode in between must not matter
    env.step(np.ones(3))
    second = rollout(env, seed=42, n_steps=120)
    assert_same_transitions(first, second)


def test_unseeded_resets_continue_the_sequence(make_env):
    env = make_env("randomized")
    seeds = [env.reset(seed=5)[1]["episode_seed"]] + [env.reset()[1]["episode_seed"] for _ in range(4)]
    assert len(set(seeds)) == len(seeds)
    other = make_env("randomized")
    again = [other.reset(seed=5)[1]["episode_seed"]] + [other.reset()[1]["episode_seed"] for _ in range(4)]
    assert seeds == again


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


def test_step_after_end_through_make_raises_package_error(wide_envelope):
    env = gymnasium.make("AUVDepth-v0", scenario="paper", episode_time=0.1, envelope=wide_envelope)
    env.reset(seed=0)
    env.step(np.zeros(3, dtype=np.float32))
    *_, truncated, _ = env.step(np.zeros(3, dtype=np.float32))
    assert truncated is True
    with pytest.raises(ResetNeededError):
        env.step(np.zeros(3, dtype=np.float32))
    env.close()


def test_random_episodes_rewards_and_observations_bounded(make_env, termination_reasons):
    env = make_env("randomized")
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        env.action_space.seed(seed)
        for _ in range(400):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert obs.dtype == np.float32
            assert np.all(np.isfinite(obs))
            assert env.observation_space.contains(obs)
            assert 0.0 <= reward <= 1.0
            if terminated:
                assert info["termination"] in termination_reasons
            else:
                assert info["termination"] is None
            if terminated or truncated:
                break


# --------------------------------------------------------------------------- actions


def test_out_of_range_actions_are_clipped(make_env, assert_same_transitions):
    big = make_env("randomized")
    unit = make_env("randomized")
    a = [big.reset(seed=11)]
    b = [unit.reset(seed=11)]
    for _ in range(5):
        a.append(big.step(np.array([5.0, -7.0, 100.0])))
        b.append(unit.step(np.array([1.0, -1.0, 1.0])))
    assert_same_transitions(a, b)
    assert np.array_equal(a[-1][0][-3:], np.array([1.0, -1.0, 1.0], dtype=np.float32))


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


@pytest.mark.parametrize(
    "action",
    [
        np.zeros(3, dtype=np.float16),
        np.zeros(3, dtype=np.float32),
        np.zeros(3, dtype=np.int8),
        np.zeros(3, dtype=np.uint16),
        [0, 0, 0],
        (0.0, 0.0, 0.0),
        np.zeros(6)[::2],  # non-contiguous view
        np.zeros(3, dtype=">f8"),  # big-endian
    ],
    ids=["float16", "float32", "int8", "uint16", "int-list", "tuple", "strided", "big-endian"],
)
def test_real_numeric_action_forms_accepted(make_env, action):
    env = make_env("paper")
    reference = make_env("paper")
    env.reset(seed=0)
    reference.reset(seed=0)
    obs, reward, *_ = env.step(action)
    ref_obs, ref_reward, *_ = reference.step(np.zeros(3))
    assert np.array_equal(obs, ref_obs) and reward == ref_reward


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


# --------------------------------------------------------------------------- pickling


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_pickle_and_deepcopy_rebuild_same_env(make_env, rollout, assert_same_transitions, how):
    env = make_env("paper", plant={"mass": 35.0}, disturbance={"kind": "uniform"})
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert type(clone) is AUVDepthEnv and clone is not env
    assert clone.config == env.config
    assert clone.config["plant"]["mass"] == 35.0
    assert clone.observation_space == env.observation_space
    assert clone.action_space == env.action_space
    assert_same_transitions(rollout(env, seed=4, n_steps=30), rollout(clone, seed=4, n_steps=30))
    clone.close()


def test_pickle_of_made_env(rollout, assert_same_transitions):
    env = gymnasium.make("AUVDepth-v0", scenario="randomized", reward={"depth_weight": 0.5})
    clone = pickle.loads(pickle.dumps(env))
    assert clone.unwrapped.config == env.unwrapped.config
    assert_same_transitions(rollout(env, seed=8, n_steps=20), rollout(clone, seed=8, n_steps=20))
    env.close()
    clone.close()

