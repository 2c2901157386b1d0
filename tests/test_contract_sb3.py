"""The stable-baselines3 adapter of every registered env (``auv_gym.sb3.SB3_VEC_ENVS``,
``make_sb3_vec_env``) on the native batch, written once.

The reference is SB3's own ``DummyVecEnv`` over N single ``gymnasium.make(env_id)``
envs, seeded the same way (``seed(s)`` then ``reset()``: env i gets ``s + i``). Every
test runs on each env of ``auv_gym.registry``, most with each configuration derived
from its registry line (``env_config``, see conftest.py).
"""

from __future__ import annotations

import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

# stable-baselines3 is the ``train`` extra; CI installs it, so these tests run there.
pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv  # noqa: E402

import auv_gym  # noqa: E402
from auv_gym.errors import ActionError, ActionTypeError, ConfigError, UnknownConfigKeyError  # noqa: E402
from auv_gym.registry import ENV_IDS, SPECS  # noqa: E402
from auv_gym.sb3 import SB3_VEC_ENVS, make_sb3_vec_env  # noqa: E402

EVERY_ENV = pytest.mark.parametrize("env_id", ENV_IDS)
N = 4
SEED = 3


def make_pair(env_id: str, num_envs: int = N, threads: int = 1, **config: Any) -> tuple[VecEnv, DummyVecEnv]:
    adapter = make_sb3_vec_env(env_id, num_envs, threads=threads, **config)
    reference = DummyVecEnv([lambda: gym.make(env_id, **config)] * num_envs)
    return adapter, reference


def same_value(x: Any, y: Any) -> bool:
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        both = isinstance(x, np.ndarray) and isinstance(y, np.ndarray)
        return both and x.dtype == y.dtype and np.array_equal(x, y)
    return type(x) is type(y) and x == y


def assert_same_info(got: dict[str, Any], want: dict[str, Any], where: str) -> None:
    """Same keys (``TimeLimit.truncated`` in every info, as DummyVecEnv writes it) and
    bit-identical values of the same types."""
    assert got.keys() == want.keys(), f"{where}: keys {sorted(got)} != {sorted(want)}"
    for key in got:
        assert same_value(got[key], want[key]), f"{where}[{key!r}]: {got[key]!r} != {want[key]!r}"


def assert_same_reset(adapter: VecEnv, reference: VecEnv) -> np.ndarray:
    obs, r_obs = adapter.reset(), reference.reset()
    assert obs.dtype == r_obs.dtype == np.float32 and np.array_equal(obs, r_obs), "reset observations differ"
    for i in range(adapter.num_envs):
        assert_same_info(adapter.reset_infos[i], reference.reset_infos[i], f"reset_infos[{i}]")
    return obs


def step_both(adapter: VecEnv, reference: VecEnv, actions: np.ndarray, t: int = -1) -> tuple:
    got = adapter.step(actions.copy())
    obs, rew, dones, infos = got
    r_obs, r_rew, r_dones, r_infos = reference.step(actions.copy())
    assert obs.dtype == r_obs.dtype == np.float32
    assert np.array_equal(obs, r_obs), f"step {t}: observations differ"
    # SB3 keeps rewards as float32: exact equality after the cast.
    assert rew.dtype == np.float32 and np.array_equal(rew, r_rew.astype(np.float32)), f"step {t}: rewards"
    assert dones.dtype == np.bool_ and np.array_equal(dones, r_dones), f"step {t}: dones {dones} != {r_dones}"
    assert isinstance(infos, (list, tuple)) and len(infos) == adapter.num_envs
    for i in range(adapter.num_envs):
        assert_same_info(infos[i], r_infos[i], f"step {t} infos[{i}]")
        if dones[i]:
            term_obs = infos[i]["terminal_observation"]
            assert term_obs.dtype == np.float32 and term_obs.shape == adapter.observation_space.shape
            assert not np.array_equal(term_obs, obs[i])
        else:
            assert "terminal_observation" not in infos[i]
        assert_same_info(adapter.reset_infos[i], reference.reset_infos[i], f"step {t} reset_infos[{i}]")
    return got


def run_both(adapter: VecEnv, reference: VecEnv, n_steps: int, action_seed: int = 0) -> tuple[int, int]:
    """Random actions on both; returns the (terminations, truncations) seen."""
    rng = np.random.default_rng(action_seed)
    terminations = truncations = 0
    for t in range(n_steps):
        actions = rng.uniform(-1, 1, (adapter.num_envs, *adapter.action_space.shape)).astype(np.float32)
        _, _, dones, infos = step_both(adapter, reference, actions, t)
        for i in np.flatnonzero(dones):
            truncations += infos[i]["TimeLimit.truncated"]
            terminations += not infos[i]["TimeLimit.truncated"]
    return terminations, truncations


# --------------------------------------------------------------------------- bit for bit against DummyVecEnv


@pytest.mark.parametrize("threads", [1, 2])
def test_matches_dummy_vec_env_over_autoresets(env_id, env_config, threads, short):
    adapter, reference = make_pair(env_id, threads=threads, **short, **env_config)
    assert type(adapter) is SB3_VEC_ENVS[env_id]
    assert type(adapter).__name__ == f"{SPECS[env_id].stem}SB3VecEnv"
    assert adapter.observation_space == reference.observation_space
    assert adapter.action_space == reference.action_space
    assert adapter.seed(SEED) == reference.seed(SEED) == [SEED + i for i in range(N)]
    assert_same_reset(adapter, reference)
    _, truncations = run_both(adapter, reference, n_steps=16, action_seed=1)
    assert truncations >= 3 * N
    # A reset without a new seed continues the seed sequences.
    assert_same_reset(adapter, reference)
    run_both(adapter, reference, n_steps=7, action_seed=2)


@pytest.mark.parametrize("threads", [1, 2])
def test_matches_dummy_vec_env_with_early_terminations(env_id, env_config, threads, terminating):
    adapter, reference = make_pair(env_id, threads=threads, **env_config, **terminating(env_id, env_config))
    adapter.seed(SEED)
    reference.seed(SEED)
    assert_same_reset(adapter, reference)
    terminations, truncations = run_both(adapter, reference, n_steps=30, action_seed=1)
    assert terminations > 0, "no early termination: the test no longer covers that path"
    assert truncations > 0


@EVERY_ENV
def test_max_episode_steps_matches_time_limit(env_id):
    adapter = make_sb3_vec_env(env_id, N, max_episode_steps=4)
    reference = DummyVecEnv([lambda: gym.make(env_id, max_episode_steps=4)] * N)
    adapter.seed(SEED)
    reference.seed(SEED)
    assert_same_reset(adapter, reference)
    rng = np.random.default_rng(0)
    for t in range(9):
        actions = rng.uniform(-1, 1, (N, *adapter.action_space.shape)).astype(np.float32)
        _, _, dones, infos = step_both(adapter, reference, actions, t)
        assert dones.all() == (t in (3, 7)) and dones.any() == dones.all()
        if dones.all():
            assert all(info["TimeLimit.truncated"] for info in infos)


@EVERY_ENV
def test_make_sb3_vec_env_and_its_errors(env_id):
    adapter = make_sb3_vec_env(env_id, 2)
    assert type(adapter) is SB3_VEC_ENVS[env_id] and adapter.num_envs == 2
    assert SB3_VEC_ENVS.keys() == SPECS.keys()
    assert getattr(auv_gym.sb3, f"{SPECS[env_id].stem}SB3VecEnv") is SB3_VEC_ENVS[env_id]
    with pytest.raises(ConfigError) as exc_info:
        make_sb3_vec_env(env_id.replace("-v", "-x"))
    assert exc_info.value.field == "env_id"
    for num_envs in (0, -1, 1.5, True):
        with pytest.raises(ConfigError) as exc_info:
            make_sb3_vec_env(env_id, num_envs)
        assert exc_info.value.field == "num_envs"
    with pytest.raises(UnknownConfigKeyError) as exc_info:
        make_sb3_vec_env(env_id, 2, not_a_key=1)
    assert exc_info.value.field == "not_a_key"


# --------------------------------------------------------------------------- seeding


@EVERY_ENV
def test_constructor_seed_seeds_first_reset(env_id):
    a = make_sb3_vec_env(env_id, N, seed=SEED)
    b, reference = make_pair(env_id)
    b.seed(SEED)
    reference.seed(SEED)
    obs = a.reset()
    assert np.array_equal(obs, b.reset()) and np.array_equal(obs, reference.reset())


@EVERY_ENV
def test_seed_applies_at_next_reset_only(env_id, short):
    adapter, reference = make_pair(env_id, **short)
    adapter.seed(SEED)
    reference.seed(SEED)
    assert_same_reset(adapter, reference)
    # seed() alone changes nothing now: the running episodes go on as the reference's.
    adapter.seed(SEED + 100)
    reference.seed(SEED + 100)
    run_both(adapter, reference, n_steps=12)
    # The next reset uses it ...
    seeded = assert_same_reset(adapter, reference)
    assert np.array_equal(seeded, make_sb3_vec_env(env_id, N, seed=SEED + 100, **short).reset())
    # ... and only that one: the reset after continues the sequence instead of repeating it.
    again = assert_same_reset(adapter, reference)
    assert not np.array_equal(again, seeded)


@EVERY_ENV
def test_unseeded_reset_is_random_and_finite(env_id):
    a, b = make_sb3_vec_env(env_id, N), make_sb3_vec_env(env_id, N)
    obs_a, obs_b = a.reset(), b.reset()
    assert obs_a.shape == (N, *a.observation_space.shape)
    assert np.all(np.isfinite(obs_a))
    assert not np.array_equal(obs_a, obs_b)


# --------------------------------------------------------------------------- the rest of the VecEnv protocol


@EVERY_ENV
def test_attribute_access(env_id):
    controllers = SPECS[env_id].controllers
    config = {"base_controller": controllers[0]} if controllers else {}
    adapter, reference = make_pair(env_id, **config)
    control_dt = gym.make(env_id).unwrapped.control_dt
    assert adapter.get_attr("render_mode") == [None] * N == reference.get_attr("render_mode")
    assert adapter.get_attr("observation_space") == [adapter.observation_space] * N
    assert adapter.get_attr("action_space", indices=[1, 2]) == [adapter.action_space] * 2
    assert adapter.get_attr("control_dt") == reference.get_attr("control_dt") == [control_dt] * N
    assert adapter.get_attr("config", indices=0) == reference.get_attr("config", indices=0)
    assert all(adapter.get_attr("config", 1)[0][k] == v for k, v in config.items())

    adapter.set_attr("tag", "all")
    adapter.set_attr("tag", "odd", indices=[1, 3])
    adapter.set_attr("tag", "two", indices=2)
    assert adapter.get_attr("tag") == ["all", "odd", "two", "odd"]
    assert adapter.get_attr("tag", indices=[3, 0]) == ["odd", "all"]

    # A method of the env, called per index, returns one value each.
    assert adapter.env_method("get_wrapper_attr", "control_dt") == [control_dt] * N
    assert adapter.env_method("get_wrapper_attr", "control_dt", indices=[0, 2]) == [control_dt] * 2
    sampled = adapter.env_method("get_wrapper_attr", "action_space", indices=1)[0].sample()
    assert adapter.action_space.contains(sampled)

    assert adapter.env_is_wrapped(gym.Wrapper) == [False] * N
    assert adapter.env_is_wrapped(gym.wrappers.TimeLimit, indices=[0, 1]) == [False, False]
    assert adapter.get_images() == [None] * N


@EVERY_ENV
def test_observations_handed_out_are_never_overwritten(env_id, terminating):
    adapter = make_sb3_vec_env(env_id, N, seed=SEED, **terminating(env_id))
    kept: list[tuple[np.ndarray, np.ndarray]] = []
    obs = adapter.reset()
    kept.append((obs, obs.copy()))
    rng = np.random.default_rng(0)
    n_terminal = 0
    for _ in range(25):
        actions = rng.uniform(-1, 1, (N, *adapter.action_space.shape)).astype(np.float32)
        obs, rew, dones, infos = adapter.step(actions)
        kept += [(obs, obs.copy()), (rew, rew.copy()), (dones, dones.copy())]
        for i in range(N):
            kept.append((infos[i]["state"], infos[i]["state"].copy()))
            if "terminal_observation" in infos[i]:
                n_terminal += 1
                kept.append((infos[i]["terminal_observation"], infos[i]["terminal_observation"].copy()))
        for row in adapter.reset_infos:
            kept.append((row["state"], row["state"].copy()))
    assert n_terminal >= N
    for k, (arr, copy) in enumerate(kept):
        assert np.array_equal(arr, copy), f"array {k} handed out earlier was overwritten"
    # No two live observation arrays share memory.
    obs_arrays = [arr for arr, _ in kept if arr.dtype == np.float32 and arr.ndim == 2]
    for j in range(1, len(obs_arrays)):
        assert not np.shares_memory(obs_arrays[j - 1], obs_arrays[j])


def test_bad_actions_raise_and_leave_the_batch_unchanged(env_id, env_config, short):
    adapter, reference = make_pair(env_id, **short, **env_config)
    adapter.seed(SEED)
    reference.seed(SEED)
    assert_same_reset(adapter, reference)
    with pytest.raises(RuntimeError):
        adapter.step_wait()  # without step_async
    run_both(adapter, reference, n_steps=4)  # the last step of the episode comes next
    n = adapter.action_space.shape[0]
    nan_last = np.zeros((N, n), np.float32)
    nan_last[-1, -1] = np.nan
    other_lengths = sorted({v.length for v in SPECS[env_id].residual_variants.values()} - {n})
    bad_actions = [
        (np.zeros((N, n + 1), np.float32), ActionError),
        (np.zeros((N - 1, n), np.float32), ActionError),
        (nan_last, ActionError),
        (np.full((N, n), np.inf, np.float32), ActionError),
        (np.full((N, n), "a"), ActionTypeError),
        (np.zeros((N, n), complex), ActionTypeError),
        *((np.zeros((N, length), np.float32), ActionError) for length in other_lengths),
    ]
    for bad, error in bad_actions:
        with pytest.raises(error):
            adapter.step(bad)
    _, truncations = run_both(adapter, reference, n_steps=10, action_seed=7)
    assert truncations == 2 * N


def test_pickle_round_trip(env_id, env_scenario, env_config, short):
    adapter = make_sb3_vec_env(
        env_id, 3, scenario=env_scenario, seed=SEED, threads=2, max_episode_steps=4, **short, **env_config
    )
    clone = pickle.loads(pickle.dumps(adapter))  # before the first reset: the pending seed travels
    assert type(clone) is type(adapter) and clone.num_envs == 3
    assert clone.observation_space == adapter.observation_space and clone.action_space == adapter.action_space
    assert clone.get_attr("config", 0) == adapter.get_attr("config", 0)
    assert np.array_equal(clone.reset(), adapter.reset())
    rng = np.random.default_rng(0)
    shape = (3, *adapter.action_space.shape)
    for _ in range(3):
        adapter.step(rng.uniform(-1, 1, shape))
    clone = pickle.loads(pickle.dumps(adapter))  # mid-episode: continues bit for bit, autoresets included
    dones = 0
    for t in range(9):
        actions = rng.uniform(-1, 1, shape)
        obs, rew, done, infos = adapter.step(actions)
        c_obs, c_rew, c_done, c_infos = clone.step(actions)
        assert np.array_equal(obs, c_obs) and np.array_equal(rew, c_rew) and np.array_equal(done, c_done), t
        for i in range(3):
            assert_same_info(c_infos[i], infos[i], f"step {t} infos[{i}]")
            assert_same_info(clone.reset_infos[i], adapter.reset_infos[i], f"step {t} reset_infos[{i}]")
        dones += int(done.sum())
    assert dones >= 3
