"""Pickling, deep copies and envs in other processes.

* ``pickle`` / ``copy.deepcopy`` mid-episode of single envs (with and without a base
  controller), native vector envs and the SB3 adapter: the docstrings promise that the
  copy "continues the same trajectory bit for bit". Each case is checked twice: bit for
  bit and to within float rounding, so a
  logic error in what pickling carries (RNG positions, episode bookkeeping, seeds) still
  fails loudly.
* ``gymnasium.vector.AsyncVectorEnv`` (spawned workers) gives exactly what
  ``SyncVectorEnv`` gives with the same seeds; SB3's ``SubprocVecEnv`` exactly what
  ``DummyVecEnv`` gives.
* A native vector env pickled into a spawned process continues there.

Every subprocess env is closed, and every worker process joined, before a test ends.
"""

from __future__ import annotations

import copy
import multiprocessing
import pickle
from typing import Any

import gymnasium
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the env ids)

ENV_IDS = ("AUVDepth-v0", "ROVPositioning-v0")
BASES = {"AUVDepth-v0": "ct-aftc-dzc", "ROVPositioning-v0": "afsmc"}
# 20-step episodes: 15 steps before the copy and 30 after cross an episode end, so the
# copy must also carry the seed sequence of the later, unseeded resets.
SHORT = {"episode_time": 1.0}
BEFORE, AFTER = 15, 30



# --------------------------------------------------------------------------- comparisons


def assert_same(x: Any, y: Any, where: str = "") -> None:
    """Bit-identical values (dtypes and types included), recursing into containers."""
    if isinstance(x, dict):
        assert isinstance(y, dict) and x.keys() == y.keys(), f"{where}: keys {sorted(x)} != {sorted(y)}"
        for key in x:
            assert_same(x[key], y[key], f"{where}[{key!r}]")
    elif isinstance(x, (tuple, list)):
        assert type(x) is type(y) and len(x) == len(y), f"{where}: {x!r} != {y!r}"
        for i, (a, b) in enumerate(zip(x, y)):
            assert_same(a, b, f"{where}[{i}]")
    elif isinstance(x, np.ndarray):
        assert isinstance(y, np.ndarray), f"{where}: {x!r} != {y!r}"
        assert x.dtype == y.dtype and x.shape == y.shape, f"{where}: {x!r} != {y!r}"
        if x.dtype == object:  # termination reasons; SAME_STEP's final observations
            for i, (a, b) in enumerate(zip(x.ravel(), y.ravel())):
                assert_same(a, b, f"{where}[{i}]")
        else:
            assert np.array_equal(x, y), f"{where}: {x!r} != {y!r}"
    else:
        assert type(x) is type(y) and x == y, f"{where}: {x!r} != {y!r}"


def assert_close(x: Any, y: Any, where: str = "") -> None:
    """As :func:`assert_same`, but floating-point values may differ by rounding; flags,
    integers (episode seeds), strings and shapes must still match exactly."""
    if isinstance(x, dict):
        assert isinstance(y, dict) and x.keys() == y.keys(), f"{where}: keys {sorted(x)} != {sorted(y)}"
        for key in x:
            assert_close(x[key], y[key], f"{where}[{key!r}]")
    elif isinstance(x, (tuple, list)):
        assert type(x) is type(y) and len(x) == len(y), f"{where}: {x!r} != {y!r}"
        for i, (a, b) in enumerate(zip(x, y)):
            assert_close(a, b, f"{where}[{i}]")
    elif isinstance(x, np.ndarray) and x.dtype == object:
        assert isinstance(y, np.ndarray) and y.dtype == object, f"{where}: {x!r} != {y!r}"
        assert x.shape == y.shape, f"{where}: {x!r} != {y!r}"
        for i, (a, b) in enumerate(zip(x.ravel(), y.ravel())):
            assert_close(a, b, f"{where}[{i}]")
    elif isinstance(x, np.ndarray) and x.dtype.kind == "f":
        assert isinstance(y, np.ndarray), f"{where}: {x!r} != {y!r}"
        assert x.dtype == y.dtype and x.shape == y.shape, f"{where}: {x!r} != {y!r}"
        tol = 1e-5 if x.dtype == np.float32 else 1e-9
        assert np.allclose(x, y, rtol=tol, atol=tol), f"{where}: {x!r} != {y!r}"
    elif isinstance(x, (float, np.floating)):
        assert type(x) is type(y) and abs(x - y) <= 1e-9 * max(1.0, abs(x)), f"{where}: {x!r} != {y!r}"
    else:
        assert_same(x, y, where)


COMPARE = {"identical": assert_same, "close": assert_close}
# "identical" is what the docstrings promise; "close" passes today and guards the rest.
# "identical" is a regression test: the JSON state used to parse floats to within 1 ULP only
# (fixed by serde_json's float_roundtrip feature).
COMPARISONS = ["identical", "close"]


def clone(obj: Any, how: str) -> Any:
    return pickle.loads(pickle.dumps(obj)) if how == "pickle" else copy.deepcopy(obj)


# --------------------------------------------------------------------------- single envs


def single_steps(env: gymnasium.Env, rng: np.random.Generator, n: int) -> list[tuple]:
    """``n`` random steps; an ended episode is reset without a seed (its reset is recorded)."""
    out = []
    for _ in range(n):
        step = env.step(rng.uniform(-1, 1, env.action_space.shape))
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


@pytest.mark.parametrize("compare", COMPARISONS)
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
@pytest.mark.parametrize("base", [False, True], ids=["no-base", "base"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_single_env_copy_mid_episode_continues_the_trajectory(env_id, base, how, compare):
    config = {**SHORT, **({"base_controller": BASES[env_id]} if base else {})}
    env = gymnasium.make(env_id, **config)
    env.reset(seed=3)
    single_steps(env, np.random.default_rng(0), BEFORE)
    twin = clone(env, how)
    assert twin is not env and twin.unwrapped.config == env.unwrapped.config
    original = single_steps(env, np.random.default_rng(1), AFTER)
    copied = single_steps(twin, np.random.default_rng(1), AFTER)
    assert any(len(t) == 2 for t in original), "no episode ended after the copy"
    COMPARE[compare](copied, original, "transitions")
    env.close()
    twin.close()


# --------------------------------------------------------------------------- native vector envs


def make_native(env_id: str, **config: Any) -> gymnasium.vector.VectorEnv:
    return gymnasium.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", **config)


def vector_steps(env: Any, rng: np.random.Generator, n: int) -> list[tuple]:
    return [env.step(rng.uniform(-1, 1, env.action_space.shape)) for _ in range(n)]


@pytest.mark.parametrize("compare", COMPARISONS)
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
@pytest.mark.parametrize("autoreset_mode", ["NextStep", "SameStep"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_native_vector_env_copy_mid_episode_continues_the_trajectories(env_id, autoreset_mode, how, compare):
    env = make_native(env_id, autoreset_mode=autoreset_mode, base_controller=BASES[env_id], **SHORT)
    env.reset(seed=[3, 4, 5])
    vector_steps(env, np.random.default_rng(0), BEFORE)
    twin = clone(env, how)
    assert twin.autoreset_mode == env.autoreset_mode
    original = vector_steps(env, np.random.default_rng(1), AFTER)
    copied = vector_steps(twin, np.random.default_rng(1), AFTER)
    assert any(t[3].any() for t in original), "no episode ended after the copy"
    COMPARE[compare](copied, original, "transitions")
    env.close()
    twin.close()


# --------------------------------------------------------------------------- the SB3 adapter


@pytest.mark.parametrize("compare", COMPARISONS)
@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_adapter_copy_mid_episode_continues_the_trajectories(env_id, how, compare):
    pytest.importorskip("stable_baselines3")  # the train extra; CI installs it
    from auv_gym.sb3 import SB3_VEC_ENVS

    env = SB3_VEC_ENVS[env_id](num_envs=2, seed=3, base_controller=BASES[env_id], **SHORT)
    env.reset()
    shape = (env.num_envs, *env.action_space.shape)
    rng = np.random.default_rng(0)
    for _ in range(BEFORE):
        env.step(rng.uniform(-1, 1, shape))
    twin = clone(env, how)
    original = [env.step(a) for a in np.random.default_rng(1).uniform(-1, 1, (AFTER, *shape))]
    copied = [twin.step(a) for a in np.random.default_rng(1).uniform(-1, 1, (AFTER, *shape))]
    assert any(t[2].any() for t in original), "no episode ended after the copy"
    COMPARE[compare](copied, original, "transitions")
    env.close()
    twin.close()


# --------------------------------------------------------------------------- subprocess vector envs


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_async_vector_env_matches_sync_vector_env(env_id):
    # Spawned workers build their env from the (cloudpickled) lambda; a fresh interpreter
    # has not imported auv_gym, so the id names its module ("auv_gym:AUVDepth-v0").
    fns = [lambda env_id=env_id: gymnasium.make(f"auv_gym:{env_id}", **SHORT)] * 2
    sync = gymnasium.vector.SyncVectorEnv(fns)
    async_env = gymnasium.vector.AsyncVectorEnv(fns, context="spawn")
    try:
        assert_same(async_env.reset(seed=7), sync.reset(seed=7), "reset")
        actions = np.random.default_rng(2).uniform(-1, 1, (20, *sync.action_space.shape)).astype(np.float32)
        ended = False
        for k, a in enumerate(actions):
            got, want = async_env.step(a), sync.step(a)
            assert_same(got, want, f"step {k}")
            ended |= bool(want[3].any())
        assert ended, "no episode ended"
    finally:
        async_env.close()
        sync.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_subproc_vec_env_matches_dummy_vec_env(env_id):
    pytest.importorskip("stable_baselines3")  # the train extra; CI installs it
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [lambda env_id=env_id: gymnasium.make(f"auv_gym:{env_id}", **SHORT)] * 2  # see above
    dummy = DummyVecEnv(fns)
    # Forked workers (the test above spawns): a spawned SB3 worker re-imports torch, which
    # takes seconds. Where fork does not exist, spawn.
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    subproc = SubprocVecEnv(fns, start_method=method)
    try:
        dummy.seed(11)
        subproc.seed(11)
        assert_same(subproc.reset(), dummy.reset(), "reset")
        shape = (20, 2, *dummy.action_space.shape)
        actions = np.random.default_rng(3).uniform(-1, 1, shape).astype(np.float32)
        ended = False
        for k, a in enumerate(actions):
            (obs, rewards, dones, infos), want = subproc.step(a), dummy.step(a)
            # SB3's two classes differ in containers: DummyVecEnv stores rewards in a float32
            # buffer and returns infos as a list, SubprocVecEnv stacks the float64 rewards
            # and returns a tuple of infos.
            assert rewards.dtype == np.float64 and want[1].dtype == np.float32
            assert_same((obs, rewards.astype(np.float32), dones, list(infos)), want, f"step {k}")
            ended |= bool(want[2].any())
        assert ended, "no episode ended"
    finally:
        subproc.close()
        dummy.close()


# The spawned child runs this source through the builtin ``exec`` (pickled by reference),
# so nothing has to import this test module there, whatever pytest's import mode.
CHILD = """
import pickle
env, actions = pickle.loads(payload)
try:
    steps = [env.step(a) for a in actions]
finally:
    env.close()
conn.send_bytes(pickle.dumps(steps))
conn.close()
"""


@pytest.fixture(scope="module")
def spawned_continuation() -> tuple[list[tuple], list[tuple]]:
    """A native vector env pickled mid-episode into a spawned process, which continues
    it with the same actions as the original here: ``(child's steps, original's steps)``."""
    env = make_native("ROVPositioning-v0", base_controller="smc", **SHORT)
    env.reset(seed=[1, 2, 3])
    vector_steps(env, np.random.default_rng(0), BEFORE)
    actions = np.random.default_rng(1).uniform(-1, 1, (AFTER, *env.action_space.shape))
    payload = pickle.dumps((env, actions))
    ctx = multiprocessing.get_context("spawn")
    parent_end, child_end = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=exec, args=(CHILD, {"payload": payload, "conn": child_end}), daemon=True)
    proc.start()
    try:
        child_end.close()
        assert parent_end.poll(120), "the spawned process sent nothing"
        child = pickle.loads(parent_end.recv_bytes())
    finally:
        proc.join(30)
        if proc.is_alive():
            proc.terminate()
            proc.join()
        parent_end.close()
    assert proc.exitcode == 0, f"the spawned process exited with {proc.exitcode}"
    original = [env.step(a) for a in actions]
    env.close()
    assert any(t[3].any() for t in original), "no episode ended after the copy"
    return child, original


@pytest.mark.parametrize("compare", COMPARISONS)
def test_native_vector_env_pickled_into_a_spawned_process_continues_there(spawned_continuation, compare):
    child, original = spawned_continuation
    COMPARE[compare](child, original, "transitions")
