"""The MPC as a base (``base_controller="mpc"`` or an ``mpc`` section) through
``gymnasium.make`` and ``make_vec``, on every env that has one."""

from __future__ import annotations

import json
import pickle

import gymnasium as gym
import numpy as np
import pytest

import auv_gym  # noqa: F401  (registers the envs)
from auv_gym.errors import ConfigError, StateError, UnknownConfigKeyError
from auv_gym.registry import ENV_IDS, SPECS

WITH_MPC = [i for i in ENV_IDS if SPECS[i].predictive]
SMALL = {"horizon": 6, "samples": 8, "tail": 6}
"""A planner cheap enough for a test, over the default base of ``"mpc"``."""


def make(env_id: str, **kwargs) -> gym.Env:
    return gym.make(env_id, base_controller="mpc", episode_time=1.0, mpc=SMALL, **kwargs)


def episode(env: gym.Env, seed: int, action: float = 0.0) -> tuple[list[float], np.ndarray]:
    obs, _ = env.reset(seed=seed)
    rewards, seen = [], [obs]
    a = np.full(env.action_space.shape, action, np.float32)
    while True:
        obs, r, term, trunc, _ = env.step(a)
        rewards.append(r)
        seen.append(obs)
        if term or trunc:
            return rewards, np.array(seen)


def test_the_envs_with_an_mpc_are_the_depth_and_rov_ones():
    assert WITH_MPC and all(SPECS[i].core in ("Depth", "Rov") for i in WITH_MPC)
    assert "AUVPitch-v0" not in WITH_MPC
    with pytest.raises(UnknownConfigKeyError) as err:
        gym.make("AUVPitch-v0", mpc={})
    assert "mpc" in err.value.field


@pytest.mark.parametrize("env_id", WITH_MPC)
def test_an_mpc_base_plans_reproducibly_and_differs_from_its_base(env_id):
    env = make(env_id)
    config = env.unwrapped.config
    assert config["mpc"]["horizon"] == 6 and config["mpc"]["tail"] == 6
    rewards, obs = episode(env, 3)
    assert np.all(np.isfinite(obs)) and np.isfinite(rewards).all()
    again, obs_again = episode(make(env_id), 3)
    assert again == rewards and np.array_equal(obs, obs_again)
    # Over no base (the action is the force) the MPC alone commands: it acts, and the
    # episode is not the one of zero forces.
    scratch = gym.make(env_id, episode_time=1.0, mpc=SMALL)
    scratch.reset(seed=3)
    applied = []
    for _ in range(5):
        scratch.step(np.zeros(scratch.action_space.shape, np.float32))
        applied.append(json.loads(scratch.unwrapped._core.get_state())["episode"]["prev_action"])
    assert np.any(np.array(applied) != 0.0)
    assert episode(scratch, 3)[0] != episode(gym.make(env_id, episode_time=1.0), 3)[0]


@pytest.mark.parametrize("env_id", WITH_MPC)
def test_an_mpc_env_passes_the_gymnasium_checker(env_id):
    from gymnasium.utils.env_checker import check_env

    check_env(make(env_id).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("env_id", WITH_MPC)
def test_a_pickled_mpc_env_continues_bit_for_bit(env_id):
    env = make(env_id)
    env.reset(seed=1)
    a = np.full(env.action_space.shape, 0.2, np.float32)
    for _ in range(3):
        env.step(a)
    copy = pickle.loads(pickle.dumps(env))
    for _ in range(5):
        mine, theirs = env.step(a), copy.step(a)
        assert np.array_equal(mine[0], theirs[0]) and mine[1] == theirs[1]


@pytest.mark.parametrize("env_id", WITH_MPC)
def test_a_hand_edited_planner_state_is_named(env_id):
    env = make(env_id)
    env.reset(seed=1)
    env.step(np.zeros(env.action_space.shape, np.float32))
    core = env.unwrapped._core
    state = json.loads(core.get_state())
    state["episode"]["mpc"]["plan"][1] = 7.0
    with pytest.raises(StateError) as err:
        core.set_state(json.dumps(state))
    assert err.value.field == "state.episode.mpc.plan[1]"


@pytest.mark.parametrize("env_id", WITH_MPC)
def test_the_vector_env_with_an_mpc_matches_single_envs(env_id):
    kwargs = {"base_controller": "mpc", "episode_time": 0.5, "mpc": SMALL}
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    obs, _ = venv.reset(seed=[4, 9])
    singles = [gym.make(env_id, **kwargs) for _ in range(2)]
    single_obs = [e.reset(seed=s)[0] for e, s in zip(singles, (4, 9))]
    np.testing.assert_array_equal(obs, np.stack(single_obs))
    actions = np.full((2, *venv.single_action_space.shape), -0.1, np.float32)
    for _ in range(4):
        obs, rewards, *_ = venv.step(actions)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(actions[i])
            np.testing.assert_array_equal(obs[i], o)
            assert rewards[i] == r


@pytest.mark.parametrize("env_id", WITH_MPC)
def test_bad_mpc_settings_and_planning_on_an_mpc_env_are_config_errors(env_id):
    with pytest.raises(ConfigError) as err:
        gym.make(env_id, base_controller="mpc", mpc={"samples": 0})
    assert err.value.field == "mpc.samples"
    with pytest.raises(UnknownConfigKeyError) as err:
        gym.make(env_id, base_controller="mpc", mpc={"horizn": 3})
    assert "horizn" in err.value.field
    env = make(env_id)
    env.reset(seed=0)
    with pytest.raises(ConfigError) as err:
        env.unwrapped._core.plan_episode(json.dumps(SMALL))
    assert err.value.field == "planner"


def test_base_controller_policy_takes_the_mpc():
    from auv_gym.baselines import BaseControllerPolicy

    policy = BaseControllerPolicy("mpc", env_id="AUVDepth-v2")
    env = policy.make_env(episode_time=0.2, mpc=SMALL)
    obs, _ = env.reset(seed=0)
    assert env.unwrapped.config["mpc"]["samples"] == SMALL["samples"]
    action, _ = policy.predict(obs)
    assert env.step(action)[0].shape == env.observation_space.shape


TINY_GRID = [{"horizon": 3, "samples": 2, "tail": 2}]


def test_tune_mpc_on_a_tiny_grid_writes_a_preset_only_where_it_beats_the_base(tmp_path):
    from training.tuning import mpc

    presets = tmp_path / "tuned.json"
    presets.write_text(auv_gym._core.tuned_presets())
    argv = ["--env", "AUVDepth-v2", "--suite", "depth-val-v3", "--cases", "1", "--workers", "1",
            "--grid", json.dumps(TINY_GRID), "--presets", str(presets), "--write"]
    rc = mpc.main(argv)
    depth = json.loads(presets.read_text())["Depth"]
    if rc == 0:
        entry, base = depth["mpc-realistic-tuned"], depth["ct-realistic-tuned"]
        assert entry["mpc"] == TINY_GRID[0] and entry["controller"] == base["controller"]
        assert entry["provenance"]["scores"]["tracking"] < entry["provenance"]["base_scores"]["tracking"]
        assert len(entry["provenance"]["scores"]["case_objectives"]) == 1
        assert f"--grid '{json.dumps(TINY_GRID)}'" in entry["provenance"]["command"]
    else:
        assert rc == 1 and depth.get("mpc-realistic-tuned") == json.loads(auv_gym._core.tuned_presets())[
            "Depth"].get("mpc-realistic-tuned")
    with pytest.raises(SystemExit):
        mpc.main(["--env", "AUVDepth-v2", "--suite", "depth-test-v3", "--cases", "1"])
    with pytest.raises(SystemExit):
        mpc.main([*argv[:8], "--grid", "[]"])


def test_the_fast_budget_writes_its_own_preset_and_needs_its_real_time_factor(tmp_path):
    from training.tuning import mpc

    presets = tmp_path / "tuned.json"
    presets.write_text(auv_gym._core.tuned_presets())
    argv = ["--env", "AUVDepth-v2", "--suite", "depth-val-v3", "--cases", "1", "--workers", "1", "--budget", "fast",
            "--grid", json.dumps(TINY_GRID), "--presets", str(presets), "--write"]
    rc = mpc.main(argv)
    depth = json.loads(presets.read_text())["Depth"]
    before = json.loads(auv_gym._core.tuned_presets())["Depth"]
    assert depth.get("mpc-realistic-tuned") == before.get("mpc-realistic-tuned"), "the default budget's is kept"
    if rc == 0:
        entry = depth["mpc-fast-realistic-tuned"]
        assert entry["mpc"] == TINY_GRID[0] and entry["provenance"]["budget"] == "fast"
        assert entry["provenance"]["scores"]["real_time_factor"] >= mpc.FAST_RTF
        assert "--budget fast" in entry["provenance"]["command"]
    else:
        assert rc == 1 and depth.get("mpc-fast-realistic-tuned") == before.get("mpc-fast-realistic-tuned")
    point = {"total_variation": 1.0, "terminated": 0.0, "attitude_violation": 0.0, "success": 1.0, "tracking": 1.0,
             "real_time_factor": 19.0}
    assert mpc.feasible(point, point) and not mpc.feasible(point, point, mpc.FAST_RTF)
    assert mpc.feasible({**point, "real_time_factor": 20.0}, point, mpc.FAST_RTF)


@pytest.mark.parametrize("env_id", [i for i in WITH_MPC if SPECS[i].realistic])
def test_a_tuned_mpc_preset_replays_its_validation_case_bit_for_bit(env_id):
    from auv_gym.suite import load_suite
    from training.evaluation.policies import ClassicalPolicy
    from training.evaluation.rollout import case_metrics, run_case

    spec = SPECS[env_id]
    tuned = [n for n in spec.predictive if n != "mpc"]
    presets = json.loads(auv_gym._core.tuned_presets())[spec.core]
    if not tuned:
        assert not any(n.startswith("mpc") for n in presets), "an MPC preset the registry does not list"
        pytest.skip(f"{env_id} has no tuned MPC preset (training.tune_mpc found none that met the constraints)")
    suite = load_suite(spec.suites["val"])
    for name in tuned:
        entry = presets[name]
        assert entry["provenance"]["suite_checksum"] == suite.checksum
        env = gym.make(env_id, base_controller=name)
        assert env.unwrapped.config["mpc"]["horizon"] == entry["mpc"].get("horizon", 10)
        seed, objective = next(iter(entry["provenance"]["scores"]["case_objectives"].items()))
        case = next(c for c in suite.cases if str(c.seed) == seed)
        m = case_metrics(run_case(ClassicalPolicy(name), case, env_id))
        assert m["objective"] == objective


def test_the_mpc_base_report_reads_each_controller_against_the_bound(tmp_path):
    from auv_gym.suite import load_suite
    from training.analysis import mpc_base
    from training.analysis.bound import stratified

    suite = stratified(load_suite("depth-test-v3"), 2)
    bound = tmp_path / "bound.json"
    bound.write_text(json.dumps({"suite": suite.name, "checksum": load_suite("depth-test-v3").checksum,
                                 "cases": [{"seed": c.seed, "bound": {"objective": 0.1},
                                            **({"causal": {"objective": 0.2}} if k else {})}
                                           for k, c in enumerate(suite.cases)]}))
    out = tmp_path / "mpc.md"
    assert mpc_base.main(["--env", "AUVDepth-v2", "--mpc", "mpc", "--planner", json.dumps(TINY_GRID[0]),
                          "--cases", "2", "--workers", "1", "--bound", str(bound), "--out", str(out)]) == 0
    text = out.read_text()
    assert "| ct-realistic-tuned |" in text and "| mpc |" in text
    assert "Against the hindsight bound on the 2 cases" in text and "Against the causal oracle on the 1 cases" in text
    assert text.count("- mpc: ") == 2
    rows = json.loads(out.with_suffix(".json").read_text())["rows"]
    assert [r["seed"] for r in rows["mpc"]] == [c.seed for c in suite.cases]
    assert all(np.isfinite(r["objective"]) and r["simulated"] > 0 for r in rows["mpc"])


def test_the_mpc_base_report_rereads_its_rows_against_a_later_bound(tmp_path):
    from training.analysis import mpc_base

    out, again = tmp_path / "mpc.md", tmp_path / "again.md"
    argv = ["--env", "AUVDepth-v2", "--mpc", "mpc", "--planner", json.dumps(TINY_GRID[0]), "--cases", "2"]
    assert mpc_base.main([*argv, "--workers", "1", "--out", str(out)]) == 0
    rows = out.with_suffix(".json")
    assert mpc_base.main([*argv, "--rows", str(rows), "--out", str(again)]) == 0
    assert again.read_text() == out.read_text()
    for wrong in (["--cases", "3"], ["--base", "ct-realistic"]):
        with pytest.raises(SystemExit, match="rows.ct-realistic-tuned|base is"):
            mpc_base.main([*argv, *wrong, "--rows", str(rows)])
    with pytest.raises(SystemExit, match="env_id is"):
        mpc_base.main(["--env", "ROVPositioning-v2", "--cases", "2", "--rows", str(rows)])


def test_a_written_mpc_preset_keeps_the_base_and_a_command_that_reproduces_it(tmp_path):
    from auv_gym.suite import load_suite
    from training.tuning import mpc

    presets = tmp_path / "tuned.json"
    presets.write_text(auv_gym._core.tuned_presets())
    suite = load_suite("depth-val-v3")
    scores = {"tracking": 1.0, "objective": 2.0}
    reference = {"base": {"tracking": 2.0}, "paper": {"tracking": 3.0}}
    for grid, flag in ((TINY_GRID, f" --grid '{json.dumps(TINY_GRID)}'"), (mpc.GRID, "")):
        points = [{"mpc": g, "scores": scores, "feasible": True} for g in grid]
        name = mpc.write_preset("AUVDepth-v2", "ct-realistic-tuned", points[0], reference, suite, 12, points, presets)
        depth = json.loads(presets.read_text())["Depth"]
        entry = depth[name]
        assert name == "mpc-realistic-tuned" and entry["mpc"] == grid[0]
        assert entry["controller"] == depth["ct-realistic-tuned"]["controller"]
        assert entry["provenance"]["grid"] == grid and entry["provenance"]["suite_checksum"] == suite.checksum
        assert entry["provenance"]["command"].endswith("--cases 12 --write" + flag)
