"""Restoring saved states through the binding, for every registered env: a saved
state carries its format version, mutated states raise ``StateError`` naming the
field or restore into an env that steps finitely, and states of another format
version are refused with both versions named. The Rust side (every configuration
kind, batches, the long fuzz) is ``rust/auv-core/tests/restore.rs``."""

from __future__ import annotations

import json
import pickle
import random

import gymnasium
import numpy as np
import pytest

import auv_gym
from auv_gym.errors import ConfigError, StateError
from auv_gym.registry import ENV_IDS, SPECS


def _mid_episode(env_id: str, steps: int = 5, **config):
    env = gymnasium.make(env_id, **config)
    env.reset(seed=3)
    for _ in range(steps):
        env.step(np.full(env.action_space.shape, 0.4, np.float32))
    return env


def test_state_error_is_a_config_error():
    assert issubclass(StateError, ConfigError) and issubclass(StateError, ValueError)
    assert auv_gym.StateError is StateError


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_saved_state_carries_its_format_version_and_restores(env_id):
    env = _mid_episode(env_id)
    core = env.unwrapped._core
    state = json.loads(core.get_state())
    assert state["format_version"] == 3
    copy = pickle.loads(pickle.dumps(env))
    action = np.full(env.action_space.shape, -0.3, np.float32)
    np.testing.assert_array_equal(env.step(action)[0], copy.step(action)[0])
    if SPECS[env_id].realistic:
        return  # its processes are on: no state of an older format can hold them
    # Format 2 (before the sea) has the layout without it; 1 (before the sensors and
    # events) and 0 (no key) also lack those.
    state["format_version"] = 2
    del state["cfg"]["sea"], state["episode"]["lp"]["plant"]["sea"]
    core.set_state(json.dumps(state))
    state["format_version"] = 1
    del state["cfg"]["sensing"], state["episode"]["lp"]["sensors"]
    del state["cfg"]["events"], state["episode"]["lp"]["plant"]["events"]
    core.set_state(json.dumps(state))
    del state["format_version"]
    core.set_state(json.dumps(state))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_newer_format_is_refused_naming_both_versions(env_id):
    core = _mid_episode(env_id).unwrapped._core
    state = json.loads(core.get_state())
    state["format_version"] = 99
    with pytest.raises(StateError, match=r"version 99.*0 to 3") as err:
        core.set_state(json.dumps(state))
    assert err.value.field == "format_version"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_an_edited_drawn_value_is_named(env_id):
    core = _mid_episode(env_id).unwrapped._core
    state = json.loads(core.get_state())
    plant = state["episode"]["lp"]["plant"]
    plant["divergence_limit"] = 5.0
    with pytest.raises(StateError) as err:
        core.set_state(json.dumps(state))
    assert err.value.field == "state.episode.lp.plant.divergence_limit"
    assert "seed draws" in str(err.value)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_runaway_state_is_refused(env_id):
    core = _mid_episode(env_id).unwrapped._core
    state = json.loads(core.get_state())
    state["episode"]["lp"]["plant"]["state"][0] = 1e9
    with pytest.raises(StateError, match="divergence limit") as err:
        core.set_state(json.dumps(state))
    assert err.value.field == "state.episode.lp.plant.state[0]"


def _mutate(value, rng: random.Random):
    """One node of the JSON tree changed: a number, a type, a length or a key."""
    nodes = []

    def walk(v, parent, key):
        if isinstance(v, dict):
            for k, x in v.items():
                walk(x, v, k)
        elif isinstance(v, list):
            for i, x in enumerate(v):
                walk(x, v, i)
        if parent is not None:
            nodes.append((parent, key))

    walk(value, None, None)
    episode = [n for n in nodes if n[0] is not value["cfg"]]
    parent, key = rng.choice(episode)
    old = parent[key]
    choices = [0.0, -1.0, 1e300, -1e300, 2e6, 1e12, "x", None, True, [], [1.0] * 9]
    if isinstance(old, (int, float)) and not isinstance(old, bool):
        choices += [old * 3.0, -old, old + 1e-9]
    if isinstance(old, list) and old:
        choices += [old[:-1], old + old[-1:]]
    parent[key] = rng.choice(choices)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_mutated_states_raise_state_error_or_step_finitely(env_id):
    env = _mid_episode(env_id, steps=7)
    core = env.unwrapped._core
    saved = core.get_state()
    rng = random.Random(env_id)
    rejected = 0
    for _ in range(60):
        state = json.loads(saved)
        for _ in range(rng.randint(1, 3)):
            _mutate(state, rng)
        try:
            core.set_state(json.dumps(state))
        except StateError as e:
            assert e.field, e
            rejected += 1
            continue
        for _ in range(3):
            obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
            assert np.isfinite(obs).all() and np.isfinite(reward)
            if terminated or truncated:
                env.reset()
        core.set_state(saved)
    assert rejected > 30


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_vector_env_states_are_checked_too(env_id):
    envs = gymnasium.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    envs.reset(seed=1)
    envs.step(np.zeros(envs.action_space.shape, np.float32))
    core = envs.unwrapped._batch.core if hasattr(envs.unwrapped, "_batch") else envs._batch.core
    state = json.loads(core.get_state())
    assert state["format_version"] == 3
    state["envs"][2][0]["episode"]["steps"] = 10**6
    with pytest.raises(StateError) as err:
        core.set_state(json.dumps(state))
    assert err.value.field.startswith("state.envs[2].episode")
    copy = pickle.loads(pickle.dumps(envs))
    action = np.full(envs.action_space.shape, 0.2, np.float32)
    np.testing.assert_array_equal(envs.step(action)[0], copy.step(action)[0])
