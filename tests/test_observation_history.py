"""``observation={"history": k}`` on every registered env: the observation is the
current frame and the k earlier ones, newest first, each bit for bit the frame an env
without history gives; the same in the native vector env and the SB3 VecEnv, through
pickle, and checked by Gymnasium's env checker. Written once in the Rust env skeleton."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import auv_gym  # noqa: F401  (registers the envs)
from auv_gym.errors import ConfigError, ConfigTypeError
from auv_gym.registry import ENV_IDS

EVERY_ENV = pytest.mark.parametrize("env_id", ENV_IDS)
HISTORY = 3


def actions(env: gym.Env, steps: int, seed: int = 0) -> list[np.ndarray]:
    space = env.action_space
    space.seed(seed)
    return [space.sample() * np.float32(0.5) for _ in range(steps)]


def observations(env: gym.Env, seed: int, acts: list[np.ndarray]) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in acts:
        obs, _, terminated, truncated, _ = env.step(a)
        out.append(obs)
        if terminated or truncated:
            break
    return out


@EVERY_ENV
def test_the_history_is_the_earlier_frames_bit_for_bit(env_id: str) -> None:
    plain = gym.make(env_id)
    stacked = gym.make(env_id, observation={"history": HISTORY})
    frame = plain.observation_space.shape[0]
    assert stacked.observation_space.shape == (frame * (HISTORY + 1),)
    assert stacked.observation_space.high[-1] == plain.observation_space.high[-1]
    acts = actions(plain, 25)
    a = observations(plain, 7, acts)
    b = observations(stacked, 7, acts)
    assert len(a) == len(b)
    for t, obs in enumerate(b):
        for h in range(HISTORY + 1):
            # Frame h is the plain env's observation h steps earlier; the first one repeats.
            np.testing.assert_array_equal(obs[h * frame:(h + 1) * frame], a[max(t - h, 0)], f"step {t} frame {h}")


@EVERY_ENV
def test_the_vector_env_and_sb3_give_the_single_envs_history(env_id: str) -> None:
    from auv_gym.sb3 import make_sb3_vec_env

    kwargs = {"observation": {"history": 2}}
    n = 3
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    sb3 = make_sb3_vec_env(env_id, n, seed=20, **kwargs)
    obs, _ = vec.reset(seed=20)
    sb3_obs = sb3.reset()
    ref = np.stack([e.reset(seed=20 + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_array_equal(obs, ref)
    np.testing.assert_array_equal(sb3_obs, ref)
    acts = np.stack(actions(singles[0], 15 * n, seed=3)).reshape(15, n, -1)
    for step in acts:
        obs, *_ = vec.step(step)
        sb3.step_async(step)
        sb3_obs, *_ = sb3.step_wait()
        ref = np.stack([e.step(a)[0] for e, a in zip(singles, step)])
        np.testing.assert_array_equal(obs, ref)
        np.testing.assert_array_equal(sb3_obs, ref)
    vec.close()
    sb3.close()


@EVERY_ENV
def test_a_pickled_env_keeps_its_history(env_id: str) -> None:
    env = gym.make(env_id, observation={"history": 2})
    acts = actions(env, 12)
    env.reset(seed=4)
    for a in acts[:6]:
        env.step(a)
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    for a in acts[6:]:
        np.testing.assert_array_equal(env.step(a)[0], copy.step(a)[0])


@EVERY_ENV
def test_gymnasiums_checker_accepts_a_history(env_id: str) -> None:
    check_env(gym.make(env_id, observation={"history": 1}).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("bad", [33, -1, 1.5, "2"])
def test_a_bad_history_names_the_key(bad: object) -> None:
    with pytest.raises((ConfigError, ConfigTypeError), match=r"observation\.history"):
        gym.make(ENV_IDS[0], observation={"history": bad})
