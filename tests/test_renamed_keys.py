"""Configuration keys the core renamed (``renamed_keys`` of each env's core class, shown
in ``EnvSpec.renamed_keys``): the former name still works for user code with a
``DeprecationWarning`` naming both keys, on every entry point of every env that has it;
the current names never warn; what auv-gym wrote before the rename (pickles, saved
states, suites) and the shipped run folders load without any warning.

Written against the registry, so a key renamed later is covered without a line here.
"""

from __future__ import annotations

import contextlib
import copy
import json
import pickle
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest

import auv_gym
from auv_gym.errors import ConfigError
from auv_gym.registry import ENV_IDS, SPECS
from auv_gym.sb3 import make_sb3_vec_env
from auv_gym.suite import load_suite, parse_suite, validate_cases

ROOT = Path(__file__).resolve().parents[1]
RUN_RECORDS = sorted((ROOT / "training" / "pretrained").glob("**/run.json"))
SHIPPED_SUITES = sorted(p.stem for p in (ROOT / "auv_gym" / "suites").glob("*.json"))


def renamed_cases() -> list[Any]:
    """(env_id, former, name, keywords with the new name): for each renamed key, a
    value that is not the default (a residual variant of the registry that sets it),
    with the variant's base controller."""
    out = []
    for env_id in ENV_IDS:
        spec = SPECS[env_id]
        for old, new in spec.renamed_keys:
            base = next(c for c in spec.controllers if not c.endswith("-tuned"))
            variants = [v.kwargs for v in spec.residual_variants.values() if new in v.kwargs]
            for kwargs in variants:
                out.append(pytest.param(env_id, old, new, {"base_controller": base, **kwargs},
                                        id=f"{env_id}-{old}-{kwargs[new]}"))
    return out


RENAMED = renamed_cases()
EVERY_RENAMED = pytest.mark.parametrize(("env_id", "old", "new", "kwargs"), RENAMED)


def with_old_name(kwargs: dict[str, Any], old: str, new: str) -> dict[str, Any]:
    return {(old if k == new else k): v for k, v in kwargs.items()}


@contextlib.contextmanager
def no_warnings() -> Iterator[None]:
    """Every warning is an error, but Gymnasium's note that a -v0 env has a -v1."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*is out of date. You should consider upgrading")
        yield


def deprecations(record: pytest.WarningsRecorder, old: str) -> list[warnings.WarningMessage]:
    return [w for w in record.list if issubclass(w.category, DeprecationWarning) and f"`{old}`" in str(w.message)]


def test_the_registry_knows_the_auv_rename():
    """The rename this test file was written for: AUVDepth's residual_mode is the ROV's action_mode."""
    for env_id in ("AUVDepth-v0", "AUVDepth-v1", "AUVDepth-v2"):
        assert SPECS[env_id].renamed_keys == [("residual_mode", "action_mode")]
    for env_id in ("ROVPositioning-v0", "ROVPositioning-v1", "ROVPositioning-v2", "AUVPitch-v0"):
        assert SPECS[env_id].renamed_keys == []
    assert len(RENAMED) == 6  # AUVDepth-v0/v1/v2 x reference/gains


@EVERY_RENAMED
def test_default_config_has_the_new_name_only(env_id, old, new, kwargs):
    for scenario in {SPECS[env_id].default_scenario, "randomized"}:
        cfg = auv_gym.default_config(env_id, scenario)
        assert new in cfg and old not in cfg


@EVERY_RENAMED
def test_the_former_name_warns_and_means_the_new_one(env_id, old, new, kwargs):
    expected = gymnasium.make(env_id, **kwargs).unwrapped
    with pytest.warns(DeprecationWarning) as record:
        env = gymnasium.make(env_id, **with_old_name(kwargs, old, new))
    (warning,) = deprecations(record, old)
    assert f"`{old}`" in str(warning.message) and f"`{new}`" in str(warning.message)
    # Attributed to the line that called gymnasium.make, not to auv-gym or Gymnasium.
    assert warning.filename == __file__
    assert env.unwrapped.config == expected.config and old not in env.unwrapped.config
    assert env.action_space == expected.action_space and env.observation_space == expected.observation_space
    first, second = env.reset(seed=3), expected.reset(seed=3)
    assert np.array_equal(first[0], second[0])
    action = env.action_space.sample()
    assert np.array_equal(env.step(action)[0], expected.step(action)[0])


@EVERY_RENAMED
def test_the_former_name_warns_on_every_entry_point(env_id, old, new, kwargs, env_class):
    old_kwargs = with_old_name(kwargs, old, new)
    spec = SPECS[env_id]
    makers = {
        "class": lambda kw: env_class(env_id)(spec.default_scenario, **kw),
        "make_vec": lambda kw: gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kw),
        "sb3": lambda kw: make_sb3_vec_env(env_id, 2, scenario=spec.default_scenario, **kw),
        "case": lambda kw: load_suite(spec.suites["test"]).cases[0].make_env(env_id, **kw),
    }
    for name, make in makers.items():
        with no_warnings():
            new_env = make(kwargs)
        with pytest.warns(DeprecationWarning) as record:
            old_env = make(old_kwargs)
        (warning,) = deprecations(record, old)
        assert f"`{new}`" in str(warning.message) and warning.filename == __file__, name
        assert old_env.action_space == new_env.action_space, name
        old_env.close()
        new_env.close()


@EVERY_RENAMED
def test_the_former_name_warns_in_reset_options_and_baselines(env_id, old, new, kwargs):
    env = gymnasium.make(env_id, **kwargs)
    with pytest.warns(DeprecationWarning, match=f"`{old}`"):
        env.reset(seed=0, options={"config": {old: kwargs[new]}})
    if SPECS[env_id].core == "Depth":
        from auv_gym.baselines import simulate_base

        with pytest.warns(DeprecationWarning, match=f"`{old}`"):
            old_run = simulate_base("ct", duration=0.01, **{old: kwargs[new]})
        new_run = simulate_base("ct", duration=0.01, **{new: kwargs[new]})
        assert all(np.array_equal(old_run[k], new_run[k]) for k in new_run)


@EVERY_RENAMED
def test_both_names_at_once_is_an_error_naming_the_former(env_id, old, new, kwargs):
    with pytest.raises(ConfigError) as exc_info:
        gymnasium.make(env_id, **kwargs, **{old: kwargs[new]})
    assert exc_info.value.field == old and f"`{new}`" in str(exc_info.value)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_the_current_names_make_no_warning(env_id):
    """Every residual variant of the registry (the keys training and the baselines use), on
    every entry point, and a pickle round trip, without a warning of any kind."""
    spec = SPECS[env_id]
    configs = [{}] + [{"base_controller": c, **v.kwargs} for c in spec.controllers[:1] for v in spec.residual_variants.values()]
    with no_warnings():
        for kwargs in configs:
            env = gymnasium.make(env_id, **kwargs)
            env.reset(seed=0)
            pickle.loads(pickle.dumps(env.unwrapped)).close()
            vec = gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
            copy.deepcopy(vec).close()
            make_sb3_vec_env(env_id, 2, **kwargs).close()
            env.close()
            vec.close()


def as_saved_before_the_rename(state: Any, old: str, new: str) -> Any:
    """``state`` (a pickle state, nested dicts and the core's JSON strings) as auv-gym
    wrote it before ``old`` was renamed ``new``: every top-level ``new`` key named ``old``."""
    if isinstance(state, dict):
        return {(old if k == new else k): as_saved_before_the_rename(v, old, new) for k, v in state.items()}
    if isinstance(state, tuple):
        return tuple(as_saved_before_the_rename(v, old, new) for v in state)
    if isinstance(state, str) and state.startswith("{"):
        assert f'"{old}"' not in state
        return state.replace(f'"{new}"', f'"{old}"')
    return state


@EVERY_RENAMED
def test_a_pickle_from_before_the_rename_restores_silently(env_id, old, new, kwargs):
    env = gymnasium.make(env_id, **kwargs).unwrapped
    env.reset(seed=5, options={"config": {"episode_time": 3.0}})
    env.step(env.action_space.sample())
    state = env.__getstate__()
    old_state = as_saved_before_the_rename(state, old, new)
    assert old in old_state["_ezpickle_kwargs"] and f'"{old}"' in old_state["_native_state"]["core"]
    restored = env.__class__.__new__(env.__class__)
    with no_warnings():
        restored.__setstate__(old_state)
    assert restored.config == env.config
    action = env.action_space.sample()
    a, b = env.step(action), restored.step(action)
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    # Pickled again, it carries the new name.
    assert new in restored.__getstate__()["_ezpickle_kwargs"]


@EVERY_RENAMED
def test_vector_pickles_from_before_the_rename_restore_silently(env_id, old, new, kwargs):
    spec = SPECS[env_id]
    for make in (
        lambda: gymnasium.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kwargs).unwrapped,
        lambda: make_sb3_vec_env(env_id, 2, scenario=spec.default_scenario, **kwargs),
    ):
        vec = make()
        vec.reset()
        old_state = as_saved_before_the_rename(vec.__getstate__(), old, new)
        assert old in old_state["init"]
        restored = vec.__class__.__new__(vec.__class__)
        with no_warnings():
            restored.__setstate__(old_state)
        assert restored.action_space == vec.action_space


@pytest.mark.parametrize("record", RUN_RECORDS, ids=lambda p: str(p.parent.relative_to(ROOT / "training" / "pretrained")))
def test_shipped_run_folders_make_their_env_without_warnings(record):
    """A run folder's env keywords, read back with ``auv_gym.migrate_config`` (what
    training does), make the env silently; as recorded they may hold a former name,
    which would warn."""
    run = json.loads(record.read_text())
    env_id, kwargs = run["env_id"], run["env_kwargs"]
    migrated = auv_gym.migrate_config(env_id, kwargs)
    assert not {old for old, _ in SPECS[env_id].renamed_keys} & set(migrated)
    with no_warnings():
        gymnasium.make(env_id, **migrated).close()
    if migrated != kwargs:  # the test can fail: the recorded keywords warn
        with pytest.warns(DeprecationWarning):
            gymnasium.make(env_id, **kwargs).close()


def test_some_shipped_run_folder_records_the_former_name():
    """The shipped AUV runs were recorded with residual_mode: the migration above is exercised."""
    assert any("residual_mode" in json.loads(p.read_text())["env_kwargs"] for p in RUN_RECORDS)


@pytest.mark.parametrize("name", SHIPPED_SUITES)
def test_shipped_suites_load_and_make_their_envs_without_warnings(name):
    with no_warnings():
        validate_cases(load_suite(name))


@EVERY_RENAMED
def test_a_suite_written_before_the_rename_loads_silently(env_id, old, new, kwargs):
    data = {"name": "old", "version": 1, "env_id": env_id,
            "cases": [{"id": "c0", "scenario": SPECS[env_id].default_scenario, "seed": 1,
                       "config": with_old_name(kwargs, old, new)}]}
    with no_warnings():
        suite = parse_suite(data)
        (case,) = suite.cases
        assert case.config == kwargs
        env = case.make_env(env_id)
        env.reset(options={"case": {"scenario": case.scenario, "seed": 2, "config": data["cases"][0]["config"]}})
    assert env.unwrapped.config[new] == kwargs[new]


def test_migrate_config_is_silent_and_checks_the_env_id():
    with no_warnings():
        out = auv_gym.migrate_config("AUVDepth-v1", {"residual_mode": "gains", "plant": {"mass": 31.0}})
    assert out == {"action_mode": "gains", "plant": {"mass": 31.0}}
    assert auv_gym.migrate_config("ROVPositioning-v1", {"action_mode": "gains"}) == {"action_mode": "gains"}
    with pytest.raises(ConfigError) as exc_info:
        auv_gym.migrate_config("AUVDepth-v9", {})
    assert exc_info.value.field == "env_id"
