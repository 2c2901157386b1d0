"""Learned corrections: every algorithm and residual mode trains (tiny budgets), gains
mode keeps its bounds and is the base controller at neutral, runs resume, the
hyperparameter search resumes from its storage, and the ROV trains end to end."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # CI installs the train extra

from auv_gym.registry import SPECS  # noqa: E402
from training.agents.algorithms import ALGOS, load_model  # noqa: E402

BASES = {"AUVDepth-v1": "ct-aftc-tuned", "ROVPositioning-v1": "afsmc-tuned"}
TINY = {"ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
        "sac": {"learning_starts": 128, "batch_size": 64, "gradient_steps": 1},
        "tqc": {"learning_starts": 128, "batch_size": 64, "gradient_steps": 1},
        "recurrentppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 1,
                         "policy_kwargs": {"net_arch": [16], "lstm_hidden_size": 8}}}


def tiny_train(out, env_id, algo, mode, timesteps=512, **kw):
    from training.agents.train import train

    return train(out, env_id=env_id, base=BASES[env_id], residual_mode=mode, algo=algo, timesteps=timesteps,
                 overrides={**TINY[algo], "n_envs": 2}, eval_cases=1, eval_freq=256, checkpoint_freq=256, **kw)


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("env_id,mode", [(e, m) for e in BASES for m in SPECS[e].residual_variants])
def test_every_algorithm_and_mode_trains_and_reloads(tmp_path, env_id, algo, mode):
    run = tiny_train(tmp_path / "run", env_id, algo, mode)
    model, record, stats = load_model(run, best=False)
    assert record["algo"] == algo and record["residual_mode"] == mode and stats is not None
    assert record["completed_timesteps"] >= 512 and model.num_timesteps == record["completed_timesteps"]
    env = gym.make(env_id, **record["env_kwargs"])
    assert env.action_space.shape == (SPECS[env_id].residual(mode).length,)
    assert model.action_space.shape == env.action_space.shape


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_an_interrupted_run_resumes_to_its_target(tmp_path, algo):
    from training.agents.train import train

    run = tiny_train(tmp_path / "run", "AUVDepth-v1", algo, "gains", timesteps=512)
    record = json.loads((run / "run.json").read_text())
    # As if stopped early: the run's target is further than what it completed.
    record["timesteps"] = 1024
    (run / "run.json").write_text(json.dumps(record))
    evaluations = len(np.load(run / "evaluations.npz")["timesteps"])
    train(run, resume=True, eval_cases=1, eval_freq=256, checkpoint_freq=256)
    model, record, _ = load_model(run, best=False)
    assert model.num_timesteps == record["completed_timesteps"] >= 1024 and record["timesteps"] == 1024
    assert len(np.load(run / "evaluations.npz")["timesteps"]) > evaluations, "evaluations keep their history"
    if algo == "sac":
        model.load_replay_buffer(str(run / "replay_buffer.pkl"))
        assert model.replay_buffer.size() >= 1024 // 2, "the replay buffer is saved with the run (2 envs)"


def test_off_policy_warmup_acts_around_the_base(tmp_path):
    from training.agents.algorithms import algo_class, with_base_warmup

    cls = with_base_warmup(algo_class("sac"), noise=0.05, seed=3)
    env = gym.make("AUVDepth-v1", base_controller="ct-aftc-tuned", action_mode="gains")
    model = cls("MlpPolicy", env, learning_starts=1000, seed=0, device="cpu")
    model._last_obs = np.zeros((1, *env.observation_space.shape), np.float32)
    actions = np.concatenate([model._sample_action(1000)[0] for _ in range(200)])
    assert actions.shape == (200, 6) and abs(actions.mean()) < 0.01 and 0.04 < actions.std() < 0.06


@pytest.mark.parametrize("env_id", sorted(BASES))
def test_gains_mode_bounds_and_neutral_reproduces_the_base_bit_for_bit(env_id):
    base = BASES[env_id]
    kwargs = SPECS[env_id].residual("gains").kwargs
    plain = gym.make(env_id, base_controller=base)
    gains = gym.make(env_id, base_controller=base, **kwargs)
    plain.reset(seed=5)
    gains.reset(seed=5)
    key = "depth" if env_id.startswith("AUV") else "pose"
    for _ in range(60):
        *_, info_p = plain.step(np.zeros(plain.action_space.shape, np.float32))
        *_, info_g = gains.step(np.zeros(gains.action_space.shape, np.float32))
        np.testing.assert_array_equal(info_p[key], info_g[key])
        np.testing.assert_array_equal(info_p[SPECS[env_id].tv_key], info_g[SPECS[env_id].tv_key])
    # Past +-1 the action is clipped, so the gains stay within x[1/range, range].
    extreme = gym.make(env_id, base_controller=base, **kwargs)
    clipped = gym.make(env_id, base_controller=base, **kwargs)
    extreme.reset(seed=5)
    clipped.reset(seed=5)
    n = extreme.action_space.shape[0]
    for sign in (1.0, -1.0):
        *_, info_e = extreme.step(np.full(n, 50.0 * sign, np.float32))
        *_, info_c = clipped.step(np.full(n, sign, np.float32))
        np.testing.assert_array_equal(info_e[key], info_c[key])


def test_tune_runs_on_a_tiny_budget_and_resumes_from_its_storage(tmp_path):
    import optuna

    from training.agents import hyperparameters
    from training.tuning import rl

    yml = tmp_path / "ppo.yml"
    yml.write_text(hyperparameters.default_file("ppo").read_text())
    argv = ["--env", "AUVDepth-v1", "--algo", "ppo", "--residual-mode", "gains", "--timesteps", "512",
            "--cases", "1", "--startup", "1", "--out", str(tmp_path / "study"), "--hyperparams", str(yml)]
    assert rl.main([*argv, "--trials", "2"]) == 0
    storage = optuna.storages.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(tmp_path / "study" / "study.journal")))
    name = "AUVDepth-v1/ppo/gains/ct-aftc-tuned"
    assert len(optuna.load_study(study_name=name, storage=storage).trials) == 2
    assert rl.main([*argv, "--trials", "3", "--write"]) == 0
    study = optuna.load_study(study_name=name, storage=storage)
    assert len(study.trials) == 3, "the second call resumed the study and added one trial"
    best = study.best_trial
    assert best.user_attrs["base_scores"]["tracking"] > 0 and np.isfinite(best.value)
    params = hyperparameters.load("AUVDepth-v1", True, yml, mode="gains")
    assert params["provenance"]["trial"] == best.number and params["provenance"]["suite"] == "depth-val-v2"
    assert params["learning_rate"] == best.params["learning_rate"]
    assert "residual" in params["env_kwargs"] and "reward" in params["env_kwargs"]
    assert hyperparameters.load("AUVDepth-v1", True, yml, mode="force").get("provenance") is None


def test_tune_refuses_a_test_suite():
    from training.tuning import rl

    with pytest.raises(SystemExit):
        rl.main(["--env", "AUVDepth-v1", "--suite", "depth-test-v2", "--trials", "1"])


def test_rov_trains_end_to_end_and_compares(tmp_path):
    from training.evaluation.compare import main as compare

    run = tiny_train(tmp_path / "rov", "ROVPositioning-v1", "ppo", "gains")
    cases = tmp_path / "cases.json"
    from auv_gym.suite import load_suite

    suite = load_suite("rov-val-v2")
    cases.write_text(json.dumps({"name": "rov-two", "version": 1, "env_id": suite.env_id,
                                 "cases": [suite.raw["cases"][0], suite.raw["cases"][1]]}))
    out = tmp_path / "cmp"
    assert compare(["--cases", str(cases), "--out", str(out),
                    "--policy", "afsmc-tuned", "--policy", f"learned={run}"]) == 0
    results = json.loads((out / "results.json").read_text())
    assert {"afsmc-tuned", "learned"} <= set(results["policies"])
    report = (out / "report.md").read_text()
    assert "learned" in report and "P(IAE below best)" in report
    agg = results["policies"]["learned"]["aggregates"]
    low, high = agg["p_iae_below_best"][1:]
    assert 0.0 <= low <= agg["p_iae_below_best"][0] <= high <= 1.0 and len(agg["iae_change_per_seed"]) == 1
    claim = next(c for c in results["claim"] if c["policy"] == "learned")
    assert claim["meets_target"] == (agg["iae_change_per_seed"][0] <= -0.2 and claim["tv_not_higher"])


def test_params_overrides_parse_yaml_values():
    from training.agents.hyperparameters import parse_overrides

    assert parse_overrides(["learning_rate=1e-4", "gamma=0.98", "policy_kwargs=dict(net_arch=[32])"]) == {
        "learning_rate": 1e-4, "gamma": 0.98, "policy_kwargs": {"net_arch": [32]}}
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_overrides(["learning_rate"])


def test_headroom_on_a_tiny_budget(tmp_path):
    from training.analysis import headroom

    out = tmp_path / "h.json"
    assert headroom.main(["--suite", "depth-val-v2", "--cases", "2", "--trials", "3", "--schedule-trials", "3",
                          "--out", str(out)]) == 0
    summary = json.loads(out.read_text())
    # The base's own gains are the first trial of each search: never worse than the base.
    assert summary["mean_hindsight"] <= summary["mean_base"]
    assert summary["two_phase_schedule"]["score"] <= 1.0
    assert 0.0 < summary["early_share"] < 1.0 and 0.0 < summary["early_tv_share"] < 1.0


def test_a_time_budget_stops_training_early(tmp_path):
    run = tiny_train(tmp_path / "run", "AUVDepth-v1", "ppo", "gains", timesteps=10**7, time_budget_s=2.0)
    record = json.loads((run / "run.json").read_text())
    assert record["time_budget_s"] == 2.0 and 0 < record["completed_timesteps"] < 10**7
    assert record["wall_time_s"] < 60


@pytest.mark.parametrize("path", sorted((__import__("pathlib").Path(__file__).parents[1] / "training" / "sweeps").glob("*.yaml")),
                         ids=lambda p: p.name)
def test_shipped_sweep_files_load_and_name_registered_modes(path):
    from training.distributed.sweep import load_sweep

    sweep = load_sweep(path)  # validates keys, algorithms and residual modes
    assert sweep["variants"] and sweep["seeds"]
    assert all(v["env_id"] in SPECS for v in sweep["variants"])


def test_variants_table_and_frontier_plot_on_tiny_inputs(tmp_path):
    from training.analysis import frontier, variants
    from training.tuning import classical

    run = tiny_train(tmp_path / "run", "AUVDepth-v1", "ppo", "gains")
    table = tmp_path / "variants.md"
    assert variants.main([str(run), "--out", str(table)]) == 0
    rows = json.loads(table.with_suffix(".json").read_text())
    assert len(rows) == 1 and rows[0]["algo"] == "ppo" and rows[0]["suite"] == "depth-val-v2"
    assert np.isfinite(rows[0]["iae_change"]) and "| ppo | gains |" in table.read_text()
    journal = tmp_path / "front.journal"
    classical.main(["--env", "AUVDepth-v1", "--controller", "ct", "--suite", "depth-val-v2", "--trials", "3",
                    "--cases", "2", "--tv-budget", "1.5", "--storage", str(journal)])
    png = tmp_path / "front.png"
    assert frontier.main(["--suite", "depth-val-v2", "--base", "ct-aftc-tuned", "--frontier", str(journal),
                          "--variants", str(table.with_suffix(".json")), "--points", "x=-0.01,0.02",
                          "--out", str(png)]) == 0
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("suite", ["depth-val-v2", "rov-val-v2"])
def test_conditions_table_on_one_case(tmp_path, suite):
    from training.analysis import conditions

    out = tmp_path / "conditions.md"
    controller = "ct-aftc-dzc-tuned" if suite.startswith("depth") else "afsmc-tuned"
    assert conditions.main(["--suite", suite, "--controllers", controller, "--cases", "1", "--out", str(out),
                            "--sensing-channels"]) == 0
    rows = json.loads(out.with_suffix(".json").read_text())
    names = [r["condition"] for r in rows]
    assert names[0] == "nominal" and "all" in names and "sensing" in names and "payload" in names
    assert ("thruster fault" in names) == suite.startswith("rov")
    assert "current" in names and ("waves" in names) == suite.startswith("depth")
    assert rows[0]["j_change"] == 0.0  # nominal against itself
    assert all(np.isfinite(r["objective"]) for r in rows)
    assert any(r["objective"] != rows[0]["objective"] for r in rows[1:])  # the conditions act
    assert f"| {controller} | all |" in out.read_text()
    from auv_gym import default_config

    env_id = "AUVDepth-v1" if suite.startswith("depth") else "ROVPositioning-v1"
    channels = len(default_config(env_id)["sensing"]["noise_std"])
    assert sum(name.startswith("sensing, channel") for name in names) == channels


def test_conditions_table_takes_conditions_of_its_own(tmp_path, capsys):
    from training.analysis import conditions

    out = tmp_path / "probe.md"
    strong = '{"sea": {"current": {"enabled": true, "initial_range": [[0.6, 0.6], [0, 0], [0, 0]]}}}'
    assert conditions.main(["--suite", "rov-val-v2", "--controllers", "smc", "--cases", "1", "--only-given",
                            "--condition", f"strong current={strong}", "--out", str(out)]) == 0
    rows = json.loads(out.with_suffix(".json").read_text())
    assert [r["condition"] for r in rows] == ["nominal", "strong current"]
    assert rows[1]["objective"] > rows[0]["objective"]  # a 0.6 m/s current from the start costs J
    with pytest.raises(SystemExit):
        conditions.main(["--suite", "rov-val-v2", "--controllers", "smc", "--condition", "no json={"])
    assert "not JSON" in capsys.readouterr().err


def test_severity_curves_on_one_case(tmp_path):
    from training.analysis import severity

    out = tmp_path / "sev"
    assert severity.main(["--suite", "rov-val-v2", "--controllers", "afsmc", "--cases", "1", "--strengths", "0.5,2",
                          "--conditions", "current,thruster fault", "--out", str(out)]) == 0
    rows = json.loads(out.with_suffix(".json").read_text())
    assert [(r["condition"], r["strength"]) for r in rows] == [
        ("nominal", 0.0), ("thruster fault", 0.5), ("thruster fault", 2.0), ("current", 0.5), ("current", 2.0)]
    current = {r["strength"]: r["objective"] for r in rows if r["condition"] == "current"}
    assert current[2.0] > current[0.5]  # a stronger current costs more
    assert out.with_suffix(".png").stat().st_size > 10_000 and "| current | afsmc |" in out.with_suffix(".md").read_text()
    # The scaling: 2 x the default current's ranges, and a thruster loss doubled up to a dead one.
    kw = severity.condition_at("ROVPositioning-v1", "current", 2.0)["sea"]["current"]
    assert kw["enabled"] and kw["final_range"] == [[-0.6, 0.6], [-0.6, 0.6], [0.0, 0.0]]
    fault = severity.condition_at("ROVPositioning-v1", "thruster fault", 2.0)["events"]["thruster_fault"]
    assert fault["effectiveness_range"] == [0.0, 0.0] and fault["stuck_range"] == [-30.0, 30.0]
    with pytest.raises(SystemExit):
        severity.main(["--suite", "rov-val-v2", "--controllers", "afsmc", "--conditions", "tides", "--out", str(out)])
    # Scored under tracking-v2 the AUV's J carries its pitch: higher than tracking-v1's on the same episodes.
    args = ["--suite", "depth-val-v2", "--controllers", "ct-aftc-tuned", "--cases", "1", "--strengths", "1",
            "--conditions", "waves"]
    assert severity.main(args + ["--out", str(tmp_path / "v1")]) == 0
    assert severity.main(args + ["--reward-kind", "tracking-v2", "--out", str(tmp_path / "v2")]) == 0
    v1, v2 = (json.loads((tmp_path / f"{k}.json").read_text()) for k in ("v1", "v2"))
    assert all(b["objective"] > a["objective"] and b["iae"] == a["iae"] for a, b in zip(v1, v2))
    assert "scored under tracking-v2" in (tmp_path / "v2.md").read_text()


def test_each_study_draws_its_own_startup_trials_unless_seeded_alike():
    import argparse

    import optuna

    from training.tuning.study import sampler_seed

    def args(env, shared=False):
        return argparse.Namespace(study=None, env=env, algo="ppo", residual_mode="gains", base="b", seed=0,
                                  shared_seed=shared)

    def first_trial(seed):
        study = optuna.create_study(sampler=optuna.samplers.TPESampler(seed=seed, n_startup_trials=5))
        return study.ask().suggest_float("learning_rate", 1e-5, 1e-3, log=True)

    auv, rov = sampler_seed(args("AUVDepth-v1")), sampler_seed(args("ROVPositioning-v1"))
    assert auv != rov and first_trial(auv) != first_trial(rov)
    assert sampler_seed(args("AUVDepth-v1")) == auv, "the same study, the same stream"
    assert sampler_seed(args("AUVDepth-v1", True)) == sampler_seed(args("ROVPositioning-v1", True)) == 0
    assert sampler_seed(args("AUVDepth-v1"), 1000) == (auv + 1000) % 2**32
