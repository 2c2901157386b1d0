"""The Gymnasium contract of every registered single env, written once.

Every test runs on each env of ``auv_gym.registry`` (``env_id``), most of them with
each configuration derived from its registry line (``env_config``: plain, and the
last base controller with each residual variant; see ``registry_configs`` in
conftest.py), so a new env is covered by adding its ``EnvSpec``. What is particular
to one env (its physics, documented observation layout and info keys, error field
paths of its own sections) stays in ``test_depth_env.py`` / ``test_rov_env.py`` /
``test_bad_input.py``; the configuration errors of every key are in ``test_contract_config.py``.

Bad input must raise the package's own exception classes: ``pyo3_runtime.PanicException``
derives from ``BaseException``, so it would escape ``pytest.raises`` and fail the test.
"""

from __future__ import annotations

import copy
import math
import pickle
import warnings
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium import spaces

import auv_gym
from auv_gym.errors import ActionError, ActionTypeError, ResetNeededError
from auv_gym.registry import ENV_IDS, SPECS

EVERY_ENV = pytest.mark.parametrize("env_id", ENV_IDS)


def residual_length(env_id: str, config: dict[str, Any]) -> int | None:
    """The action length the registry gives ``config`` (None without a base controller)."""
    if "base_controller" not in config:
        return None
    rest = {k: v for k, v in config.items() if k != "base_controller"}
    return next(v.length for v in SPECS[env_id].residual_variants.values() if v.kwargs == rest)


def continue_steps(env: Any, rng: np.random.Generator, n: int) -> list[tuple]:
    """``n`` uniform random steps; an ended episode is reset without a seed (recorded)."""
    out: list[tuple] = []
    for _ in range(n):
        step = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


# --------------------------------------------------------------------------- API checkers


def test_gymnasium_env_checker_passes_without_warnings(env_id, env_scenario, env_config):
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(env_id, scenario=env_scenario, **env_config)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # Render modes are checked below and in test_render.py (check_env's render check headless too).
        check_env(env.unwrapped, skip_render_check=True)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_gymnasium_render_checker_passes_in_rgb_array_mode(env_id, env_scenario):
    from gymnasium.utils.passive_env_checker import env_render_passive_checker

    env = gymnasium.make(env_id, scenario=env_scenario, render_mode="rgb_array")
    env.reset(seed=0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env_render_passive_checker(env.unwrapped)
    assert [str(w.message) for w in caught] == []
    env.close()


def test_sb3_env_checker_passes_without_warnings(env_id, env_scenario, env_config):
    # CI installs stable-baselines3 (the `train` extra); skip only on bare local setups.
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")

    env = gymnasium.make(env_id, scenario=env_scenario, **env_config)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env.unwrapped, warn=True)
    assert [str(w.message) for w in caught] == []
    env.close()


# --------------------------------------------------------------------------- registration and spaces


@EVERY_ENV
def test_registered_on_import(env_id, env_class):
    spec = SPECS[env_id]
    assert env_id in gymnasium.registry and env_id in auv_gym.ENV_IDS
    registered = gymnasium.spec(env_id)
    # Truncation is the env's own (episode_time), not a TimeLimit wrapper's.
    assert registered.max_episode_steps is None
    assert registered.entry_point == spec.entry_point == f"auv_gym.envs.{spec.module}:{spec.stem}Env"
    assert registered.vector_entry_point == spec.vector_entry_point == f"auv_gym.vector:{spec.stem}VectorEnv"
    assert env_class(env_id).__name__ == f"{spec.stem}Env"
    assert getattr(auv_gym.envs, f"{spec.stem}Env") is env_class(env_id)


@pytest.mark.parametrize("prefix", ["", "auv_gym:"], ids=["id", "module-id"])
def test_make_spaces_and_first_observation(env_id, env_config, prefix, env_class):
    env = gymnasium.make(prefix + env_id, **env_config)
    assert isinstance(env.unwrapped, env_class(env_id))
    # The default scenario, with the keywords on top.
    assert env.unwrapped.config == {**auv_gym.default_config(env_id), **env_config}
    act = env.action_space
    assert isinstance(act, spaces.Box) and act.dtype == np.float32 and len(act.shape) == 1
    assert np.all(act.low == -1.0) and np.all(act.high == 1.0)
    obs_space = env.observation_space
    assert isinstance(obs_space, spaces.Box) and obs_space.dtype == np.float32 and len(obs_space.shape) == 1
    clip = np.float32(env.unwrapped.config["observation"]["clip"])
    assert np.all(obs_space.high == clip) and np.all(obs_space.low == -clip) and 0 < clip < np.inf

    length = residual_length(env_id, env_config)
    if length is not None:
        plain = gymnasium.make(env_id)
        assert act.shape == (length,), "the registry's residual length is the action length"
        # The base command is observed: without the previous action the observation grows.
        assert obs_space.shape[0] - length > plain.observation_space.shape[0] - plain.action_space.shape[0]
        plain.close()

    obs, info = env.reset(seed=0)
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32 and obs_space.contains(obs)
    assert isinstance(info, dict)
    obs, reward, terminated, truncated, info = env.step(act.sample())
    assert obs.dtype == np.float32 and obs_space.contains(obs)
    assert isinstance(reward, float)
    assert isinstance(terminated, bool) and isinstance(truncated, bool)
    env.close()


# --------------------------------------------------------------------------- observations, rewards and info


def info_layout(info: dict[str, Any]) -> dict[str, Any]:
    """Each key's type, with the shape of arrays: what must not change within an env."""
    layout: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, np.ndarray):
            where = f"info[{key!r}]: {value.dtype} {value.shape}"
            assert value.dtype == np.float64 and value.ndim == 1, where
            assert np.all(np.isfinite(value)), f"info[{key!r}] = {value}"
            layout[key] = ("array", value.shape)
        elif key == "termination":
            assert value is None or isinstance(value, str), f"info['termination'] = {value!r}"
            layout[key] = "reason"
        else:
            assert type(value) in (float, int), f"info[{key!r}]: {type(value).__name__}"
            assert math.isfinite(value), f"info[{key!r}] = {value}"
            layout[key] = type(value).__name__
    return layout


def test_info_is_consistent_between_reset_and_step(env_id, env_scenario, env_config, make_bare, short):
    env = make_bare(env_id, env_scenario, **env_config, **short)
    obs, info = env.reset(seed=3)
    layout = info_layout(info)
    assert layout["time"] == "float" and info["time"] == 0.0
    assert info["termination"] is None
    assert isinstance(info["episode_seed"], int) and 0 <= info["episode_seed"] < 2**63
    if "base_controller" in env_config:
        plain_keys = set(make_bare(env_id, env_scenario).reset(seed=3)[1])
        assert plain_keys < set(info) and "base_command" in info
    rng = np.random.default_rng(0)
    steps = ends = 0
    for _ in range(12):
        obs, reward, terminated, truncated, step_info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert info_layout(step_info) == layout, "the info of a step differs in keys or layout from reset's"
        steps += 1
        assert step_info["time"] == pytest.approx(steps * env.control_dt, abs=1e-9)
        assert step_info["episode_seed"] == info["episode_seed"]
        assert (step_info["termination"] is not None) is terminated
        if terminated or truncated:
            ends += 1
            obs, info = env.reset()
            assert info_layout(info) == layout and info["time"] == 0.0 and info["termination"] is None
            steps = 0
    assert ends >= 2


def test_reward_is_the_sum_of_its_named_terms(env_id, env_config, make_bare, terminating):
    """Every env reports its weighted reward terms as ``reward_<term>`` in info (as
    Gymnasium's MuJoCo envs do), and the reward is their sum plus 1 (``shaped-v0``) or
    0 (``tracking-v1`` and ``-v2``: minus the objective), diverged and terminal steps included."""
    env = make_bare(env_id, **env_config, **terminating(env_id, env_config))
    base = 0.0 if str(env.config["reward"].get("kind")).startswith("tracking-") else 1.0
    _, info = env.reset(seed=1)
    terms = sorted(k for k in info if k.startswith("reward_"))
    assert len(terms) >= 2, f"{env_id} reports no reward terms"
    assert all(info[k] == 0.0 for k in terms), "reset reports a reward"
    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(60):
        _, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        assert all(info[k] <= 0.0 for k in terms), {k: info[k] for k in terms}
        assert reward == pytest.approx(base + sum(info[k] for k in terms), abs=1e-12)
        if terminated or truncated:
            ends += 1
            env.reset()
    assert ends >= 1


def test_observations_stay_in_space_over_random_episodes(env_id, env_config, make_bare, terminating):
    env = make_bare(env_id, **env_config, **terminating(env_id, env_config))
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    terminations = truncations = 0
    for _ in range(80):
        assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape
        assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert isinstance(reward, float) and math.isfinite(reward)
        assert terminated is True or terminated is False
        assert truncated is True or truncated is False
        terminations += terminated
        truncations += truncated and not terminated
        if terminated or truncated:
            obs, _ = env.reset()
    assert terminations > 0 and truncations > 0, (terminations, truncations)


# --------------------------------------------------------------------------- seeding and determinism


def test_same_seed_bit_identical_over_autoresets(
    env_id, env_config, make_bare, rollout, assert_same_transitions, short, terminating
):
    # Truncations only: every episode is 5 steps long.
    a = rollout(make_bare(env_id, **env_config, **short), seed=123, n_steps=22)
    b = rollout(make_bare(env_id, **env_config, **short), seed=123, n_steps=22)
    assert_same_transitions(a, b)
    resets = [t for t in a if len(t) == 2]
    assert len(resets) == 5 and len({t[1]["episode_seed"] for t in resets}) == 5
    assert a[5][3] is True and a[5][2] is False and a[5][4]["time"] == pytest.approx(0.25)
    assert len(a[6]) == 2 and a[6][1]["time"] == 0.0

    # Early terminations too: unseeded resets after episodes of every length.
    kwargs = {**env_config, **terminating(env_id, env_config)}
    a = rollout(make_bare(env_id, **kwargs), seed=7, n_steps=100)
    b = rollout(make_bare(env_id, **kwargs), seed=7, n_steps=100)
    assert sum(len(t) == 5 and t[2] for t in a) >= 2, "too few terminations to cover the path"
    assert_same_transitions(a, b)


def test_same_seed_bit_identical_over_a_full_episode(env_id, env_config, make_bare, rollout,
                                                     assert_same_transitions):
    # A whole default-length episode (an envelope 1000 times the default's forbids early
    # termination), then the automatic reset without a seed and part of a second episode.
    limits = auv_gym.default_config(env_id)["envelope"]
    wide = {"envelope": {k: v * 1e3 for k, v in limits.items() if k.startswith("max_")}}
    env = make_bare(env_id, **env_config, **wide)
    length = round(env.config["episode_time"] / env.control_dt)
    a = rollout(env, seed=123, n_steps=length + 30, action_range=0.3)
    b = rollout(make_bare(env_id, **env_config, **wide), seed=123, n_steps=length + 30, action_range=0.3)
    assert_same_transitions(a, b)
    assert all(len(t) == 5 and not (t[2] or t[3]) for t in a[1:length])
    assert a[length][3] is True and a[length][2] is False
    assert a[length][4]["time"] == pytest.approx(env.config["episode_time"], abs=1e-9)
    assert len(a[length + 1]) == 2 and a[length + 1][1]["time"] == 0.0  # the unseeded reset
    assert a[length + 1][1]["episode_seed"] != a[0][1]["episode_seed"]


@EVERY_ENV
def test_different_seeds_differ(env_id, make_bare):
    env = make_bare(env_id)
    obs0, info0 = env.reset(seed=0)
    obs1, info1 = env.reset(seed=1)
    assert info0["episode_seed"] != info1["episode_seed"]
    assert not np.array_equal(obs0, obs1)
    assert not np.array_equal(info0["state"], info1["state"])


@EVERY_ENV
def test_reset_with_same_seed_repeats_episode(env_id, make_bare, rollout, assert_same_transitions, short):
    env = make_bare(env_id, **short)
    first = rollout(env, seed=42, n_steps=14)
    env.reset()  # an unseeded episode in between must not matter
    env.step(np.ones(env.action_space.shape))
    second = rollout(env, seed=42, n_steps=14)
    assert_same_transitions(first, second)


@EVERY_ENV
def test_unseeded_resets_continue_the_sequence(env_id, make_bare):
    def seeds(env: Any) -> list[int]:
        return [env.reset(seed=5)[1]["episode_seed"]] + [env.reset()[1]["episode_seed"] for _ in range(4)]

    first = seeds(make_bare(env_id))
    assert len(set(first)) == 5
    assert first == seeds(make_bare(env_id))


@EVERY_ENV
def test_unseeded_first_reset_is_random(env_id, make_bare):
    infos = [make_bare(env_id).reset()[1] for _ in range(3)]
    assert len({info["episode_seed"] for info in infos}) == 3


# --------------------------------------------------------------------------- bad input: actions


@pytest.fixture
def started(make_bare):
    """``started(env_id, config)``: a bare env reset with seed 0."""

    def _started(env_id: str, config: dict[str, Any]) -> Any:
        env = make_bare(env_id, **config)
        env.reset(seed=0)
        return env

    return _started


def test_wrong_action_shape(env_id, env_config, started):
    env = started(env_id, env_config)
    n = env.action_space.shape[0]
    other_lengths = sorted({v.length for v in SPECS[env_id].residual_variants.values()} - {n})
    bad = [np.zeros(n - 1), np.zeros(n + 1), np.zeros((n, 1)), np.zeros((1, n)), 0.0, np.float32(0.5), [],
           [[0.0] * n], *(np.zeros(length) for length in other_lengths)]
    for action in bad:
        with pytest.raises(ActionError) as exc_info:
            env.step(action)
        assert isinstance(exc_info.value, ValueError)
        message = str(exc_info.value)
        assert f"({n},)" in message and str(np.shape(action)) in message, message


def test_non_numeric_action(env_id, env_config, started):
    env = started(env_id, env_config)
    n = env.action_space.shape[0]
    bad = {
        "str": "a" * n, "bytes": b"a" * n, "str-list": ["a"] * n,
        "str-array": np.array([str(i) for i in range(n)]),
        "object-array": np.zeros(n, dtype=object), "complex-array": np.zeros(n, dtype=complex),
        "complex-list": [1j] + [0.0] * (n - 1), "None": None, "dict": {"a": 1},
        "huge-int": [2**70] + [0] * (n - 1),  # beyond int64: NumPy makes it an object array
        "object-list": [object()] + [0.0] * (n - 1), "ragged": [0.0, [1.0, 2.0]] + [0.0] * (n - 1),
    }
    for name, action in bad.items():
        with pytest.raises(ActionTypeError) as exc_info:
            env.step(action)
        assert isinstance(exc_info.value, TypeError), name
        assert "action" in str(exc_info.value), name


def test_non_finite_action(env_id, env_config, started):
    env = started(env_id, env_config)
    n = env.action_space.shape[0]
    for index in range(n):
        for bad in (np.nan, np.inf, -np.inf, 1e400):  # a Python float overflow is inf
            action = [0.0] * n
            action[index] = bad
            for form in (action, np.array(action, dtype=np.float32)):
                with pytest.raises(ActionError) as exc_info:
                    env.step(form)
                assert isinstance(exc_info.value, ValueError)
                assert f"action[{index}]" in str(exc_info.value), str(exc_info.value)


def test_bad_actions_do_not_corrupt_the_episode(env_id, env_config, make_bare, assert_same_transitions):
    env, reference = make_bare(env_id, **env_config), make_bare(env_id, **env_config)
    env.reset(seed=9)
    reference.reset(seed=9)
    n = env.action_space.shape[0]
    for bad in ([np.nan] + [0.0] * (n - 1), np.zeros(n + 1), "x", [0.0] * (n - 1) + [np.inf]):
        with pytest.raises((ActionError, ActionTypeError)):
            env.step(bad)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (5, n))
    got, want = [env.step(a) for a in actions], [reference.step(a) for a in actions]
    assert_same_transitions(got, want)
    assert got[0][4]["time"] == pytest.approx(env.control_dt)


def test_out_of_range_actions_are_clipped(env_id, env_config, make_bare, assert_same_transitions):
    big, unit = make_bare(env_id, **env_config), make_bare(env_id, **env_config)
    a, b = [big.reset(seed=11)], [unit.reset(seed=11)]
    n = big.action_space.shape[0]
    signs = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    for scale in (5.0, 100.0, 1e30):
        a.append(big.step(signs * scale))
        b.append(unit.step(signs))
    assert_same_transitions(a, b)


def test_real_numeric_action_forms_accepted(env_id, env_config, make_bare):
    n = make_bare(env_id, **env_config).action_space.shape[0]
    forms = {
        "float16": np.zeros(n, np.float16), "float32": np.zeros(n, np.float32), "int8": np.zeros(n, np.int8),
        "uint16": np.zeros(n, np.uint16), "int-list": [0] * n, "tuple": (0.0,) * n,
        "strided": np.zeros(2 * n)[::2],
        "big-endian": np.zeros(n, ">f8"),
    }
    reference = make_bare(env_id, **env_config)
    reference.reset(seed=0)
    ref_obs, ref_reward, *_ = reference.step(np.zeros(n))
    for name, action in forms.items():
        env = make_bare(env_id, **env_config)
        env.reset(seed=0)
        obs, reward, *_ = env.step(action)
        assert np.array_equal(obs, ref_obs) and reward == ref_reward, name


@EVERY_ENV
def test_bad_action_through_make_raises_package_error(env_id):
    env = gymnasium.make(env_id)
    env.reset(seed=0)
    n = env.action_space.shape[0]
    with pytest.raises(ActionError):
        env.step(np.zeros(n + 1, dtype=np.float32))
    with pytest.raises(ActionError):
        env.step(np.full(n, np.nan, dtype=np.float32))
    with pytest.raises(ActionTypeError):
        env.step("abc")
    env.close()


# --------------------------------------------------------------------------- episode bookkeeping


@EVERY_ENV
def test_step_before_reset(env_id, make_bare):
    env = make_bare(env_id)  # the bare class, no OrderEnforcing wrapper
    n = env.action_space.shape[0]
    with pytest.raises(ResetNeededError) as exc_info:
        env.step(np.zeros(n))
    assert isinstance(exc_info.value, ValueError) and "reset" in str(exc_info.value)
    # The error is about the call, not the action: a bad action before reset still fails cleanly.
    with pytest.raises((ResetNeededError, ActionError)):
        env.step(np.zeros(n + 1))
    # A copy of an env never reset must be reset too ...
    for clone in (pickle.loads(pickle.dumps(env)), copy.deepcopy(env)):
        with pytest.raises(ResetNeededError):
            clone.step(np.zeros(n))
    # ... and a copy mid-episode continues the episode.
    env.reset(seed=0)
    clone = pickle.loads(pickle.dumps(env))
    assert np.array_equal(clone.step(np.zeros(n))[0], env.step(np.zeros(n))[0])


def test_step_after_the_end_needs_a_reset(env_id, env_config, make_bare, short, terminating):
    env = make_bare(env_id, **env_config, **short)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    env.reset(seed=0)
    for i in range(1, 6):
        _, _, terminated, truncated, info = env.step(zero)
        assert terminated is False and truncated is (i == 5), f"step {i}"
    assert info["time"] == pytest.approx(0.25, abs=1e-9) and info["termination"] is None
    with pytest.raises(ResetNeededError) as exc_info:
        env.step(zero)
    assert isinstance(exc_info.value, ValueError)
    _, info = env.reset()  # a reset starts over
    assert info["time"] == 0.0
    env.step(zero)

    # After an early termination too.
    env = make_bare(env_id, **env_config, **terminating(env_id, env_config))
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        if terminated:
            break
        if truncated:
            env.reset()
    assert terminated, "no episode terminated early"
    with pytest.raises(ResetNeededError):
        env.step(zero)


@EVERY_ENV
def test_step_after_the_end_through_make_raises_package_error(env_id):
    env = gymnasium.make(env_id, episode_time=0.1)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    env.step(zero)
    assert env.step(zero)[3] is True
    with pytest.raises(ResetNeededError):
        env.step(zero)
    env.close()


# --------------------------------------------------------------------------- pickling


def half_first_reward_weight(env_id: str) -> dict[str, Any]:
    """A nested override (the first reward weight halved), so copies must carry nested keys."""
    reward = auv_gym.default_config(env_id)["reward"]
    key = next(k for k, v in reward.items() if type(v) is float and k.endswith("weight"))
    return {"reward": {key: reward[key] / 2}}


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_pickle_and_deepcopy_mid_episode_continue(env_id, env_scenario, env_config, make_bare, short, how,
                                                   assert_same_transitions):
    override = half_first_reward_weight(env_id)
    env = make_bare(env_id, env_scenario, **env_config, **short, **override)
    env.reset(seed=4)
    continue_steps(env, np.random.default_rng(0), 7)  # mid-way through the second episode
    clone = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    assert type(clone) is type(env) and clone is not env
    assert clone.config == env.config
    (section, values), = override.items()
    assert all(clone.config[section][k] == v for k, v in values.items())
    assert clone.observation_space == env.observation_space and clone.action_space == env.action_space
    original = continue_steps(env, np.random.default_rng(1), 12)
    copied = continue_steps(clone, np.random.default_rng(1), 12)
    assert sum(len(t) == 2 for t in original) >= 2
    assert_same_transitions(copied, original)
    # A copy of a copy, reset with a seed, repeats the original's episode too.
    assert_same_transitions([copy.deepcopy(clone).reset(seed=8)], [env.reset(seed=8)])
    clone.close()


@EVERY_ENV
def test_pickle_of_made_env(env_id, rollout, assert_same_transitions, short):
    env = gymnasium.make(env_id, **short, **half_first_reward_weight(env_id))
    clone = pickle.loads(pickle.dumps(env))
    assert clone.unwrapped.config == env.unwrapped.config
    assert_same_transitions(rollout(env, seed=8, n_steps=12), rollout(clone, seed=8, n_steps=12))
    env.close()
    clone.close()
