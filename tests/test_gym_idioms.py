"""Gymnasium idioms on every registered env: ``reset(options=...)`` for one episode,
``AutoresetMode.DISABLED`` with ``reset_mask`` (bit for bit against ``SyncVectorEnv``),
``render_fps`` from ``control_dt``, and error fields passed as keywords."""

from __future__ import annotations

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import auv_gym
from auv_gym.registry import SPECS
from auv_gym.errors import ConfigError, ConfigTypeError, ResetNeededError, UnknownConfigKeyError
from auv_gym.suite import Case, load_suite

ENV_IDS = pytest.mark.parametrize("env_id", auv_gym.ENV_IDS)
WITH_SUITES = pytest.mark.parametrize("env_id", [i for i in auv_gym.ENV_IDS if SPECS[i].suites])
WITH_BASE = pytest.mark.parametrize("env_id", [i for i in auv_gym.ENV_IDS if SPECS[i].controllers])
# A pinned start: every env's nominal initial state, which no randomized draw hits.
PINNED = {"initial": {"randomize": False}}


def rollout(env: gym.Env, steps: int, action_seed: int = 0, **reset_kwargs) -> list[np.ndarray]:
    """Observations, rewards and infos' states of one episode prefix, as flat arrays."""
    rng = np.random.default_rng(action_seed)
    obs, info = env.reset(**reset_kwargs)
    out = [obs.copy(), np.asarray(info["state"]).copy()]
    for _ in range(steps):
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        out += [obs.copy(), np.array([reward]), np.asarray(info["state"]).copy()]
        if terminated or truncated:
            break
    return out


def same(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))


# -- reset(options=...) ------------------------------------------------------------------


@ENV_IDS
def test_config_option_applies_to_one_episode_and_keeps_the_seed_sequence(env_id):
    plain, optioned = gym.make(env_id), gym.make(env_id)
    pinned = gym.make(env_id, **PINNED)
    first = rollout(plain, 10, seed=3)
    assert same(rollout(optioned, 10, seed=3), first)
    # The pinned episode is the one a pinned env would draw from the same seed sequence.
    rollout(pinned, 10, seed=3)
    want_pinned = rollout(pinned, 10)
    got_pinned = rollout(optioned, 10, options={"config": PINNED})
    assert same(got_pinned, want_pinned)
    assert not same(got_pinned, rollout(plain, 10))
    # Without options the env's own configuration returns, and the sequence continued.
    assert same(rollout(optioned, 10), rollout(plain, 10))
    assert optioned.unwrapped.config == plain.unwrapped.config


@ENV_IDS
def test_case_option_reproduces_the_case(env_id):
    case = Case("pinned", "randomized", 12, PINNED)
    want = rollout(case.make_env(env_id), 20, seed=case.seed)
    env = gym.make(env_id)
    rollout(env, 3, seed=99)
    assert same(rollout(env, 20, options={"case": case}), want)
    as_dict = {"scenario": case.scenario, "seed": case.seed, "config": case.config}
    assert same(rollout(env, 20, options={"case": as_dict}), want)
    # An explicit seed overrides the case's own.
    other = rollout(env, 20, seed=case.seed + 1, options={"case": case})
    assert same(other, rollout(case.make_env(env_id), 20, seed=case.seed + 1))


@WITH_SUITES
def test_case_option_reproduces_a_shipped_suite_case(env_id):
    suite = load_suite(SPECS[env_id].suites["test"])
    case = suite.cases[1]
    env = gym.make(env_id)
    rollout(env, 3, seed=99)
    assert same(rollout(env, 20, options={"case": case}), rollout(case.make_env(env_id), 20, seed=case.seed))


@ENV_IDS
def test_pickle_mid_optioned_episode_continues(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=5, options={"config": PINNED})
    for _ in range(3):
        env.step(env.action_space.sample() * 0)
    for clone in (pickle.loads(pickle.dumps(env)), copy.deepcopy(env)):
        a = np.full(env.action_space.shape, 0.3, dtype=np.float32)
        assert np.array_equal(clone.step(a)[0], copy.deepcopy(env).step(a)[0])
        # The clone returns to its own configuration at the next plain reset.
        clone.reset()
        assert clone.config == gym.make(env_id).unwrapped.config


@ENV_IDS
@pytest.mark.parametrize(
    "options, error, field",
    [
        ({"seed_offset": 1}, UnknownConfigKeyError, "options.seed_offset"),
        ({"config": 3}, ConfigTypeError, "options.config"),
        ({"config": {}, "case": {}}, ConfigError, "options"),
        ({"case": "c1"}, ConfigTypeError, "options.case"),
        ({"case": {"scenario": "randomized", "config": {}}}, ConfigError, "options.case.seed"),
        ({"config": {"control_dt": -1.0}}, ConfigError, "control_dt"),
        ({"config": {"plant": {"nonsense": 1.0}}}, UnknownConfigKeyError, "plant.nonsense"),
    ],
)
def test_bad_options_name_the_field_and_leave_the_env_usable(env_id, options, error, field):
    env = gym.make(env_id)
    env.reset(seed=0)
    with pytest.raises(error) as exc_info:
        env.reset(options=options)
    assert exc_info.value.field == field
    assert same(rollout(env, 5, seed=1), rollout(gym.make(env_id), 5, seed=1))


@WITH_BASE
def test_options_that_change_the_spaces_are_rejected(env_id):
    env = gym.make(env_id)
    with pytest.raises(ConfigError) as exc_info:
        env.reset(options={"config": {"base_controller": SPECS[env_id].controllers[0]}})
    assert exc_info.value.field == "options.config"


# -- AutoresetMode.DISABLED --------------------------------------------------------------


def variants() -> list:
    """(env_id, make kwargs) of every env, alone and on its last base controller."""
    out = []
    for env_id, spec in SPECS.items():
        out.append(pytest.param(env_id, {}, id=f"{env_id}-plain"))
        if spec.controllers:
            out.append(pytest.param(env_id, {"base_controller": spec.controllers[-1]}, id=f"{env_id}-base"))
    return out


@pytest.mark.parametrize(("env_id", "config"), variants())
def test_disabled_autoreset_matches_sync_vector_env(env_id, config):
    short = {"episode_time": 0.2, **config}
    n = 3
    native = gym.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=AutoresetMode.DISABLED, **short
    )
    assert native.metadata["autoreset_mode"] is AutoresetMode.DISABLED
    reference = SyncVectorEnv([lambda: gym.make(env_id, **short)] * n, autoreset_mode=AutoresetMode.DISABLED)
    got, want = native.reset(seed=7), reference.reset(seed=7)
    assert np.array_equal(got[0], want[0])
    rng = np.random.default_rng(0)
    done = np.zeros(n, dtype=bool)
    resets = 0
    for t in range(30):
        if done.any():
            # Reset only the ended envs, one of them with an explicit seed.
            seeds = [100 + t if i == int(np.flatnonzero(done)[0]) else None for i in range(n)]
            got = native.reset(seed=seeds, options={"reset_mask": done.copy()})
            want = reference.reset(seed=seeds, options={"reset_mask": done.copy()})
            assert np.array_equal(got[0], want[0]), f"step {t}: reset observations differ"
            for key in ("episode_seed", "time"):
                assert np.array_equal(got[1][key][done], want[1][key][done])
            resets += 1
        actions = rng.uniform(-1, 1, native.action_space.shape).astype(np.float32)
        o, r, term, trunc, info = native.step(actions)
        wo, wr, wterm, wtrunc, winfo = reference.step(actions)
        assert np.array_equal(o, wo) and np.array_equal(r, wr), f"step {t}"
        assert np.array_equal(term, wterm) and np.array_equal(trunc, wtrunc), f"step {t}"
        assert np.array_equal(info["state"], winfo["state"]), f"step {t}"
        assert "final_obs" not in info
        done = term | trunc
    assert resets >= 3


@ENV_IDS
def test_disabled_autoreset_refuses_to_step_an_ended_env(env_id):
    env = gym.make_vec(
        env_id, num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="Disabled", episode_time=0.1
    )
    env.reset(seed=0)
    zeros = np.zeros(env.action_space.shape, dtype=np.float32)
    env.step(zeros)
    *_, term, trunc, _ = env.step(zeros)
    assert (term | trunc).all()
    state = env.unwrapped._batch.core.get_state()
    with pytest.raises(ResetNeededError, match="env 0"):
        env.step(zeros)
    assert env.unwrapped._batch.core.get_state() == state, "a refused step moved an env"
    env.reset(options={"reset_mask": np.array([True, False])})
    with pytest.raises(ResetNeededError, match="env 1"):
        env.step(zeros)


@ENV_IDS
def test_unknown_vector_reset_option_is_rejected(env_id):
    env = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(UnknownConfigKeyError) as exc_info:
        env.reset(options={"resetmask": np.array([True, True])})
    assert exc_info.value.field == "options.resetmask"


def test_unknown_autoreset_mode_names_the_field():
    with pytest.raises(ConfigError) as exc_info:
        gym.make_vec("AUVDepth-v0", num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="Later")
    assert exc_info.value.field == "autoreset_mode"


# -- metadata and errors -----------------------------------------------------------------


@ENV_IDS
@pytest.mark.parametrize("control_dt", [0.05, 0.1, 0.02])
def test_render_fps_follows_control_dt(env_id, control_dt):
    env = gym.make(env_id, control_dt=control_dt)
    assert env.metadata["render_fps"] == pytest.approx(1.0 / control_dt)
    assert type(env.unwrapped).metadata["render_fps"] == 20, "the class metadata must not change"


def test_error_field_is_a_keyword_and_survives_gymnasium_make():
    err = ConfigError("bad", field="plant.mass")
    assert err.field == "plant.mass" and str(err) == "bad"
    assert ConfigError("no field").field is None
    # gymnasium.make re-raises TypeErrors as type(e)(message): the field survives.
    with pytest.raises(ConfigTypeError) as exc_info:
        gym.make("AUVDepth-v0", plant={"mass": "heavy"})
    assert exc_info.value.field == "plant.mass"
    assert "was raised from the environment creator" in str(exc_info.value)
