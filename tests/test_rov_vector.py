"""The batched ``ROVPositioning-v0`` adapters: the native Gymnasium vector env
(``gymnasium.make_vec(..., "vector_entry_point")``) against ``SyncVectorEnv`` of single
envs, and the SB3 adapter ``ROVPositioningSB3VecEnv`` against ``DummyVecEnv``, both bit
for bit over autoresets (compact mirrors of ``test_vector.py`` and ``test_sb3_adapter.py``)."""

from __future__ import annotations

import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import auv_gym
from auv_gym.errors import ActionError, ActionTypeError, ConfigError
from auv_gym.vector import ROVPositioningVectorEnv

ENV_ID = "ROVPositioning-v0"
N = 3
SEED = 11
SHORT = {"episode_time": 0.25}  # 5 agent steps per episode
# Random full-range forces exceed 0.05 m/s within a few steps: early terminations too.
TERMINATING = {"episode_time": 0.5, "envelope": {"max_speed": 0.05}}
CONFIGS = {
    "plain": {},
    "afsmc": {"base_controller": "afsmc"},
    "smc-thrusters": {"base_controller": "smc", "action_mode": "thrusters"},
    "thrusters": {"action_mode": "thrusters"},
}
MODES = pytest.mark.parametrize(
    "mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next-step", "same-step"]
)


def make_native(num_envs: int = N, **kwargs: Any) -> ROVPositioningVectorEnv:
    env = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(env, ROVPositioningVectorEnv)
    return env


def make_reference(num_envs: int = N, autoreset_mode=AutoresetMode.NEXT_STEP, **config: Any) -> SyncVectorEnv:
    return SyncVectorEnv([lambda: gym.make(ENV_ID, **config)] * num_envs, autoreset_mode=autoreset_mode)


def assert_same_info(native: dict[str, Any], reference: dict[str, Any], path: str = "info") -> None:
    assert native.keys() == reference.keys(), f"{path}: keys {sorted(native)} != {sorted(reference)}"
    for key in native:
        if key.startswith("_"):
            continue
        mask = reference[f"_{key}"]
        assert np.array_equal(native[f"_{key}"], mask), f"{path}._{key}"
        x, y = native[key], reference[key]
        where = f"{path}[{key!r}]"
        if isinstance(y, dict):
            assert_same_info(x, y, where)
        elif key == "final_obs":
            for i in np.flatnonzero(mask):
                assert x[i].dtype == y[i].dtype and np.array_equal(x[i], y[i]), f"{where}[{i}]"
        else:
            assert isinstance(x, np.ndarray) and x.dtype == y.dtype and x.shape == y.shape, where
            if x.dtype == object:
                assert list(x[mask]) == list(y[mask]), where
            else:
                assert np.array_equal(x[mask], y[mask]), where


def assert_same_step(got: tuple, want: tuple, t: int) -> None:
    assert got[0].dtype == want[0].dtype == np.float32
    assert np.array_equal(got[0], want[0]), f"step {t}: observations"
    assert got[1].dtype == want[1].dtype and np.array_equal(got[1], want[1]), f"step {t}: rewards"
    assert np.array_equal(got[2], want[2]) and np.array_equal(got[3], want[3]), f"step {t}: dones"
    assert_same_info(got[4], want[4], f"step {t} info")


def run_both(native, reference, n_steps: int, action_seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(action_seed)
    terms = np.zeros(native.num_envs, int)
    truncs = np.zeros(native.num_envs, int)
    for t in range(n_steps):
        actions = rng.uniform(-1, 1, native.action_space.shape).astype(np.float32)
        got = native.step(actions.copy())
        assert_same_step(got, reference.step(actions.copy()), t)
        terms += got[2]
        truncs += got[3] & ~got[2]
    return terms, truncs


# --------------------------------------------------------------------------- Gymnasium vector env


@MODES
@pytest.mark.parametrize("config", CONFIGS.values(), ids=CONFIGS.keys())
def test_matches_sync_vector_env_over_autoresets(config, mode):
    native = make_native(autoreset_mode=mode, **SHORT, **config)
    reference = make_reference(autoreset_mode=mode, **SHORT, **config)
    assert native.single_observation_space == reference.single_observation_space
    assert native.single_action_space == reference.single_action_space
    obs, info = native.reset(seed=SEED)
    r_obs, r_info = reference.reset(seed=SEED)
    assert np.array_equal(obs, r_obs)
    assert_same_info(info, r_info)
    terms, truncs = run_both(native, reference, n_steps=20, action_seed=1)
    assert np.all(terms + truncs >= 3) and truncs.sum() > 0
    # An unseeded reset continues every env's seed sequence, as for single envs.
    obs, info = native.reset()
    r_obs, r_info = reference.reset()
    assert np.array_equal(obs, r_obs)
    assert_same_info(info, r_info)
    run_both(native, reference, n_steps=6, action_seed=2)


@pytest.mark.parametrize("threads", [1, 2])
@MODES
def test_matches_sync_vector_env_with_early_terminations(mode, threads):
    native = make_native(autoreset_mode=mode, threads=threads, scenario="case1", **TERMINATING)
    reference = make_reference(autoreset_mode=mode, scenario="case1", **TERMINATING)
    assert np.array_equal(native.reset(seed=SEED)[0], reference.reset(seed=SEED)[0])
    terms, truncs = run_both(native, reference, n_steps=40, action_seed=1)
    assert terms.sum() >= 3, "too few early terminations: the test no longer covers that path"


def test_same_step_final_obs_and_final_info():
    native = make_native(autoreset_mode=AutoresetMode.SAME_STEP, **SHORT)
    native.reset(seed=SEED)
    for _ in range(4):
        *_, term, trunc, info = native.step(np.zeros((N, 4)))
        assert not (term | trunc).any() and "final_obs" not in info
    obs, _, term, trunc, info = native.step(np.zeros((N, 4)))
    assert trunc.all() and np.array_equal(info["_final_obs"], trunc)
    assert np.all(info["time"] == 0.0) and np.allclose(info["final_info"]["time"], 0.25)
    assert np.all(info["final_info"]["episode_seed"] != info["episode_seed"])
    for i in range(N):
        assert info["final_obs"][i].shape == (24,) and not np.array_equal(info["final_obs"][i], obs[i])


@pytest.mark.parametrize(
    ("config", "obs_dim", "act_dim"),
    [
        ({}, 24, 4),
        (CONFIGS["afsmc"], 28, 4),
        (CONFIGS["thrusters"], 28, 8),
        (CONFIGS["smc-thrusters"], 36, 8),
    ],
)
def test_batched_spaces_and_info_layout(config, obs_dim, act_dim):
    env = make_native(**config)
    single = gym.make(ENV_ID, **config)
    assert env.single_observation_space == single.observation_space
    assert env.single_action_space == single.action_space
    assert env.observation_space == spaces.Box(-5.0, 5.0, (N, obs_dim), np.float32)
    assert env.action_space == spaces.Box(-1.0, 1.0, (N, act_dim), np.float32)
    for info in (env.reset(seed=0)[1], env.step(env.action_space.sample())[4]):
        for key, shape in {"time": (), "pose": (4,), "pose_ref": (4,), "state": (8,), "thrust_command": (8,),
                           "command_tv": (), "episode_seed": ()}.items():
            assert info[key].shape == (N, *shape) and info[f"_{key}"].all(), key
        assert info["termination"].dtype == object and info["episode_seed"].dtype == np.int64
        assert ("base_command" in info) is ("base_controller" in config)
    single.close()


def test_int_seed_gives_env_i_seed_plus_i_and_seed_lists():
    obs, info = make_native(**SHORT).reset(seed=SEED)
    for i in range(N):
        o, inf = gym.make(ENV_ID, **SHORT).unwrapped.reset(seed=SEED + i)
        assert np.array_equal(obs[i], o) and int(info["episode_seed"][i]) == inf["episode_seed"]
    obs, _ = make_native().reset(seed=[5, 17, 5])
    assert np.array_equal(obs[0], obs[2]) and not np.array_equal(obs[0], obs[1])
    with pytest.raises(ConfigError) as err:
        make_native().reset(seed=[1, 2])
    assert err.value.field == "seed"


def test_bad_actions_leave_the_batch_unchanged():
    native, reference = make_native(**SHORT), make_reference(**SHORT)
    assert np.array_equal(native.reset(seed=SEED)[0], reference.reset(seed=SEED)[0])
    run_both(native, reference, n_steps=4)
    bad_actions = [
        (np.zeros((N, 3)), ActionError),
        (np.zeros((N, 8)), ActionError),
        (np.zeros(N * 4), ActionError),
        (np.full((N, 4), "a"), ActionTypeError),
        (np.zeros((N, 4), complex), ActionTypeError),
    ]
    for bad, cls in bad_actions:
        with pytest.raises(cls):
            native.step(bad)
    actions = np.zeros((N, 4))
    actions[-1, -1] = np.nan
    with pytest.raises(ActionError):
        native.step(actions)
    run_both(native, reference, n_steps=8, action_seed=3)


def test_bad_config_raises_like_single_env():
    with pytest.raises(auv_gym.UnknownConfigKeyError) as err:
        make_native(thrusters={"dead_zone": {"deltal": [0.0] * 8}})
    assert err.value.field == "thrusters.dead_zone.deltal"
    with pytest.raises(ConfigError) as err:
        make_native(plant={"mass": [80.0, 80.0, 0.0, 8.0]})
    assert err.value.field == "plant.mass[2]"
    with pytest.raises(ConfigError) as err:
        make_native(scenario="case3")
    assert err.value.field == "scenario"
    with pytest.raises(ConfigError) as err:
        make_native(num_envs=0)
    assert err.value.field == "num_envs"


def test_vector_pickle_round_trip():
    env = make_native(
        autoreset_mode=AutoresetMode.SAME_STEP, scenario="case2", base_controller="afsmc", **SHORT
    )
    clone = pickle.loads(pickle.dumps(env))
    assert isinstance(clone, ROVPositioningVectorEnv) and clone.autoreset_mode is AutoresetMode.SAME_STEP
    assert clone.observation_space == env.observation_space
    assert np.array_equal(env.reset(seed=4)[0], clone.reset(seed=4)[0])
    rng = np.random.default_rng(0)
    for _ in range(7):
        actions = rng.uniform(-1, 1, (N, 4))
        for x, y in zip(env.step(actions)[:4], clone.step(actions)[:4]):
            assert np.array_equal(x, y)


# --------------------------------------------------------------------------- SB3 adapter


def _same_value(x: Any, y: Any) -> bool:
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        both = isinstance(x, np.ndarray) and isinstance(y, np.ndarray)
        return both and x.dtype == y.dtype and np.array_equal(x, y)
    return type(x) is type(y) and x == y


def _assert_same_sb3_info(got: dict[str, Any], want: dict[str, Any], where: str) -> None:
    assert got.keys() == want.keys(), f"{where}: keys {sorted(got)} != {sorted(want)}"
    for key in got:
        assert _same_value(got[key], want[key]), f"{where}[{key!r}]: {got[key]!r} != {want[key]!r}"


def _sb3_run_both(adapter, reference, n_steps: int, action_seed: int) -> tuple[int, int]:
    rng = np.random.default_rng(action_seed)
    terminations = truncations = 0
    for t in range(n_steps):
        actions = rng.uniform(-1, 1, (adapter.num_envs, *adapter.action_space.shape)).astype(np.float32)
        obs, rew, dones, infos = adapter.step(actions.copy())
        r_obs, r_rew, r_dones, r_infos = reference.step(actions.copy())
        assert obs.dtype == np.float32 and np.array_equal(obs, r_obs), f"step {t}: observations"
        assert rew.dtype == np.float32 and np.array_equal(rew, r_rew.astype(np.float32)), f"step {t}: rewards"
        assert dones.dtype == np.bool_ and np.array_equal(dones, r_dones), f"step {t}: dones"
        for i in range(adapter.num_envs):
            _assert_same_sb3_info(infos[i], r_infos[i], f"step {t} infos[{i}]")
            _assert_same_sb3_info(
                adapter.reset_infos[i], reference.reset_infos[i], f"step {t} reset_infos[{i}]"
            )
            if dones[i]:
                term_obs = infos[i]["terminal_observation"]
                assert term_obs.dtype == np.float32 and not np.array_equal(term_obs, obs[i])
                truncations += infos[i]["TimeLimit.truncated"]
                terminations += not infos[i]["TimeLimit.truncated"]
            else:
                assert "terminal_observation" not in infos[i]
    return terminations, truncations


@pytest.mark.parametrize(
    "config", [{}, CONFIGS["afsmc"], CONFIGS["smc-thrusters"]], ids=["plain", "afsmc", "smc-thrusters"]
)
def test_sb3_adapter_matches_dummy_vec_env(config):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.vec_env import DummyVecEnv

    from auv_gym.sb3 import ROVPositioningSB3VecEnv, make_sb3_vec_env

    # The base controllers drive the ROV towards the target faster than TERMINATING's
    # speed limit allows, so they run with the default envelope (truncations only).
    config = {"scenario": "case1", **(SHORT if config else TERMINATING), **config}
    adapter = ROVPositioningSB3VecEnv(num_envs=N, **config)
    reference = DummyVecEnv([lambda: gym.make(ENV_ID, **config)] * N)
    assert adapter.observation_space == reference.observation_space
    assert adapter.action_space == reference.action_space
    assert adapter.seed(SEED) == reference.seed(SEED) == [SEED + i for i in range(N)]
    assert np.array_equal(adapter.reset(), reference.reset())
    for i in range(N):
        _assert_same_sb3_info(adapter.reset_infos[i], reference.reset_infos[i], f"reset_infos[{i}]")
    terminations, truncations = _sb3_run_both(adapter, reference, n_steps=30, action_seed=1)
    assert truncations > 0
    if "base_controller" not in config:
        assert terminations > 0, "no early termination: the test no longer covers that path"
    assert np.array_equal(adapter.reset(), reference.reset())  # continues the seed sequences
    _sb3_run_both(adapter, reference, n_steps=10, action_seed=2)
    assert isinstance(make_sb3_vec_env(ENV_ID, 2), ROVPositioningSB3VecEnv)


def test_sb3_adapter_bad_actions_and_pickle():
    pytest.importorskip("stable_baselines3")
    from auv_gym.sb3 import ROVPositioningSB3VecEnv

    adapter = ROVPositioningSB3VecEnv(num_envs=N, seed=0, action_mode="thrusters")
    adapter.reset()
    with pytest.raises(ActionError):
        adapter.step(np.zeros((N, 4), np.float32))
    with pytest.raises(ActionError):
        adapter.step(np.full((N, 8), np.nan, np.float32))
    with pytest.raises(ActionTypeError):
        adapter.step(np.full((N, 8), "a"))
    obs, *_ = adapter.step(np.zeros((N, 8), np.float32))
    assert np.all(np.isfinite(obs))
    original = ROVPositioningSB3VecEnv(num_envs=2, seed=SEED, base_controller="afsmc")
    clone = pickle.loads(pickle.dumps(original))
    assert isinstance(clone, ROVPositioningSB3VecEnv) and clone.observation_space.shape == (28,)
    fresh = ROVPositioningSB3VecEnv(num_envs=2, seed=SEED, base_controller="afsmc")
    assert np.array_equal(clone.reset(), fresh.reset())
    assert clone.get_attr("config", 0)[0]["base_controller"] == "afsmc"
