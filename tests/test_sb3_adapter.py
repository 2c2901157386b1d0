"""The stable-baselines3 adapter ``auv_gym.sb3.AUVDepthSB3VecEnv`` on the native batch.

The reference is SB3's own ``DummyVecEnv`` over N single ``gymnasium.make("AUVDepth-v0")``
envs, seeded the same way (``seed(s)`` then ``reset()``: env i gets ``s + i``).
"""

from __future__ import annotations

import pickle
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

# stable-baselines3 is the ``train`` extra; CI installs it, so these tests run there.
sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecMonitor  # noqa: E402

import auv_gym  # noqa: E402,F401  (registers AUVDepth-v0)
from auv_gym.errors import ActionError, ActionTypeError  # noqa: E402
from auv_gym.sb3 import AUVDepthSB3VecEnv  # noqa: E402

ENV_ID = "AUVDepth-v0"
N = 4
SEED = 3
# 10-step episodes, and a tight pitch-rate limit so random actions also terminate
# some episodes early: both terminations and truncations happen within 30 steps.
ENDING = {"episode_time": 0.5, "envelope": {"max_pitch_rate": 0.3}}


def make_pair(num_envs: int = N, **config: Any) -> tuple[AUVDepthSB3VecEnv, DummyVecEnv]:
    adapter = AUVDepthSB3VecEnv(num_envs=num_envs, **config)
    reference = DummyVecEnv([lambda: gym.make(ENV_ID, **config)] * num_envs)
    return adapter, reference


def same_value(x: Any, y: Any) -> bool:
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        return (
            isinstance(x, np.ndarray)
            and isinstance(y, np.ndarray)
            and x.dtype == y.dtype
            and np.array_equal(x, y)
        )
    return type(x) is type(y) and x == y


def assert_same_info(got: dict[str, Any], want: dict[str, Any], where: str) -> None:
    # DummyVecEnv writes "TimeLimit.truncated" into every info; the adapter only into
    # those of finished envs (as its docstring says). SB3 reads it with .get(key, False).
    assert got.get("TimeLimit.truncated", False) is want.get("TimeLimit.truncated", False), where
    got = {k: v for k, v in got.items() if k != "TimeLimit.truncated"}
    want = {k: v for k, v in want.items() if k != "TimeLimit.truncated"}
    assert got.keys() == want.keys(), f"{where}: keys {sorted(got)} != {sorted(want)}"
    for key in got:
        assert same_value(got[key], want[key]), f"{where}[{key!r}]: {got[key]!r} != {want[key]!r}"


def step_both(adapter: VecEnv, reference: VecEnv, actions: np.ndarray, t: int = -1):
    got = adapter.step(actions.copy())
    want = reference.step(actions.copy())
    obs, rew, dones, infos = got
    r_obs, r_rew, r_dones, r_infos = want
    assert obs.dtype == r_obs.dtype == np.float32
    assert np.array_equal(obs, r_obs), f"step {t}: observations differ"
    assert rew.dtype == np.float32
    # SB3 keeps rewards as float32: exact equality after the cast.
    assert np.allclose(rew.astype(np.float32), r_rew.astype(np.float32), rtol=0, atol=0), f"step {t}: rewards"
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
    for i in range(adapter.num_envs):
        assert_same_info(adapter.reset_infos[i], reference.reset_infos[i], f"step {t} reset_infos[{i}]")
    return got


def run_both(adapter: VecEnv, reference: VecEnv, n_steps: int, action_seed: int = 0) -> tuple[int, int]:
    """Random actions on both; returns (terminations, truncations) seen."""
    rng = np.random.default_rng(action_seed)
    terminations = truncations = 0
    for t in range(n_steps):
        actions = rng.uniform(-1, 1, (adapter.num_envs, *adapter.action_space.shape)).astype(np.float32)
        _, _, dones, infos = step_both(adapter, reference, actions, t)
        for i in np.flatnonzero(dones):
            if infos[i]["TimeLimit.truncated"]:
                truncations += 1
            else:
                terminations += 1
    return terminations, truncations


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize(
    "config",
    [{}, {"base_controller": "ct-aftc-dzc"}, {"base_controller": "ct", "residual_mode": "reference"}],
    ids=["plain", "base-controller", "reference-residual"],
)
def test_matches_dummy_vec_env(config, threads):
    config = {**ENDING, **config}
    adapter = AUVDepthSB3VecEnv(num_envs=N, threads=threads, **config)
    reference = DummyVecEnv([lambda: gym.make(ENV_ID, **config)] * N)
    assert adapter.observation_space == reference.observation_space
    assert adapter.action_space == reference.action_space
    assert adapter.seed(SEED) == reference.seed(SEED) == [SEED + i for i in range(N)]
    obs, r_obs = adapter.reset(), reference.reset()
    assert obs.dtype == np.float32 and np.array_equal(obs, r_obs)
    for i in range(N):
        assert_same_info(adapter.reset_infos[i], reference.reset_infos[i], f"reset_infos[{i}]")

    terminations, truncations = run_both(adapter, reference, n_steps=30, action_seed=1)
    if not config.get("base_controller"):
        assert terminations > 0, "no early termination: the test no longer covers that path"
    assert truncations > 0

    # A reset without a new seed continues the seed sequences.
    assert np.array_equal(adapter.reset(), reference.reset())
    run_both(adapter, reference, n_steps=12, action_seed=2)


def test_max_episode_steps_matches_time_limit():
    adapter = AUVDepthSB3VecEnv(num_envs=N, max_episode_steps=4)
    reference = DummyVecEnv([lambda: gym.make(ENV_ID, max_episode_steps=4)] * N)
    adapter.seed(SEED)
    reference.seed(SEED)
    assert np.array_equal(adapter.reset(), reference.reset())
    rng = np.random.default_rng(0)
    for t in range(9):
        _, _, dones, infos = step_both(adapter, reference, rng.uniform(-1, 1, (N, 3)).astype(np.float32), t)
        assert dones.all() == (t in (3, 7))
        if dones.all():
            assert all(info["TimeLimit.truncated"] for info in infos)


def test_constructor_seed_seeds_first_reset():
    a = AUVDepthSB3VecEnv(num_envs=N, seed=SEED)
    b, reference = make_pair()
    b.seed(SEED)
    reference.seed(SEED)
    obs = a.reset()
    assert np.array_equal(obs, b.reset()) and np.array_equal(obs, reference.reset())


def test_seed_applies_at_next_reset_only():
    adapter, reference = make_pair(**ENDING)
    adapter.seed(SEED)
    reference.seed(SEED)
    first = adapter.reset()
    assert np.array_equal(first, reference.reset())
    # seed() alone changes nothing now: the running episodes go on as the reference's.
    adapter.seed(SEED + 100)
    reference.seed(SEED + 100)
    run_both(adapter, reference, n_steps=12)
    # The next reset uses it ...
    seeded = adapter.reset()
    assert np.array_equal(seeded, reference.reset())
    fresh = AUVDepthSB3VecEnv(num_envs=N, seed=SEED + 100, **ENDING)
    assert np.array_equal(seeded, fresh.reset())
    # ... and only that one: the reset after continues the sequence instead of repeating it.
    again = adapter.reset()
    assert np.array_equal(again, reference.reset())
    assert not np.array_equal(again, seeded)


def test_unseeded_reset_is_random_and_finite():
    a, b = AUVDepthSB3VecEnv(num_envs=N), AUVDepthSB3VecEnv(num_envs=N)
    obs_a, obs_b = a.reset(), b.reset()
    assert obs_a.shape == (N, *a.observation_space.shape)
    assert np.all(np.isfinite(obs_a))
    assert not np.array_equal(obs_a, obs_b)


def test_attribute_access():
    adapter, reference = make_pair(base_controller="ct")
    assert adapter.get_attr("render_mode") == [None] * N == reference.get_attr("render_mode")
    assert adapter.get_attr("observation_space") == [adapter.observation_space] * N
    assert adapter.get_attr("action_space", indices=[1, 2]) == [adapter.action_space] * 2
    assert adapter.get_attr("control_dt") == reference.get_attr("control_dt") == [0.05] * N
    assert adapter.get_attr("config", indices=0) == reference.get_attr("config", indices=0)
    assert adapter.get_attr("config", 1)[0]["base_controller"] == "ct"

    adapter.set_attr("tag", "all")
    adapter.set_attr("tag", "odd", indices=[1, 3])
    adapter.set_attr("tag", "two", indices=2)
    assert adapter.get_attr("tag") == ["all", "odd", "two", "odd"]
    assert adapter.get_attr("tag", indices=[3, 0]) == ["odd", "all"]

    # A method of the env, called per index, returns one value each.
    assert adapter.env_method("get_wrapper_attr", "control_dt") == [0.05] * N
    assert adapter.env_method("get_wrapper_attr", "control_dt", indices=[0, 2]) == [0.05, 0.05]
    sampled = adapter.env_method("get_wrapper_attr", "action_space", indices=1)[0].sample()
    assert adapter.action_space.contains(sampled)

    assert adapter.env_is_wrapped(gym.Wrapper) == [False] * N
    assert adapter.env_is_wrapped(gym.wrappers.TimeLimit, indices=[0, 1]) == [False, False]
    assert adapter.get_images() == [None] * N


def test_observations_handed_out_are_never_overwritten():
    adapter = AUVDepthSB3VecEnv(num_envs=N, seed=SEED, **ENDING)
    kept: list[tuple[np.ndarray, np.ndarray]] = []
    obs = adapter.reset()
    kept.append((obs, obs.copy()))
    rng = np.random.default_rng(0)
    n_terminal = 0
    for _ in range(25):
        obs, rew, dones, infos = adapter.step(rng.uniform(-1, 1, (N, 3)).astype(np.float32))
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


def test_bad_actions():
    adapter = AUVDepthSB3VecEnv(num_envs=N, seed=0)
    adapter.reset()
    with pytest.raises(RuntimeError):
        adapter.step_wait()  # without step_async
    with pytest.raises(ActionError):
        adapter.step(np.zeros((N, 2), np.float32))
    with pytest.raises(ActionError):
        adapter.step(np.full((N, 3), np.nan, np.float32))
    with pytest.raises(ActionTypeError):
        adapter.step(np.full((N, 3), "a"))
    # After the errors a valid step works.
    obs, *_ = adapter.step(np.zeros((N, 3), np.float32))
    assert np.all(np.isfinite(obs))


def test_nan_action_leaves_batch_unchanged():
    adapter, reference = make_pair(**ENDING)
    adapter.seed(SEED)
    reference.seed(SEED)
    assert np.array_equal(adapter.reset(), reference.reset())
    run_both(adapter, reference, n_steps=5)
    actions = np.zeros((N, 3), np.float32)
    actions[-1, -1] = np.nan
    with pytest.raises(ActionError):
        adapter.step(actions)
    run_both(adapter, reference, n_steps=10, action_seed=7)


def test_pickle_round_trip():
    adapter = AUVDepthSB3VecEnv(
        num_envs=3, seed=SEED, threads=2, max_episode_steps=6, base_controller="ct-dzc"
    )
    clone = pickle.loads(pickle.dumps(adapter))
    assert isinstance(clone, AUVDepthSB3VecEnv) and clone.num_envs == 3
    assert clone.observation_space == adapter.observation_space
    assert np.array_equal(clone.reset(), adapter.reset())


def test_short_ppo_run():
    torch = pytest.importorskip("torch")
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    venv = VecMonitor(AUVDepthSB3VecEnv(num_envs=N, seed=0, episode_time=1.0))
    model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    assert model.num_timesteps >= 256
    # VecMonitor saw whole episodes (20 steps each) and reported them.
    assert len(model.ep_info_buffer) > 0
    obs = venv.reset()
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (N, 3)
    assert all(venv.action_space.contains(a.astype(np.float32)) for a in actions)
    obs, rewards, dones, infos = venv.step(actions)
    assert obs.shape == (N, *venv.observation_space.shape) and np.all(np.isfinite(rewards))
