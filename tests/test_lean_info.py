"""``info="lean"`` on every entry point of every registered env: the same transitions
as full info bit for bit, only ``termination`` and ``episode_seed`` in the info (with
the values full info gives them), kept by pickles, and typed errors for bad values."""

from __future__ import annotations

import pickle
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from auv_gym.errors import ConfigError, ConfigTypeError
from auv_gym.registry import ENV_IDS
from auv_gym.sb3 import make_sb3_vec_env

EVERY_ENV = pytest.mark.parametrize("env_id", ENV_IDS)
LEAN = {"termination", "episode_seed"}
N, STEPS, SEED = 3, 12, 5


def actions(shape: tuple[int, ...]) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    return [rng.uniform(-1, 1, shape).astype(np.float32) for _ in range(STEPS)]


def same_lean_fields(lean: dict[str, Any], full: dict[str, Any]) -> None:
    for key in LEAN:
        np.testing.assert_array_equal(np.asarray(lean[key]), np.asarray(full[key]), err_msg=key)


@EVERY_ENV
def test_the_single_env_gives_the_same_transitions_with_only_the_lean_fields(env_id, short):
    # short: 5 agent steps per episode, so several episodes end in the run.
    envs = {level: gym.make(env_id, info=level, **short) for level in ("full", "lean")}
    out = {level: [env.reset(seed=SEED)] for level, env in envs.items()}
    for a in actions(envs["full"].action_space.shape):
        for level, env in envs.items():
            step = env.step(a)
            out[level].append(step)
            if step[2] or step[3]:
                out[level].append(env.reset())
    # Several episodes ended (a reset after each), so end-of-episode infos are compared too.
    assert len(out["full"]) == len(out["lean"]) > STEPS + 1
    for full, lean in zip(out["full"], out["lean"]):
        np.testing.assert_array_equal(full[0], lean[0])
        assert full[1:-1] == lean[1:-1]  # reward and flags (nothing after a reset)
        assert set(lean[-1]) == LEAN and LEAN < set(full[-1])
        same_lean_fields(lean[-1], full[-1])


@EVERY_ENV
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next-step", "same-step"])
def test_the_vector_env_gives_the_same_transitions_with_only_the_lean_fields(env_id, mode, short):
    envs = {
        level: gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                            info=level, **short)
        for level in ("full", "lean")
    }
    first = {level: env.reset(seed=SEED) for level, env in envs.items()}
    np.testing.assert_array_equal(first["full"][0], first["lean"][0])
    assert set(first["lean"][1]) == LEAN | {f"_{k}" for k in LEAN}
    same_lean_fields(first["lean"][1], first["full"][1])
    finals = 0
    for a in actions(envs["full"].action_space.shape):
        full, lean = (envs[level].step(a) for level in ("full", "lean"))
        for x, y in zip(full[:4], lean[:4]):
            np.testing.assert_array_equal(x, y)
        info_full, info_lean = full[4], lean[4]
        if mode == AutoresetMode.SAME_STEP and "final_info" in info_full:
            finals += 1
            np.testing.assert_array_equal(info_full["_final_info"], info_lean["_final_info"])
            assert set(info_lean["final_info"]) == LEAN | {f"_{k}" for k in LEAN}
            same_lean_fields(info_lean["final_info"], info_full["final_info"])
            for i in np.flatnonzero(info_full["_final_obs"]):
                np.testing.assert_array_equal(info_full["final_obs"][i], info_lean["final_obs"][i])
            info_full = {k: v for k, v in info_full.items() if "final" not in k}
            info_lean = {k: v for k, v in info_lean.items() if "final" not in k}
        assert set(info_lean) == LEAN | {f"_{k}" for k in LEAN}
        same_lean_fields(info_lean, info_full)
    if mode == AutoresetMode.SAME_STEP:
        assert finals > 0


@EVERY_ENV
def test_the_sb3_vec_env_gives_the_same_transitions_with_only_the_lean_fields(env_id, short):
    envs = {level: make_sb3_vec_env(env_id, N, seed=SEED, info=level, **short) for level in ("full", "lean")}
    np.testing.assert_array_equal(envs["full"].reset(), envs["lean"].reset())
    ends = 0
    for a in actions((N, *envs["full"].action_space.shape)):
        for env in envs.values():
            env.step_async(a)
        full, lean = envs["full"].step_wait(), envs["lean"].step_wait()
        for x, y in zip(full[:3], lean[:3]):
            np.testing.assert_array_equal(x, y)
        for f, l in zip(full[3], lean[3]):
            sb3_keys = {"TimeLimit.truncated", "terminal_observation"} & set(f)
            assert set(l) == LEAN | sb3_keys
            same_lean_fields(l, f)
            assert all(np.array_equal(f[k], l[k]) for k in sb3_keys)
            ends += "terminal_observation" in f
    assert ends > 0


@EVERY_ENV
def test_lean_info_survives_pickling_and_the_env_checkers(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, info="lean")
    env.reset(seed=1)
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    assert copy.info_level == "lean"
    assert set(copy.step(copy.action_space.sample())[4]) == LEAN
    vec = pickle.loads(pickle.dumps(gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point",
                                                 info="lean")))
    assert vec.info_level == "lean" and set(vec.reset(seed=0)[1]) == LEAN | {f"_{k}" for k in LEAN}
    sb3 = pickle.loads(pickle.dumps(make_sb3_vec_env(env_id, 2, seed=0, info="lean")))
    sb3.reset()
    assert sb3.info_level == "lean" and set(sb3.reset_infos[0]) == LEAN
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(gym.make(env_id, info="lean").unwrapped, skip_render_check=True)
        sb3_check_env(gym.make(env_id, info="lean").unwrapped)


@pytest.mark.parametrize("bad, error", [("thin", ConfigError), ("FULL", ConfigError), (1, ConfigTypeError),
                                        (None, ConfigTypeError)])
def test_a_bad_info_level_is_a_typed_error_naming_info_on_every_entry_point(bad, error):
    makers = [
        lambda: gym.make("AUVDepth-v1", info=bad),
        lambda: gym.make_vec("ROVPositioning-v2", num_envs=2, vectorization_mode="vector_entry_point", info=bad),
        lambda: make_sb3_vec_env("AUVPitch-v0", 2, info=bad),
    ]
    for make in makers:
        with pytest.raises(error) as caught:
            make()
        assert caught.value.field == "info"


def test_rendering_needs_full_info():
    with pytest.raises(ConfigError) as caught:
        gym.make("AUVDepth-v2", render_mode="rgb_array", info="lean")
    assert caught.value.field == "info"
