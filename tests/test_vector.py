"""The native batched ``AUVDepthVectorEnv`` (``gymnasium.make_vec(..., "vector_entry_point")``).

The reference is Gymnasium's own ``SyncVectorEnv`` over N single
``gymnasium.make("AUVDepth-v0")`` envs, seeded the same way: the native batch must
reproduce it bit for bit, autoresets included, in both supported autoreset modes.
"""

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
from auv_gym.vector import AUVDepthVectorEnv

ENV_ID = "AUVDepth-v0"
N = 4
SEED = 11
# 5 agent steps per episode: every env ends (and autoresets) several times in 20 steps.
SHORT = {"episode_time": 0.25}

CONFIGS = {
    "plain": {},
    "base-controller": {"base_controller": "ct-aftc-dzc"},
    "reference-residual": {"base_controller": "ct-aftc-dzc", "residual_mode": "reference"},
}
MODES = pytest.mark.parametrize(
    "mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next-step", "same-step"]
)


# -- builders -------------------------------------------------------------------------


def make_native(num_envs: int = N, **kwargs: Any) -> AUVDepthVectorEnv:
    env = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(env, AUVDepthVectorEnv)
    return env


def make_reference(
    num_envs: int = N,
    autoreset_mode: AutoresetMode = AutoresetMode.NEXT_STEP,
    max_episode_steps: int | None = None,
    **config: Any,
) -> SyncVectorEnv:
    def single() -> gym.Env:
        return gym.make(ENV_ID, max_episode_steps=max_episode_steps, **config)

    return SyncVectorEnv([single] * num_envs, autoreset_mode=autoreset_mode)


def random_actions(rng: np.random.Generator, env: gym.vector.VectorEnv, scale: float = 1.0) -> np.ndarray:
    return rng.uniform(-scale, scale, env.action_space.shape).astype(np.float32)


# -- comparisons ----------------------------------------------------------------------


def assert_same_info(native: dict[str, Any], reference: dict[str, Any], path: str = "info") -> None:
    """Same keys, same masks, and bit-identical values wherever the mask is set."""
    assert native.keys() == reference.keys(), f"{path}: keys {sorted(native)} != {sorted(reference)}"
    for key in native:
        if key.startswith("_"):
            continue
        mask_key = f"_{key}"
        assert mask_key in native, f"{path}: {key!r} has no mask"
        mask = reference[mask_key]
        assert native[mask_key].dtype == np.bool_
        assert np.array_equal(native[mask_key], mask), f"{path}.{mask_key}: {native[mask_key]} != {mask}"
        x, y = native[key], reference[key]
        where = f"{path}[{key!r}]"
        if isinstance(y, dict):
            assert isinstance(x, dict), where
            assert_same_info(x, y, where)
        elif key == "final_obs":
            for i in np.flatnonzero(mask):
                assert x[i].dtype == y[i].dtype and np.array_equal(x[i], y[i]), f"{where}[{i}]"
        else:
            assert isinstance(x, np.ndarray), f"{where}: {type(x)}"
            assert x.dtype == y.dtype, f"{where}: dtype {x.dtype} != {y.dtype}"
            assert x.shape == y.shape, f"{where}: shape {x.shape} != {y.shape}"
            if x.dtype == object:
                assert list(x[mask]) == list(y[mask]), f"{where}: {x} != {y}"
            else:
                assert np.array_equal(x[mask], y[mask]), f"{where}: {x} != {y}"


def assert_same_reset(native: tuple, reference: tuple) -> None:
    assert native[0].dtype == reference[0].dtype == np.float32
    assert np.array_equal(native[0], reference[0]), "reset observations differ"
    assert_same_info(native[1], reference[1])


def assert_same_step(native: tuple, reference: tuple, step: int = -1) -> None:
    obs, rew, term, trunc, info = native
    r_obs, r_rew, r_term, r_trunc, r_info = reference
    assert obs.dtype == r_obs.dtype == np.float32
    assert np.array_equal(obs, r_obs), f"step {step}: observations differ"
    assert rew.dtype == r_rew.dtype and np.array_equal(rew, r_rew), f"step {step}: rewards {rew} != {r_rew}"
    assert term.dtype == trunc.dtype == np.bool_
    assert np.array_equal(term, r_term), f"step {step}: terminated {term} != {r_term}"
    assert np.array_equal(trunc, r_trunc), f"step {step}: truncated {trunc} != {r_trunc}"
    assert_same_info(info, r_info, f"step {step} info")


def run_both(native, reference, n_steps: int, action_seed: int = 0, scale: float = 1.0):
    """Step both with the same random actions; returns per-env counts of terminations and truncations."""
    rng = np.random.default_rng(action_seed)
    terminations = np.zeros(native.num_envs, dtype=int)
    truncations = np.zeros(native.num_envs, dtype=int)
    for t in range(n_steps):
        actions = random_actions(rng, native, scale)
        got = native.step(actions.copy())
        want = reference.step(actions.copy())
        assert_same_step(got, want, t)
        terminations += got[2]
        truncations += got[3] & ~got[2]
    return terminations, truncations


# -- bit-for-bit equality with SyncVectorEnv ---------------------------------------------


@pytest.mark.parametrize("threads", [1, 2])
@MODES
@pytest.mark.parametrize("config", CONFIGS.values(), ids=CONFIGS.keys())
def test_matches_sync_vector_env_over_autoresets(config, mode, threads):
    native = make_native(autoreset_mode=mode, threads=threads, **SHORT, **config)
    reference = make_reference(autoreset_mode=mode, **SHORT, **config)
    assert native.single_observation_space == reference.single_observation_space
    assert native.single_action_space == reference.single_action_space

    assert_same_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    terminations, truncations = run_both(native, reference, n_steps=20, action_seed=1)
    # Every env went through at least three ends (and autoresets).
    assert np.all(terminations + truncations >= 3), (terminations, truncations)
    assert truncations.sum() > 0

    # A plain reset() continues every env's seed sequence, exactly as for single envs.
    assert_same_reset(native.reset(), reference.reset())
    run_both(native, reference, n_steps=6, action_seed=2)


# Random actions alone never leave the default envelope within a few seconds; a tight
# pitch-rate limit makes some episodes terminate early (reason "pitch_rate").
TERMINATING = {"episode_time": 0.5, "envelope": {"max_pitch_rate": 0.3}}


@pytest.mark.parametrize("threads", [1, 2])
@MODES
def test_matches_sync_vector_env_with_early_terminations(mode, threads):
    native = make_native(autoreset_mode=mode, threads=threads, **TERMINATING)
    reference = make_reference(autoreset_mode=mode, **TERMINATING)
    assert_same_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    terminations, truncations = run_both(native, reference, n_steps=45, action_seed=1)
    assert terminations.sum() >= 4, "too few early terminations: the test no longer covers that path"
    assert truncations.sum() > 0
    assert np.all(terminations + truncations >= 3)


def test_same_step_final_obs_and_final_info():
    native = make_native(autoreset_mode=AutoresetMode.SAME_STEP, **SHORT)
    native.reset(seed=SEED)
    rng = np.random.default_rng(0)
    for _ in range(4):
        _, _, term, trunc, info = native.step(random_actions(rng, native))
        assert not (term | trunc).any()
        assert "final_obs" not in info and "final_info" not in info
    obs, _, term, trunc, info = native.step(random_actions(rng, native))
    assert trunc.all()
    assert np.array_equal(info["_final_obs"], trunc) and np.array_equal(info["_final_info"], trunc)
    for i in range(N):
        assert info["final_obs"][i].shape == native.single_observation_space.shape
        assert not np.array_equal(info["final_obs"][i], obs[i])
    # The returned obs/info are those of the new episode, the final ones those of the old.
    assert np.all(info["time"] == 0.0)
    assert np.allclose(info["final_info"]["time"], 0.25)
    assert np.all(info["final_info"]["episode_seed"] != info["episode_seed"])


# -- spaces, metadata, info layout, reset_mask ---------------------------------------------


@pytest.mark.parametrize(
    "requested, expected",
    [
        (None, AutoresetMode.NEXT_STEP),
        (AutoresetMode.NEXT_STEP, AutoresetMode.NEXT_STEP),
        (AutoresetMode.SAME_STEP, AutoresetMode.SAME_STEP),
        ("SameStep", AutoresetMode.SAME_STEP),
    ],
)
def test_metadata_autoreset_mode(requested, expected):
    kwargs = {} if requested is None else {"autoreset_mode": requested}
    env = make_native(**kwargs)
    assert isinstance(env.metadata["autoreset_mode"], AutoresetMode)
    assert env.metadata["autoreset_mode"] is expected
    assert env.autoreset_mode is expected


@pytest.mark.parametrize(
    "config, obs_dim, act_dim",
    [({}, 12, 3), (CONFIGS["base-controller"], 15, 3), (CONFIGS["reference-residual"], 13, 1)],
)
def test_batched_spaces(config, obs_dim, act_dim):
    env = make_native(num_envs=3, **config)
    single = gym.make(ENV_ID, **config)
    assert env.single_observation_space == single.observation_space
    assert env.single_action_space == single.action_space
    for space, shape in [(env.observation_space, (3, obs_dim)), (env.action_space, (3, act_dim))]:
        assert isinstance(space, spaces.Box)
        assert space.dtype == np.float32
        assert space.shape == shape
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, *_ = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)


def test_info_is_dict_of_arrays_with_full_masks(info_shapes):
    env = make_native(num_envs=3)
    for info in (env.reset(seed=0)[1], env.step(np.zeros((3, 3)))[4]):
        assert isinstance(info, dict)
        for key, shape in info_shapes.items():
            assert isinstance(info[key], np.ndarray), key
            assert info[key].shape == (3,) + (shape or ()), key
            assert info[f"_{key}"].dtype == np.bool_ and info[f"_{key}"].all(), key
        for key, value in info.items():
            if not key.startswith("_"):
                assert f"_{key}" in info and info[f"_{key}"].all()
        assert info["termination"].dtype == object
        assert info["episode_seed"].dtype == np.int64


def test_reset_mask_resets_only_masked_envs():
    native = make_native(**SHORT)
    reference = make_reference(**SHORT)
    assert_same_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    run_both(native, reference, n_steps=3)
    before = native.step(np.zeros((N, 3), np.float32))
    reference.step(np.zeros((N, 3), np.float32))

    mask = np.array([True, False, True, False])
    obs, info = native.reset(options={"reset_mask": mask.copy()})
    r_obs, r_info = reference.reset(options={"reset_mask": mask.copy()})
    assert np.array_equal(obs, r_obs)
    assert_same_info(info, r_info)  # masks equal the reset mask, masked rows equal
    for key in ("time", "depth", "episode_seed"):
        assert np.array_equal(info[f"_{key}"], mask)
    assert np.all(info["time"][mask] == 0.0)
    # Unmasked envs keep their state: their rows equal the observation before.
    assert np.array_equal(obs[~mask], before[0][~mask])
    assert not np.any(np.all(obs[mask] == before[0][mask], axis=1))

    # And the episodes go on identically: unmasked ones finish their episode.
    terminations, truncations = run_both(native, reference, n_steps=12, action_seed=5)
    assert truncations.sum() > 0


def test_reset_mask_must_be_bool_of_num_envs():
    env = make_native()
    env.reset(seed=0)
    with pytest.raises(ConfigError):
        env.reset(options={"reset_mask": np.array([1, 0, 1, 0])})
    with pytest.raises(ConfigError):
        env.reset(options={"reset_mask": np.array([True, False])})


def test_max_episode_steps_truncates_like_time_limit():
    native = make_native(max_episode_steps=3)
    reference = make_reference(max_episode_steps=3)
    assert_same_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    rng = np.random.default_rng(0)
    truncated_at = []
    for t in range(10):
        actions = random_actions(rng, native, 0.5)
        got = native.step(actions)
        assert_same_step(got, reference.step(actions), t)
        if got[3].all():
            truncated_at.append(t)
    # NEXT_STEP: steps 0-2 form the episode, step 3 is the reset step, and so on.
    assert truncated_at == [2, 6]


def test_max_episode_steps_and_episode_time_whichever_first():
    native = make_native(max_episode_steps=3, episode_time=0.1, autoreset_mode=AutoresetMode.SAME_STEP)
    reference = make_reference(max_episode_steps=3, episode_time=0.1, autoreset_mode=AutoresetMode.SAME_STEP)
    assert_same_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    run_both(native, reference, n_steps=6)


# -- seeding ------------------------------------------------------------------------------


def single_envs(n: int = N, **config: Any) -> list[gym.Env]:
    return [gym.make(ENV_ID, **SHORT, **config).unwrapped for _ in range(n)]


def test_reset_int_seed_gives_env_i_seed_plus_i():
    obs, info = make_native().reset(seed=SEED)
    for i, env in enumerate(single_envs()):
        o, inf = env.reset(seed=SEED + i)
        assert np.array_equal(obs[i], o)
        assert int(info["episode_seed"][i]) == inf["episode_seed"]
        assert np.array_equal(info["state"][i], inf["state"])


def test_same_seed_same_batch_different_seed_different_batch():
    a, b = make_native(), make_native()
    assert np.array_equal(a.reset(seed=3)[0], b.reset(seed=3)[0])
    assert not np.array_equal(a.reset(seed=3)[0], b.reset(seed=4)[0])
    # Different envs of one batch get different episodes.
    obs = a.reset(seed=3)[0]
    assert len({row.tobytes() for row in obs}) == N


def test_reset_with_seed_list():
    seeds = [5, 17, 5, 1000]
    env = make_native()
    obs, info = env.reset(seed=seeds)
    for i, single in enumerate(single_envs()):
        o, inf = single.reset(seed=seeds[i])
        assert np.array_equal(obs[i], o)
        assert int(info["episode_seed"][i]) == inf["episode_seed"]
    assert np.array_equal(obs[0], obs[2])


def test_reset_with_seed_list_containing_none():
    env = make_native()
    env.reset(seed=0)
    obs, info = env.reset(seed=[None, 1, None, 3])
    singles = single_envs()
    for i, single in enumerate(singles):
        single.reset(seed=i)
    for i, single in enumerate(singles):
        o, _ = single.reset(seed=None if i in (0, 2) else i)
        assert np.array_equal(obs[i], o), i


def test_reset_without_seed_continues_the_sequences():
    env = make_native()
    singles = single_envs()
    env.reset(seed=SEED)
    for i, single in enumerate(singles):
        single.reset(seed=SEED + i)
    for _ in range(3):
        obs, info = env.reset()
        for i, single in enumerate(singles):
            o, inf = single.reset()
            assert np.array_equal(obs[i], o)
            assert int(info["episode_seed"][i]) == inf["episode_seed"]


def test_unseeded_first_reset_works_and_is_random():
    a, b = make_native(), make_native()
    obs_a, info_a = a.reset()
    obs_b, info_b = b.reset()
    assert obs_a.shape == a.observation_space.shape
    assert np.all(np.isfinite(obs_a)) and a.observation_space.contains(obs_a)
    assert len(set(info_a["episode_seed"].tolist())) == N
    assert not np.array_equal(info_a["episode_seed"], info_b["episode_seed"])
    obs, rew, *_ = a.step(np.zeros((N, 3)))
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))


def test_sync_vector_env_of_single_envs_survives_large_episode_seeds():
    """``gymnasium.make_vec(..., vectorization_mode="sync")`` (plain single envs) must work."""
    env = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync")
    # Regression: episode seeds were 64-bit and overflowed SyncVectorEnv's int64 info array.
    expected = gym.make(ENV_ID).unwrapped.reset(seed=0)[1]["episode_seed"]
    assert 0 <= expected < 2**63
    _, info = env.reset(seed=0)
    assert int(info["episode_seed"][0]) == expected


# -- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize("shape", [(N, 2), (N - 1, 3), (N,), (N * 3,), (N, 3, 1), ()])
def test_action_of_wrong_shape(shape):
    env = make_native()
    env.reset(seed=0)
    with pytest.raises(ActionError):
        env.step(np.zeros(shape, dtype=np.float32))


def test_flat_actions_accepted_for_one_dimensional_action_space():
    config = CONFIGS["reference-residual"]
    a, b = make_native(**config), make_native(**config)
    a.reset(seed=0)
    b.reset(seed=0)
    actions = np.linspace(-1, 1, N, dtype=np.float32)
    got, want = a.step(actions), b.step(actions.reshape(N, 1))
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@MODES
def test_non_finite_action_raises_and_leaves_batch_unchanged(bad, mode):
    env = make_native(autoreset_mode=mode, **SHORT)
    reference = make_reference(autoreset_mode=mode, **SHORT)
    assert_same_reset(env.reset(seed=SEED), reference.reset(seed=SEED))
    # Reach the last step of the episode so a wrongly applied step would also autoreset.
    run_both(env, reference, n_steps=4)
    actions = np.zeros((N, 3), dtype=np.float32)
    actions[N - 1, 2] = bad  # last env, so envs stepped before it would show a partial step
    with pytest.raises(ActionError):
        env.step(actions)
    run_both(env, reference, n_steps=8, action_seed=9)


def test_non_finite_action_right_after_autoreset_leaves_batch_unchanged():
    env = make_native(**SHORT)
    reference = make_reference(**SHORT)
    assert_same_reset(env.reset(seed=SEED), reference.reset(seed=SEED))
    run_both(env, reference, n_steps=5)  # every env just ended; the next step resets (NEXT_STEP)
    actions = np.zeros((N, 3))
    actions[0, 0] = np.nan
    with pytest.raises(ActionError):
        env.step(actions)
    run_both(env, reference, n_steps=7, action_seed=4)


@pytest.mark.parametrize(
    "actions",
    [
        np.full((N, 3), "a"),
        "0.0",
        b"\x00" * 12,
        [["a", 0, 0]] * N,
        np.zeros((N, 3), dtype=complex),
        np.full((N, 3), None, dtype=object),
    ],
    ids=["str-array", "str", "bytes", "str-list", "complex", "object"],
)
def test_action_of_wrong_dtype(actions):
    env = make_native()
    env.reset(seed=0)
    with pytest.raises(ActionTypeError):
        env.step(actions)


def test_errors_are_value_and_type_errors():
    env = make_native()
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(np.full((N, 3), np.nan))
    with pytest.raises(TypeError):
        env.step(np.full((N, 3), "x"))


@pytest.mark.parametrize(
    "num_envs",
    [
        0,
        -1,
    ],
)
def test_bad_num_envs(num_envs):
    with pytest.raises(ConfigError):
        make_native(num_envs=num_envs)


def test_bad_config_raises_like_single_env():
    with pytest.raises(auv_gym.UnknownConfigKeyError):
        make_native(not_a_key=1)
    with pytest.raises(ConfigError):
        make_native(render_mode="human")


@pytest.mark.parametrize("seeds", [[1, 2], [1, 2, 3, 4, 5], []])
def test_seed_list_of_wrong_length(seeds):
    env = make_native()
    with pytest.raises(ConfigError) as info:
        env.reset(seed=seeds)
    assert info.value.field == "seed"


# -- fresh arrays, pickling ---------------------------------------------------------------


@MODES
def test_returned_arrays_are_fresh(mode):
    env = make_native(autoreset_mode=mode, **SHORT)
    obs, info = env.reset(seed=0)
    kept = [(obs, obs.copy()), (info["state"], info["state"].copy())]
    rng = np.random.default_rng(0)
    for _ in range(12):
        obs, rew, term, trunc, info = env.step(random_actions(rng, env))
        for arr in (obs, rew, term, trunc, info["state"], info["depth"]):
            kept.append((arr, arr.copy()))
        if "final_obs" in info:
            for i in np.flatnonzero(info["_final_obs"]):
                kept.append((info["final_obs"][i], info["final_obs"][i].copy()))
    for k, (arr, copy) in enumerate(kept):
        assert np.array_equal(arr, copy), f"array {k} was modified after it was returned"
    # Writing into a returned array does not reach the env.
    a, b = make_native(), make_native()
    obs_a, _ = a.reset(seed=0)
    b.reset(seed=0)
    obs_a[:] = 99.0
    assert np.array_equal(a.step(np.zeros((N, 3)))[0], b.step(np.zeros((N, 3)))[0])


@pytest.mark.parametrize(
    "config", [{}, {"scenario": "paper"}, {**CONFIGS["base-controller"], "plant": {"mass": 32.0}}]
)
def test_pickle_round_trip(config):
    env = make_native(
        num_envs=3, autoreset_mode=AutoresetMode.SAME_STEP, max_episode_steps=7, threads=2, **config
    )
    clone = pickle.loads(pickle.dumps(env))
    assert isinstance(clone, AUVDepthVectorEnv)
    assert clone.num_envs == 3
    assert clone.autoreset_mode is AutoresetMode.SAME_STEP
    assert clone.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert clone.observation_space == env.observation_space and clone.action_space == env.action_space
    obs, info = env.reset(seed=4)
    c_obs, c_info = clone.reset(seed=4)
    assert np.array_equal(obs, c_obs) and np.array_equal(info["state"], c_info["state"])
    rng = np.random.default_rng(0)
    for _ in range(9):
        actions = random_actions(rng, env)
        got, want = env.step(actions), clone.step(actions)
        for x, y in zip(got[:4], want[:4]):
            assert np.array_equal(x, y)
