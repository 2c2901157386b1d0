"""The native batched vector env of every registered env
(``gymnasium.make_vec(env_id, ..., vectorization_mode="vector_entry_point")``), written once.

The reference is Gymnasium's own ``SyncVectorEnv`` over N single ``gymnasium.make(env_id)``
envs, seeded the same way: the native batch must reproduce it bit for bit, autoresets
included, in both autoreset modes that autoreset (``DISABLED`` is in
``test_gym_idioms.py``). Every test runs on each env of ``auv_gym.registry``, most with
each configuration derived from its registry line (``env_config``, see conftest.py).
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
from auv_gym.errors import ActionError, ActionTypeError, ConfigError, ConfigTypeError, UnknownConfigKeyError
from auv_gym.conditions import condition_config
from auv_gym.registry import ENV_IDS, SPECS
from auv_gym.vector import VECTOR_ENVS

EVERY_ENV = pytest.mark.parametrize("env_id", ENV_IDS)
N = 4
SEED = 11
MODES = pytest.mark.parametrize(
    "mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next-step", "same-step"]
)
THREADS = pytest.mark.parametrize("threads", [1, 2])
# The batch's two paths: SIMD lanes where the env has a lane kernel ("auto"), and the
# one-env-at-a-time reference ("scalar"); both must be the single envs bit for bit.
KERNELS = pytest.mark.parametrize("kernel", ["auto", "portable", "scalar"])


def make_native(env_id: str, num_envs: int = N, **kwargs: Any) -> gym.vector.VectorEnv:
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    assert type(env) is VECTOR_ENVS[env_id] and type(env).__name__ == f"{SPECS[env_id].stem}VectorEnv"
    return env


def make_reference(
    env_id: str,
    num_envs: int = N,
    autoreset_mode: AutoresetMode = AutoresetMode.NEXT_STEP,
    max_episode_steps: int | None = None,
    **config: Any,
) -> SyncVectorEnv:
    def single() -> gym.Env:
        return gym.make(env_id, max_episode_steps=max_episode_steps, **config)

    return SyncVectorEnv([single] * num_envs, autoreset_mode=autoreset_mode)


def single_envs(env_id: str, n: int = N, **config: Any) -> list[gym.Env]:
    return [gym.make(env_id, **config).unwrapped for _ in range(n)]


def zeros(env: gym.vector.VectorEnv) -> np.ndarray:
    return np.zeros(env.action_space.shape, dtype=np.float32)


# --------------------------------------------------------------------------- against SyncVectorEnv


@KERNELS
@THREADS
@MODES
def test_matches_sync_vector_env_over_autoresets(env_id, env_config, mode, threads, kernel, short,
                                                 assert_same_vector_reset, run_vector_pair):
    native = make_native(env_id, autoreset_mode=mode, threads=threads, kernel=kernel, **short, **env_config)
    reference = make_reference(env_id, autoreset_mode=mode, **short, **env_config)
    assert native.single_observation_space == reference.single_observation_space
    assert native.single_action_space == reference.single_action_space

    assert_same_vector_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    terminations, truncations = run_vector_pair(native, reference, n_steps=20, action_seed=1)
    # Every env went through at least three ends (and autoresets).
    assert np.all(terminations + truncations >= 3), (terminations, truncations)
    assert truncations.sum() > 0

    # A plain reset() continues every env's seed sequence, exactly as for single envs.
    assert_same_vector_reset(native.reset(), reference.reset())
    run_vector_pair(native, reference, n_steps=6, action_seed=2)


@KERNELS
@THREADS
@MODES
def test_matches_sync_vector_env_with_early_terminations(env_id, env_config, mode, threads, kernel, terminating,
                                                         assert_same_vector_reset, run_vector_pair):
    kwargs = {**env_config, **terminating(env_id, env_config)}
    native = make_native(env_id, autoreset_mode=mode, threads=threads, kernel=kernel, **kwargs)
    reference = make_reference(env_id, autoreset_mode=mode, **kwargs)
    assert_same_vector_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    terminations, truncations = run_vector_pair(native, reference, n_steps=45, action_seed=1)
    assert terminations.sum() >= 3, "too few early terminations: the test no longer covers that path"
    assert truncations.sum() > 0
    assert np.all(terminations + truncations >= 2), (terminations, truncations)


@EVERY_ENV
@MODES
def test_more_envs_than_one_lane_group_match_sync_vector_env(env_id, mode, short, assert_same_vector_reset,
                                                            run_vector_pair):
    # 19 envs: two full groups of 8 lanes and a partial one, on 2 threads.
    native = make_native(env_id, num_envs=19, autoreset_mode=mode, threads=2, **short)
    reference = make_reference(env_id, num_envs=19, autoreset_mode=mode, **short)
    assert_same_vector_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    terminations, truncations = run_vector_pair(native, reference, n_steps=12, action_seed=3)
    assert (terminations + truncations).sum() > 0


@EVERY_ENV
def test_kernel_reports_its_path_and_rejects_unknown_names(env_id):
    vehicle = "remus" if SPECS[env_id].core in ("Depth", "Pitch") else "rov"
    assert make_native(env_id, kernel="scalar").kernel == "scalar"
    if SPECS[env_id].realistic:
        # The realistic processes are not on the lanes yet: every kernel runs the scalar
        # path (and says so), the processes switched off give the lanes back.
        assert make_native(env_id, kernel="auto").kernel == make_native(env_id, kernel="portable").kernel == "scalar"
        extra = condition_config(env_id, "nominal")
    else:
        extra = {}
    lanes = make_native(env_id, kernel="auto", **extra).kernel
    assert lanes.startswith(f"{vehicle}-lanes8-") and lanes.split("-")[-1] in ("avx512", "avx2", "portable")
    assert make_native(env_id, kernel="portable", **extra).kernel == f"{vehicle}-lanes8-portable"
    with pytest.raises(ConfigError, match="kernel"):
        make_native(env_id, kernel="fast")


@EVERY_ENV
@MODES
def test_copy_false_returns_views_of_the_batch_buffers_with_the_same_values(env_id, mode, short):
    views = make_native(env_id, autoreset_mode=mode, copy=False, **short)
    copies = make_native(env_id, autoreset_mode=mode, **short)
    first_v, first_c = views.reset(seed=SEED)[0], copies.reset(seed=SEED)[0]
    np.testing.assert_array_equal(first_v, first_c)
    rng = np.random.default_rng(0)
    for _ in range(12):
        action = rng.uniform(-1, 1, views.action_space.shape).astype(np.float32)
        out_v, out_c = views.step(action), copies.step(action)
        for a, b in zip(out_v[:4], out_c[:4]):
            np.testing.assert_array_equal(a, b)
        for key, value in out_c[4].items():
            if isinstance(value, np.ndarray) and value.dtype != object:
                np.testing.assert_array_equal(out_v[4][key], value, err_msg=key)
        # Zero-copy: the same buffer every call (the copies are fresh arrays).
        assert np.shares_memory(out_v[0], first_v) and not np.shares_memory(out_c[0], first_c)
        assert np.shares_memory(out_v[4]["time"], views.step(action)[4]["time"])
        copies.step(action)


@EVERY_ENV
def test_same_step_final_obs_and_final_info(env_id, short):
    native = make_native(env_id, autoreset_mode=AutoresetMode.SAME_STEP, **short)
    native.reset(seed=SEED)
    rng = np.random.default_rng(0)
    for _ in range(4):
        _, _, term, trunc, info = native.step(rng.uniform(-1, 1, native.action_space.shape))
        assert not (term | trunc).any()
        assert "final_obs" not in info and "final_info" not in info
    obs, _, term, trunc, info = native.step(rng.uniform(-1, 1, native.action_space.shape))
    assert trunc.all()
    assert np.array_equal(info["_final_obs"], trunc) and np.array_equal(info["_final_info"], trunc)
    for i in range(N):
        assert info["final_obs"][i].shape == native.single_observation_space.shape
        assert info["final_obs"][i].dtype == np.float32
        assert not np.array_equal(info["final_obs"][i], obs[i])
    # The returned obs/info are those of the new episode, the final ones those of the old.
    assert np.all(info["time"] == 0.0)
    assert np.allclose(info["final_info"]["time"], 0.25)
    assert np.all(info["final_info"]["episode_seed"] != info["episode_seed"])
    assert info["final_info"].keys() == info.keys() - {"final_obs", "_final_obs", "final_info", "_final_info"}


@EVERY_ENV
def test_max_episode_steps_truncates_like_time_limit(
    env_id, assert_same_vector_reset, assert_same_vector_step
):
    native = make_native(env_id, max_episode_steps=3)
    reference = make_reference(env_id, max_episode_steps=3)
    assert_same_vector_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    rng = np.random.default_rng(0)
    truncated_at = []
    for t in range(10):
        actions = rng.uniform(-0.5, 0.5, native.action_space.shape).astype(np.float32)
        got = native.step(actions)
        assert_same_vector_step(got, reference.step(actions), t)
        if got[3].all():
            truncated_at.append(t)
    # NEXT_STEP: steps 0-2 form the episode, step 3 is the reset step, and so on.
    assert truncated_at == [2, 6]


@EVERY_ENV
def test_max_episode_steps_and_episode_time_whichever_first(
    env_id, assert_same_vector_reset, run_vector_pair
):
    kwargs = {"max_episode_steps": 3, "episode_time": 0.1, "autoreset_mode": AutoresetMode.SAME_STEP}
    native, reference = make_native(env_id, **kwargs), make_reference(env_id, **kwargs)
    assert_same_vector_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    _, truncations = run_vector_pair(native, reference, n_steps=6)
    assert np.all(truncations == 3)  # every 2 steps (episode_time), never 3 (max_episode_steps)


# --------------------------------------------------------------------------- spaces, info, reset_mask


@EVERY_ENV
@pytest.mark.parametrize(
    "requested, expected",
    [
        (None, AutoresetMode.NEXT_STEP),
        (AutoresetMode.NEXT_STEP, AutoresetMode.NEXT_STEP),
        (AutoresetMode.SAME_STEP, AutoresetMode.SAME_STEP),
        ("SameStep", AutoresetMode.SAME_STEP),
    ],
)
def test_metadata_autoreset_mode(env_id, requested, expected):
    env = make_native(env_id, **({} if requested is None else {"autoreset_mode": requested}))
    assert isinstance(env.metadata["autoreset_mode"], AutoresetMode)
    assert env.metadata["autoreset_mode"] is expected
    assert env.autoreset_mode is expected


def test_batched_spaces(env_id, env_config):
    env = make_native(env_id, num_envs=3, **env_config)
    single = gym.make(env_id, **env_config)
    assert env.single_observation_space == single.observation_space
    assert env.single_action_space == single.action_space
    for space, single_space in [(env.observation_space, single.observation_space),
                                (env.action_space, single.action_space)]:
        assert isinstance(space, spaces.Box) and space.dtype == np.float32
        assert space.shape == (3, *single_space.shape)
        assert np.all(space.low == single_space.low) and np.all(space.high == single_space.high)
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    obs, *_ = env.step(env.action_space.sample())
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    single.close()


def test_info_is_dict_of_arrays_with_masks_shaped_as_the_single_info(env_id, env_config):
    n = 3
    env = make_native(env_id, num_envs=n, **env_config)
    single = gym.make(env_id, **env_config).unwrapped
    _, single_info = single.reset(seed=0)
    for info in (env.reset(seed=0)[1], env.step(zeros(env))[4]):
        assert isinstance(info, dict)
        assert {k for k in info if not k.startswith("_")} == set(single_info)
        for key, value in single_info.items():
            assert isinstance(info[key], np.ndarray), key
            assert info[key].shape == (n, *np.shape(value)), f"{key}: {info[key].shape}"
            if isinstance(value, np.ndarray):
                assert info[key].dtype == value.dtype == np.float64, key
            elif isinstance(value, float):
                assert info[key].dtype == np.float64, key
            elif isinstance(value, int):
                assert info[key].dtype == np.int64, key
            else:  # None or a termination reason
                assert info[key].dtype == object, key
            assert info[f"_{key}"].dtype == np.bool_ and info[f"_{key}"].shape == (n,), key
            assert info[f"_{key}"].all(), key
    assert all(reason is None for reason in info["termination"])


@EVERY_ENV
def test_reset_mask_resets_only_masked_envs(env_id, short, assert_same_vector_reset, assert_same_vector_info,
                                            run_vector_pair):
    native = make_native(env_id, **short)
    reference = make_reference(env_id, **short)
    assert_same_vector_reset(native.reset(seed=SEED), reference.reset(seed=SEED))
    run_vector_pair(native, reference, n_steps=3)
    before = native.step(zeros(native))
    reference.step(zeros(native))

    mask = np.array([True, False, True, False])
    obs, info = native.reset(options={"reset_mask": mask.copy()})
    r_obs, r_info = reference.reset(options={"reset_mask": mask.copy()})
    assert np.array_equal(obs, r_obs)
    assert_same_vector_info(info, r_info)  # masks equal the reset mask, masked rows equal
    for key in ("time", "state", "episode_seed"):
        assert np.array_equal(info[f"_{key}"], mask)
    assert np.all(info["time"][mask] == 0.0)
    # Unmasked envs keep their state: their rows equal the observation before.
    assert np.array_equal(obs[~mask], before[0][~mask])
    assert not np.any(np.all(obs[mask] == before[0][mask], axis=1))

    # And the episodes go on identically: unmasked ones finish their episode.
    _, truncations = run_vector_pair(native, reference, n_steps=12, action_seed=5)
    assert truncations.sum() > 0


@EVERY_ENV
def test_reset_mask_must_be_bool_of_num_envs(env_id):
    env = make_native(env_id)
    env.reset(seed=0)
    for bad in (np.array([1, 0, 1, 0]), np.array([True, False]), np.ones((N, 1), dtype=bool)):
        with pytest.raises(ConfigError) as exc_info:
            env.reset(options={"reset_mask": bad})
        assert exc_info.value.field == "reset_mask"


# --------------------------------------------------------------------------- seeding


@EVERY_ENV
def test_reset_int_seed_gives_env_i_seed_plus_i(env_id, short):
    obs, info = make_native(env_id, **short).reset(seed=SEED)
    for i, env in enumerate(single_envs(env_id, **short)):
        o, inf = env.reset(seed=SEED + i)
        assert np.array_equal(obs[i], o)
        assert int(info["episode_seed"][i]) == inf["episode_seed"]
        assert np.array_equal(info["state"][i], inf["state"])
    # np.integer seeds are ints too.
    assert np.array_equal(make_native(env_id, **short).reset(seed=np.int64(SEED))[0], obs)


@EVERY_ENV
def test_same_seed_same_batch_different_seed_different_batch(env_id):
    a, b = make_native(env_id), make_native(env_id)
    assert np.array_equal(a.reset(seed=3)[0], b.reset(seed=3)[0])
    assert not np.array_equal(a.reset(seed=3)[0], b.reset(seed=4)[0])
    # Different envs of one batch get different episodes.
    obs = a.reset(seed=3)[0]
    assert len({row.tobytes() for row in obs}) == N


@EVERY_ENV
def test_reset_with_seed_lists(env_id):
    seeds = [5, 17, 5, 1000]
    obs, info = make_native(env_id).reset(seed=seeds)
    for i, single in enumerate(single_envs(env_id)):
        o, inf = single.reset(seed=seeds[i])
        assert np.array_equal(obs[i], o)
        assert int(info["episode_seed"][i]) == inf["episode_seed"]
    assert np.array_equal(obs[0], obs[2]) and not np.array_equal(obs[0], obs[1])

    # None in a list continues that env's sequence.
    env = make_native(env_id)
    env.reset(seed=0)
    obs, _ = env.reset(seed=[None, 1, None, 3])
    singles = single_envs(env_id)
    for i, single in enumerate(singles):
        single.reset(seed=i)
    for i, single in enumerate(singles):
        o, _ = single.reset(seed=None if i in (0, 2) else i)
        assert np.array_equal(obs[i], o), i


@EVERY_ENV
def test_reset_without_seed_continues_the_sequences(env_id):
    env = make_native(env_id)
    singles = single_envs(env_id)
    env.reset(seed=SEED)
    for i, single in enumerate(singles):
        single.reset(seed=SEED + i)
    for _ in range(3):
        obs, info = env.reset()
        for i, single in enumerate(singles):
            o, inf = single.reset()
            assert np.array_equal(obs[i], o)
            assert int(info["episode_seed"][i]) == inf["episode_seed"]


@EVERY_ENV
def test_unseeded_first_reset_works_and_is_random(env_id):
    a, b = make_native(env_id), make_native(env_id)
    obs_a, info_a = a.reset()
    _, info_b = b.reset()
    assert obs_a.shape == a.observation_space.shape
    assert np.all(np.isfinite(obs_a)) and a.observation_space.contains(obs_a)
    assert len(set(info_a["episode_seed"].tolist())) == N
    assert not np.array_equal(info_a["episode_seed"], info_b["episode_seed"])
    obs, rew, *_ = a.step(zeros(a))
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))


@EVERY_ENV
@pytest.mark.parametrize("seeds", [[1, 2], [1, 2, 3, 4, 5], []])
def test_seed_list_of_wrong_length(env_id, seeds):
    with pytest.raises(ConfigError) as exc_info:
        make_native(env_id).reset(seed=seeds)
    assert exc_info.value.field == "seed"


@EVERY_ENV
def test_sync_vector_env_of_single_envs_survives_large_episode_seeds(env_id):
    """``gymnasium.make_vec(..., vectorization_mode="sync")`` (plain single envs) must work."""
    env = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync")
    # Regression: episode seeds were 64-bit and overflowed SyncVectorEnv's int64 info array.
    expected = gym.make(env_id).unwrapped.reset(seed=0)[1]["episode_seed"]
    assert 0 <= expected < 2**63
    _, info = env.reset(seed=0)
    assert int(info["episode_seed"][0]) == expected


# --------------------------------------------------------------------------- bad input


def test_action_of_wrong_shape(env_id, env_config):
    env = make_native(env_id, **env_config)
    env.reset(seed=0)
    n = env.single_action_space.shape[0]
    shapes = [(N, n + 1), (N - 1, n), (N + 1, n), (N, n, 1), (), (N * n + 1,)]
    shapes += [(N, n - 1), (N,)] if n > 1 else []  # flat (N,) is accepted where n == 1
    shapes += [(N, length) for length in sorted({v.length for v in SPECS[env_id].residual_variants.values()} - {n})]
    for shape in shapes:
        with pytest.raises(ActionError):
            env.step(np.zeros(shape, dtype=np.float32))


def test_flat_actions_only_for_one_dimensional_action_spaces(env_id, env_config):
    a, b = make_native(env_id, **env_config), make_native(env_id, **env_config)
    a.reset(seed=0)
    b.reset(seed=0)
    n = a.single_action_space.shape[0]
    actions = np.linspace(-1, 1, N * n, dtype=np.float32)
    if n > 1:
        with pytest.raises(ActionError):
            a.step(actions)
        return
    got, want = a.step(actions), b.step(actions.reshape(N, 1))
    assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


@EVERY_ENV
def test_action_of_wrong_dtype(env_id):
    env = make_native(env_id)
    env.reset(seed=0)
    n = env.single_action_space.shape[0]
    for actions in (np.full((N, n), "a"), "0.0", b"\x00" * (8 * N * n), [["a"] + [0] * (n - 1)] * N,
                    np.zeros((N, n), dtype=complex), np.full((N, n), None, dtype=object)):
        with pytest.raises(ActionTypeError) as exc_info:
            env.step(actions)
        assert isinstance(exc_info.value, TypeError)
    with pytest.raises(ValueError):
        env.step(np.full((N, n), np.nan))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@MODES
def test_bad_actions_leave_the_batch_unchanged(env_id, env_config, bad, mode, short, assert_same_vector_reset,
                                              run_vector_pair):
    env = make_native(env_id, autoreset_mode=mode, **short, **env_config)
    reference = make_reference(env_id, autoreset_mode=mode, **short, **env_config)
    assert_same_vector_reset(env.reset(seed=SEED), reference.reset(seed=SEED))
    # Reach the last step of the episode so a wrongly applied step would also autoreset.
    run_vector_pair(env, reference, n_steps=4)
    n = env.single_action_space.shape[0]
    actions = np.zeros((N, n), dtype=np.float32)
    actions[N - 1, n - 1] = bad  # last env, so envs stepped before it would show a partial step
    with pytest.raises(ActionError):
        env.step(actions)
    wrong_actions = [
        (np.zeros((N, n + 1)), ActionError),
        (np.zeros(N * n + 1), ActionError),
        (np.full((N, n), "a"), ActionTypeError),
        (np.zeros((N, n), complex), ActionTypeError),
    ]
    for wrong, error in wrong_actions:
        with pytest.raises(error):
            env.step(wrong)
    # Right after the episodes' end (NEXT_STEP: the next step resets; SAME_STEP: reset already) too.
    _, truncations = run_vector_pair(env, reference, n_steps=1, action_seed=9)
    assert truncations.all()
    actions[N - 1, n - 1] = 0.0
    actions[0, 0] = bad
    with pytest.raises(ActionError):
        env.step(actions)
    run_vector_pair(env, reference, n_steps=8, action_seed=5)


@EVERY_ENV
@pytest.mark.parametrize("num_envs", [0, -1, 1.5, True, "4"])
def test_bad_num_envs(env_id, num_envs):
    with pytest.raises(ConfigError) as exc_info:
        make_native(env_id, num_envs=num_envs)
    assert exc_info.value.field == "num_envs"


@EVERY_ENV
def test_bad_config_raises_like_single_env(env_id, env_class):
    section = next(k for k, v in auv_gym.default_config(env_id).items() if isinstance(v, dict))
    bad_configs = [
        ({"not_a_key": 1}, UnknownConfigKeyError),
        ({section: {"no_such_key": 1}}, UnknownConfigKeyError),
        ({section: "heavy"}, ConfigTypeError),
        ({"control_dt": 0.0}, ConfigError),
        ({"scenario": "stormy"}, ConfigError),
    ]
    for config, error in bad_configs:
        with pytest.raises(error) as single:
            env_class(env_id)(**config)
        with pytest.raises(error) as vector:
            make_native(env_id, **config)
        assert vector.value.field == single.value.field is not None, config
    with pytest.raises(ConfigError) as exc_info:
        make_native(env_id, render_mode="human")
    assert exc_info.value.field == "render_mode"


# --------------------------------------------------------------------------- fresh arrays, pickling


@EVERY_ENV
@MODES
def test_returned_arrays_are_fresh(env_id, mode, short):
    env = make_native(env_id, autoreset_mode=mode, **short)
    obs, info = env.reset(seed=0)
    kept = [(obs, obs.copy()), (info["state"], info["state"].copy())]
    rng = np.random.default_rng(0)
    for _ in range(12):
        obs, rew, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        for arr in (obs, rew, term, trunc, info["state"], info["time"]):
            kept.append((arr, arr.copy()))
        if "final_obs" in info:
            for i in np.flatnonzero(info["_final_obs"]):
                kept.append((info["final_obs"][i], info["final_obs"][i].copy()))
    for k, (arr, copy) in enumerate(kept):
        assert np.array_equal(arr, copy), f"array {k} was modified after it was returned"
    # Writing into a returned array does not reach the env.
    a, b = make_native(env_id), make_native(env_id)
    obs_a, _ = a.reset(seed=0)
    b.reset(seed=0)
    obs_a[:] = 99.0
    assert np.array_equal(a.step(zeros(a))[0], b.step(zeros(b))[0])


def test_pickle_round_trip_mid_episode(env_id, env_scenario, env_config, short, assert_same_vector_step):
    reward = auv_gym.default_config(env_id)["reward"]
    weight = next(k for k, v in reward.items() if type(v) is float and k.endswith("weight"))
    kwargs = {"scenario": env_scenario, "reward": {weight: reward[weight] / 2}, **short, **env_config}
    env = make_native(
        env_id, num_envs=3, autoreset_mode=AutoresetMode.SAME_STEP, max_episode_steps=4, threads=2, **kwargs
    )
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(3):
        env.step(rng.uniform(-1, 1, env.action_space.shape))
    clone = pickle.loads(pickle.dumps(env))
    assert type(clone) is type(env) and clone.num_envs == 3
    assert clone.autoreset_mode is AutoresetMode.SAME_STEP
    assert clone.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert clone.observation_space == env.observation_space and clone.action_space == env.action_space
    # Mid-episode: the clone continues every env bit for bit, over the next autoresets.
    ends = 0
    for t in range(9):
        actions = rng.uniform(-1, 1, env.action_space.shape)
        got, want = clone.step(actions), env.step(actions)
        assert_same_vector_step(got, want, t)
        ends += int(want[3].sum())
    assert ends >= 3
    # And a seeded reset of the clone equals a fresh batch's.
    fresh = make_native(env_id, num_envs=3, **kwargs)
    assert np.array_equal(clone.reset(seed=9)[0], fresh.reset(seed=9)[0])
    assert clone.reset(seed=9)[1]["time"].tolist() == [0.0] * 3


@KERNELS
@MODES
def test_lanes_that_diverge_mid_group_match_sync_vector_env(kernel, mode, assert_same_vector_reset,
                                                            assert_same_vector_step):
    # Huge forces with the envelope opened: some envs of a lane group diverge within an
    # agent step while the others go on (the lane kernel masks them out).
    wide = {"max_depth_error": 1e300, "max_pitch": 1e300, "max_speed": 1e300, "max_pitch_rate": 1e300}
    config = {"action": {"scale": [1e5, 1e7, 1e6]}, "envelope": {"divergence_limit": 1e6, **wide}}
    native = make_native("AUVDepth-v0", num_envs=8, autoreset_mode=mode, kernel=kernel, **config)
    reference = make_reference("AUVDepth-v0", num_envs=8, autoreset_mode=mode, **config)
    assert_same_vector_reset(native.reset(seed=[3] * 8), reference.reset(seed=[3] * 8))
    rng = np.random.default_rng(5)
    diverged_alone = 0
    for t in range(30):
        actions = rng.uniform(-1, 1, native.action_space.shape).astype(np.float32)
        got = native.step(actions.copy())
        assert_same_vector_step(got, reference.step(actions.copy()), t)
        info = got[4]["final_info"] if mode == AutoresetMode.SAME_STEP and "final_info" in got[4] else got[4]
        diverged = sum(1 for x in info["termination"] if x == "diverged")
        diverged_alone += 0 < diverged < 8
    assert diverged_alone > 0, "no step where only some envs diverged: the test lost its point"
