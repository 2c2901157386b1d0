"""Tiny-budget smoke runs of the training scripts, model reload reproducibility and
the benchmark suites. SB3 is required (CI installs the train extra)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # CI installs it; skip only where the train extra is absent

from auv_gym.errors import ConfigTypeError, UnknownConfigKeyError  # noqa: E402
from auv_gym.registry import SPECS  # noqa: E402
from auv_gym.suite import Suite, cases_checksum, load_suite, parse_suite, validate_cases  # noqa: E402

SHIPPED_CHECKSUMS = {
    # Changing a shipped suite changes every reported number: make a new version instead.
    "depth-test-v1": "6f01c59726b8c1c407903c825a5f265723c23e8c08de3fca39120316085b6f71",
    "depth-val-v1": "0e7779dfaca1",
    "rov-test-v1": "0770f1b06d87",
}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    from training.agents.train import train

    out = tmp_path_factory.mktemp("run") / "residual-s0"
    train(out, base="ct-aftc-dzc", seed=0, timesteps=1024, eval_cases=2, eval_freq=512, checkpoint_freq=1024)
    return out


def test_train_writes_a_complete_run_folder(tiny_run):
    names = {p.name for p in tiny_run.iterdir()}
    assert {"run.json", "model.zip", "vecnormalize.pkl", "best", "checkpoints", "evaluations.npz", "tb"} <= names
    assert (tiny_run / "best" / "best_model.zip").exists() and (tiny_run / "best" / "vecnormalize.pkl").exists()
    run = json.loads((tiny_run / "run.json").read_text())
    assert run["base"] == "ct-aftc-dzc" and run["seed"] == 0 and run["train_env_seed"] == 0
    assert run["env_kwargs"]["base_controller"] == "ct-aftc-dzc"
    assert "stable_baselines3" in run["versions"] and run["hyperparams"]["n_envs"] == 8


def test_resume_continues_the_timestep_count(tiny_run, tmp_path):
    import shutil

    from stable_baselines3 import PPO

    from training.agents.train import train

    copy = tmp_path / "resumed"
    shutil.copytree(tiny_run, copy)
    first = PPO.load(str(tiny_run / "model.zip"), device="cpu").num_timesteps
    train(copy, timesteps=1024, resume=True, eval_cases=2, eval_freq=512)
    # --timesteps on a resume asks for that many more steps than the run had made.
    assert PPO.load(str(copy / "model.zip"), device="cpu").num_timesteps >= first + 1024
    assert json.loads((copy / "run.json").read_text())["timesteps"] == first + 1024


def test_same_seed_same_model(tmp_path):
    import torch
    from stable_baselines3 import PPO

    from training.agents.train import train

    params = []
    for name in ("a", "b"):
        train(tmp_path / name, seed=3, timesteps=512, eval_cases=1, eval_freq=10_000)
        model = PPO.load(str(tmp_path / name / "model.zip"), device="cpu")
        params.append(torch.cat([p.flatten() for p in model.policy.parameters()]))
    assert torch.equal(params[0], params[1])


def test_reloaded_model_reproduces_its_evaluation_exactly(tiny_run):
    from training.evaluation.policies import LearnedPolicy
    from training.evaluation.rollout import case_metrics, run_case

    suite = load_suite("depth-val-v1")
    first = [case_metrics(run_case(LearnedPolicy("p", tiny_run), c, suite.env_id)) for c in suite.cases[:2]]
    again = [case_metrics(run_case(LearnedPolicy("p", tiny_run), c, suite.env_id)) for c in suite.cases[:2]]
    np.testing.assert_equal(first, again)  # NaN-aware: v0 envs have no benchmark objective
    # ... and the EvalCallback's numbers for the best model (float32 rewards in SB3's monitor).
    evals = np.load(tiny_run / "evaluations.npz")
    best = evals["results"].mean(axis=1).argmax()
    assert np.allclose(sorted(m["return"] for m in first), sorted(evals["results"][best]), rtol=1e-5)


def test_compare_writes_the_report(tiny_run, tmp_path):
    from training.evaluation import compare

    assert compare.main(["--out", str(tmp_path), "--limit", "3", "--policy", "ct", "--policy", "ct-aftc-dzc",
                         "--policy", f"PPO residual={tiny_run}"]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "## The claim" in report and "PPO residual" in report and "ct-aftc-dzc" in report
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["cases"] == 3 and results["best_classical"] in ("ct", "ct-aftc-dzc")
    assert set(results["policies"]["PPO residual"]["metrics"]) >= {"iae", "total_variation", "success", "return"}
    rows = (tmp_path / "per_case.csv").read_text().splitlines()
    assert len(rows) == 1 + 3 * 3
    for png in ("metrics.png", "responses.png", "learning_curves.png"):
        assert (tmp_path / png).stat().st_size > 10_000


def test_compare_with_only_learned_policies_reports_without_a_claim(tiny_run, tmp_path):
    from training.evaluation import compare

    # A run against itself, as after an export: nothing classical to pair against.
    assert compare.main(["--out", str(tmp_path), "--limit", "2", "--policy", f"a={tiny_run}",
                         "--policy", f"b={tiny_run}"]) == 0
    report = (tmp_path / "report.md").read_text()
    assert "No classical controller is in this comparison" in report and "## The claim" not in report
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["best_classical"] is None and results["claim"] == []
    a, b = (results["policies"][k]["metrics"]["iae"]["mean"] for k in ("a", "b"))
    assert a == b and np.isfinite(a)


def test_common_random_numbers_every_policy_meets_the_same_case():
    from training.evaluation.policies import ClassicalPolicy
    from training.evaluation.rollout import run_case

    case = load_suite("depth-test-v1").cases[1]
    a = run_case(ClassicalPolicy("ct"), case, "AUVDepth-v0")
    b = run_case(ClassicalPolicy("ct-aftc-dzc"), case, "AUVDepth-v0")
    assert np.array_equal(a.reference, b.reference)
    assert not np.array_equal(a.value, b.value)


@pytest.mark.parametrize("name", sorted(SHIPPED_CHECKSUMS))
def test_shipped_suites_are_stable(name):
    suite = load_suite(name)
    assert suite.checksum.startswith(SHIPPED_CHECKSUMS[name])
    validate_cases(suite)


def test_checksum_ignores_formatting_but_not_content():
    cases = [{"id": "a", "seed": 1, "config": {"initial": {"pitch": 0.1}}}]
    assert cases_checksum(cases) == cases_checksum(json.loads(json.dumps(cases, indent=4)))
    cases[0]["config"]["initial"]["pitch"] = 0.2
    assert cases_checksum(cases) != cases_checksum([{"id": "a", "seed": 1, "config": {"initial": {"pitch": 0.1}}}])


def test_case_file_with_bad_keys_names_them(tmp_path):
    bad = {"name": "x", "env_id": "AUVDepth-v0", "cases": [{"id": "c0", "sed": 3}]}
    with pytest.raises(UnknownConfigKeyError) as err:
        parse_suite(bad)
    assert err.value.field == "cases[0].sed"
    path = tmp_path / "cases.json"
    path.write_text(json.dumps({"name": "x", "env_id": "AUVDepth-v0",
                                "cases": [{"id": "c0", "seed": 1, "config": {"plant": {"mas": 3}}}]}))
    with pytest.raises(UnknownConfigKeyError) as err:
        validate_cases(load_suite(path))
    assert "c0" in str(err.value) and err.value.field == "c0.config.plant.mas"
    with pytest.raises(ConfigTypeError):
        parse_suite({"name": "x", "env_id": "AUVDepth-v0", "cases": [{"id": "c0", "seed": "one"}]})


def test_compare_accepts_a_user_case_file(tmp_path):
    from training.evaluation import compare

    suite = load_suite("depth-test-v1")
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"name": "mine", "env_id": "AUVDepth-v0", "cases": suite.raw["cases"][:2]}))
    assert compare.main(["--cases", str(path), "--out", str(tmp_path / "out"), "--policy", "ct"]) == 0
    assert json.loads((tmp_path / "out" / "results.json").read_text())["cases"] == 2


def test_pipeline_smoke_v0(tmp_path):
    from training.pipeline import main

    argv = ["--study", "v0", "--budget", "smoke", "--seeds", "1", "--jobs", "1", "--limit", "2", "--out", str(tmp_path)]
    assert main(argv) == 0
    report = (tmp_path / "compare" / "report.md").read_text()
    assert "PPO residual (ct-aftc-dzc)" in report and "PPO scratch" in report
    rov = (tmp_path / "compare_rov" / "report.md").read_text()
    assert "ROVPositioning-v0" in rov and "afsmc" in rov


def test_pipeline_smoke_fair_and_its_continuation(tmp_path):
    from training.pipeline import FAIR, main

    argv = ["--budget", "smoke", "--seeds", "1", "--jobs", "1", "--limit", "2", "--out", str(tmp_path)]
    assert main(argv) == 0
    for folder, variant in (("compare_fair", FAIR[0]), ("compare_fair_rov", FAIR[1])):
        results = json.loads((tmp_path / folder / "results.json").read_text())
        assert variant.label in results["policies"] and results["best_classical"].endswith("-tuned")
        assert "aggregates" in results["policies"][variant.label]
    for env_id in ("AUVDepth-v2", "ROVPositioning-v2"):  # the v3 part: one case per condition at --limit 1..2
        v3 = json.loads((tmp_path / "conditions_v3" / f"{env_id}.json").read_text())
        assert v3["env_id"] == env_id and all(r["cases"] == 1 for rows in v3["conditions"].values() for r in rows)
        b = json.loads((tmp_path / "bound_v3" / f"{env_id}.json").read_text())
        assert b["summary"]["cases"] == 1 and b["summary"]["bound_above_base"] == 0
        assert b["causal"] == ["causal", "mpc"] and {"causal", "mpc"} <= set(b["summary"])
        # The bound refines from every MPC base's episode, so it is above none of them.
        assert set(b["summary"]["starts"]) == set(SPECS[env_id].predictive)
        assert all(s["bound_above"] == 0 for s in b["summary"]["starts"].values())
        assert v3["against_bound"]["bound"]["cases"] == 1  # the one test case both hold
    # A second call finds the finished runs and does not train them again.
    model = tmp_path / f"{FAIR[0].name}-s0" / "model.zip"
    stamp = model.stat().st_mtime_ns
    assert main(argv) == 0
    assert model.stat().st_mtime_ns == stamp


def test_hyperparams_resolve_the_residual_overrides():
    from training.agents import hyperparameters

    scratch = hyperparameters.load("AUVDepth-v0", residual=False)
    residual = hyperparameters.load("AUVDepth-v0", residual=True)
    assert "log_std_init" not in scratch["policy_kwargs"] and residual["policy_kwargs"]["log_std_init"] == -2.0
    assert "n_envs" not in hyperparameters.algo_kwargs(residual)
    with pytest.raises(KeyError):
        hyperparameters.load("CartPole-v1", residual=False)


def test_suite_type_is_immutable_record():
    suite = load_suite("depth-val-v1")
    assert isinstance(suite, Suite) and len(suite.cases) == 16


def test_tune_classical_writes_a_realistic_preset_and_keeps_the_paper_gains_when_nothing_beats_them(tmp_path):
    from training.tuning import classical

    presets = tmp_path / "tuned.json"
    argv = ["--env", "AUVDepth-v2", "--controller", "pid", "--suite", "depth-val-v3", "--cases", "1",
            "--seed", "0", "--presets", str(presets), "--write"]
    # No trial at all: nothing beat the paper gains, so the preset is them.
    assert classical.main([*argv, "--trials", "0"]) == 0
    entry = json.loads(presets.read_text())["Depth"]["pid-realistic-tuned"]
    assert entry["controller"] == {} and entry["provenance"]["beat_paper_gains"] is False
    assert classical.main([*argv, "--trials", "2"]) == 0
    entry = json.loads(presets.read_text())["Depth"]["pid-realistic-tuned"]
    assert entry["base_controller"] == "pid" and entry["provenance"]["suite"] == "depth-val-v3"
    beat = entry["provenance"]["beat_paper_gains"]
    assert (entry["controller"] == {}) == (not beat)
    if beat:
        assert entry["provenance"]["scores"]["objective"] < entry["provenance"]["paper_gains"]["objective"]
    else:
        assert entry["provenance"]["scores"] == entry["provenance"]["paper_gains"]
