"""The hindsight planner and the causal oracle through the binding (every env) and
``training.bound``."""

from __future__ import annotations

import dataclasses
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


NO_CAUSAL_MODEL = {"AUVPitch-v0"}
"""Envs whose task has no causal model (``Task::causal_model``)."""


@pytest.mark.parametrize("model", ["causal", "nominal"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_causal_plan_replays_to_its_return_and_is_reproducible(env_id, model):
    env = short_env(env_id)
    env.reset(seed=4)
    core = env.unwrapped._core
    if env_id in NO_CAUSAL_MODEL:
        with pytest.raises(ConfigError) as info:
            core.plan_causal_episode(json.dumps(TINY), model)
        assert info.value.field == "planner" and f"{model} model" in str(info.value)
        return
    actions, rewards, terminated = core.plan_causal_episode(json.dumps(TINY), model)
    assert actions.shape == (len(rewards), env.action_space.shape[0]) and np.all(np.abs(actions) <= 1.0)
    assert np.array_equal(actions, actions.astype(np.float32).astype(np.float64))
    replayed = [env.step(a)[1] for a in actions.astype(np.float32)]
    assert np.array_equal(replayed, rewards)
    env.reset(seed=4)
    again = core.plan_causal_episode(json.dumps(TINY), model)
    assert np.array_equal(again[0], actions) and np.array_equal(again[1], rewards) and again[2] == terminated
    env.close()


def test_an_unknown_causal_model_names_the_field():
    env = short_env("AUVDepth-v2")
    env.reset(seed=0)
    with pytest.raises(ConfigError) as info:
        env.unwrapped._core.plan_causal_episode("{}", "oracle")
    assert info.value.field == "model" and '"causal" or "nominal"' in str(info.value)


def test_the_causal_oracle_does_not_see_the_future_where_the_bound_does():
    # A payload change at 0.5 s: the hindsight planner's first actions may prepare for it,
    # the causal oracle's cannot differ from its plan on the same case without the event.
    kwargs = {"base_controller": "ct-realistic-tuned", "episode_time": 1.0}
    plans = {}
    for weight in (0.0, 200.0):
        env = gym.make("AUVDepth-v2", **kwargs, events={"payload": {"time_range": [0.5, 0.5],
                                                                     "weight_range": [weight, weight]}})
        env.reset(seed=6)
        causal = env.unwrapped._core.plan_causal_episode(json.dumps(TINY))[0]
        env.reset(seed=6)
        hindsight = env.unwrapped._core.plan_episode(json.dumps({**TINY, "refine_passes": 0}))[0]
        plans[weight] = (causal, hindsight)
        env.close()
    before = 10  # agent steps before the payload acts (0.5 s of 0.05 s steps)
    assert np.array_equal(plans[0.0][0][:before], plans[200.0][0][:before])
    assert not np.array_equal(plans[0.0][1][:before], plans[200.0][1][:before])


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


def test_a_given_start_bounds_the_refined_plan_and_bad_starts_name_the_field():
    env = short_env("AUVDepth-v1")
    env.reset(seed=2)
    core = env.unwrapped._core
    causal, causal_rewards, _ = core.plan_causal_episode(json.dumps(TINY))
    _, rewards, _, (_, _, refined) = core.plan_episode(json.dumps({**TINY, "refine_passes": 0}), causal)
    # No refinement: the plan is the best start, and the causal one is among them.
    assert refined >= sum(causal_rewards.tolist()) and refined == sum(rewards.tolist())
    for bad, why in [(np.zeros((3, 5)), "columns"), (np.full((2, 3), 2.0), "[-1, 1]"),
                     (np.full((2, 3), np.nan), "finite"), (np.zeros((0, 3)), "rows")]:
        with pytest.raises(ConfigError) as info:
            core.plan_episode(json.dumps(TINY), bad)
        assert info.value.field == "start" and why in str(info.value)


def test_planning_needs_a_reset():
    env = short_env("AUVDepth-v1")
    with pytest.raises(ResetNeededError):
        env.unwrapped._core.plan_episode("{}")
    with pytest.raises(ResetNeededError):
        env.unwrapped._core.plan_causal_episode("{}")


def test_the_bound_command_on_a_tiny_budget(tmp_path):
    from training.analysis import bound

    out = tmp_path / "bound.md"
    assert bound.main(["--env", "AUVDepth-v2", "--suite", "depth-val-v3", "--cases", "2", "--check", "1",
                       "--scratch", "--causal", "--mpc", "--planner", json.dumps(TINY), "--out", str(out)]) == 0
    result = json.loads(out.with_suffix(".json").read_text())
    assert result["summary"]["cases"] == 2 and result["summary"]["bound_above_base"] == 0
    for row in result["cases"]:
        assert row["bound"]["objective"] <= row["base"]["objective"] + 1e-9
        variants = [k for k in row if k in ("residual", "scratch", "base:mpc") or k.startswith("classical:")]
        assert row["bound"]["objective"] == min(row[k]["objective"] for k in variants)
        # Never above a classical controller alone; where one was below the planned
        # bound, its base was planned on too.
        assert all(row["bound"]["objective"] <= j + 1e-9 for j in row["classical"].values())
        assert row["classical_below_planned"] == any(k.startswith("classical:") for k in row)
        assert set(row["classical"]) == set(bound.classical_of("AUVDepth-v2")) - {"ct-realistic-tuned"}
        # The MPC bases are causal controllers: the bound refines from their episodes too.
        # The tuned MPC plans over the same base, the untuned one over the paper's own.
        assert row["starts"]["mpc-realistic-tuned"]["variant"] == "residual" and "base:mpc" in row
        assert all(row["bound"]["objective"] <= s["objective"] + 1e-9 for s in row["starts"].values())
    assert all(s["bound_above"] == 0 for s in result["summary"]["starts"].values())
    assert result["summary"]["bound_above_classical"] == 0
    assert result["convergence"]["planner"]["samples"] == 2 * TINY["samples"]
    text = out.read_text()
    assert "hindsight bound" in text and out.with_suffix(".png").stat().st_size > 10_000
    # The causal oracle: replayed and scored like the bound, its headroom against the same
    # base; the residual bound refines from its actions too, so it is never above it.
    for row in result["cases"]:
        assert row["causal_headroom"] == 1.0 - row["causal"]["objective"] / row["base"]["objective"]
        assert row["mpc_headroom"] == 1.0 - row["mpc"]["objective"] / row["base"]["objective"]
        assert row["residual"]["objective"] <= min(row["causal"]["objective"], row["mpc"]["objective"]) + 1e-9
    assert "| causal oracle | 2 |" in text and "H_c" in text and "| MPC (nominal model) | 2 |" in text
    assert result["summary"]["causal_above_base"] == sum(r["causal"]["objective"] > r["base"]["objective"]
                                                         for r in result["cases"])



@pytest.mark.parametrize("env_id", ["AUVDepth-v2", "ROVPositioning-v2"])
def test_an_mpc_bases_episode_replays_on_its_base_alone(env_id):
    from auv_gym.registry import SPECS
    from auv_gym.suite import load_suite
    from training.analysis.bound_starts import config_of, mpc_start

    suite = load_suite({"AUVDepth-v2": "depth-val-v3", "ROVPositioning-v2": "rov-val-v3"}[env_id])
    # 3 s: the fast AUV MPC's horizon and tail (30 steps, 1.5 s) find nothing to change on
    # this case in a shorter episode.
    case = dataclasses.replace(suite.cases[1], config={**suite.cases[1].config, "episode_time": 3.0})
    tuned = [p for p in SPECS[env_id].predictive if p != "mpc"]
    assert {"mpc-realistic-tuned", "mpc-fast-realistic-tuned"} <= set(tuned)
    strongest = {"AUVDepth-v2": "ct-realistic-tuned", "ROVPositioning-v2": "afsmc-realistic-tuned"}[env_id]
    dim = gym.make(env_id).action_space.shape[0]
    for preset in tuned:
        start = mpc_start(case, env_id, preset)
        assert start.actions.shape == (len(start.trace.rewards), dim) and len(start.trace.rewards) > 10
        assert np.array_equal(start.actions, start.actions.astype(np.float32).astype(np.float64))
        # The MPC acts (its residual is not zero); the replay on its base matched bit for
        # bit (mpc_start raises otherwise).
        assert np.abs(start.actions).max() > 0 and start.total == sum(start.trace.rewards.tolist()), preset
        # Each tuned MPC's base is the strongest classical controller; the untuned one's is not.
        assert config_of(case, env_id, start.base_kwargs) == config_of(case, env_id, {"base_controller": strongest})
    assert config_of(case, env_id, {"base_controller": "mpc", "mpc": None}) != config_of(
        case, env_id, {"base_controller": strongest})


def test_the_bound_names_an_unknown_mpc_start():
    from training.analysis import bound

    with pytest.raises(SystemExit, match="not MPC bases of AUVDepth-v2"):
        bound.main(["--env", "AUVDepth-v2", "--starts", "ct", "--cases", "1"])
    assert bound.mpc_starts("AUVDepth-v2", "none") == ()
    assert bound.mpc_starts("AUVDepth-v2", None) == ("mpc", "mpc-fast-realistic-tuned", "mpc-realistic-tuned")


def test_the_timing_command_prints_one_line_per_env(capsys, monkeypatch):
    from training.analysis import bound

    monkeypatch.setattr(bound, "PLANNER", {**bound.PLANNER, **TINY})
    assert bound.main(["--timing"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [ln.split(" ")[0] for ln in lines] == ["AUVDepth-v2", "ROVPositioning-v2"]
    assert all("real-time factor" in ln and "one plan (40 env steps)" in ln for ln in lines)
    assert all("causal oracle with its tail: real-time factor" in ln and "MPC (nominal model) with" in ln
               for ln in lines)
