"""The hindsight planner through the binding (every env) and ``training.bound``."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the envs)
from auv_gym.errors import ConfigError, ConfigTypeError, ResetNeededError, UnknownConfigKeyError
from auv_gym.registry import ENV_IDS

TINY = {"horizon": 20, "samples": 2, "refine_passes": 1, "refine_samples": 2}


def short_env(env_id: str) -> gym.Env:
    return gym.make(env_id, episode_time=1.0)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_hindsight_plan_replays_to_its_return_and_is_reproducible(env_id):
    env = short_env(env_id)
    env.reset(seed=3)
    core = env.unwrapped._core
    actions, rewards, terminated, (receding, zero, refined) = core.plan_episode(json.dumps(TINY))
    assert actions.shape == (len(rewards), env.action_space.shape[0]) and np.all(np.abs(actions) <= 1.0)
    assert np.array_equal(actions, actions.astype(np.float32).astype(np.float64))
    assert refined == sum(rewards.tolist()) and refined >= max(receding, zero)  # summed in order, as in Rust
    # The env itself was not stepped: replaying from its state earns the same rewards.
    replayed = []
    for a in actions.astype(np.float32):
        _, r, term, trunc, _ = env.step(a)
        replayed.append(r)
    assert np.array_equal(replayed, rewards) and (term or trunc) and term == terminated
    env.reset(seed=3)
    again = core.plan_episode(json.dumps(TINY))
    assert np.array_equal(again[0], actions) and np.array_equal(again[1], rewards)
    env.close()


@pytest.mark.parametrize("settings, error, field", [
    ({"horizon": 0}, ConfigError, "planner.horizon"),
    ({"noise": 3.0}, ConfigError, "planner.noise"),
    ({"method": "cem", "samples": 2, "elites": 3}, ConfigError, "planner.elites"),
    ({"samples": "many"}, ConfigTypeError, "planner.samples"),
    ({"horizn": 5}, UnknownConfigKeyError, "planner.horizn"),
])
def test_bad_planner_settings_raise_typed_errors_naming_the_field(settings, error, field):
    env = short_env("AUVDepth-v1")
    env.reset(seed=0)
    with pytest.raises(error) as info:
        env.unwrapped._core.plan_episode(json.dumps(settings))
    assert info.value.field == field


def test_planning_needs_a_reset():
    env = short_env("AUVDepth-v1")
    with pytest.raises(ResetNeededError):
        env.unwrapped._core.plan_episode("{}")


def test_the_bound_command_on_a_tiny_budget(tmp_path):
    from training.analysis import bound

    out = tmp_path / "bound.md"
    assert bound.main(["--env", "AUVDepth-v2", "--suite", "depth-val-v3", "--cases", "2", "--check", "1",
                       "--scratch", "--planner", json.dumps(TINY), "--out", str(out)]) == 0
    result = json.loads(out.with_suffix(".json").read_text())
    assert result["summary"]["cases"] == 2 and result["summary"]["bound_above_base"] == 0
    for row in result["cases"]:
        assert row["bound"]["objective"] <= row["base"]["objective"] + 1e-9
        assert row["bound"]["objective"] == min(row["residual"]["objective"], row["scratch"]["objective"])
    assert result["convergence"]["planner"]["samples"] == 2 * TINY["samples"]
    assert "hindsight bound" in out.read_text() and out.with_suffix(".png").stat().st_size > 10_000



def test_the_timing_command_prints_one_line_per_env(capsys, monkeypatch):
    from training.analysis import bound

    monkeypatch.setattr(bound, "PLANNER", {**bound.PLANNER, **TINY})
    assert bound.main(["--timing"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [ln.split(" ")[0] for ln in lines] == ["AUVDepth-v2", "ROVPositioning-v2"]
    assert all("real-time factor" in ln and "one plan (40 env steps)" in ln for ln in lines)
