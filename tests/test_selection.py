"""Model selection by the benchmark's score: ``best/`` is the evaluation with the lowest
validation J among those that succeed as often as the base, it reproduces that row
when reloaded, and the rows survive a resume without duplicates."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # CI installs the train extra

from auv_gym.suite import load_suite  # noqa: E402
from training.agents.resume import SELECTION, read_rows  # noqa: E402
from training.agents.selection import selection_key  # noqa: E402

ENV_ID, BASE, SUITE, CASES = "AUVDepth-v1", "ct-aftc-tuned", "depth-val-v2", 2
TINY = {"n_steps": 64, "batch_size": 64, "n_epochs": 1, "n_envs": 2, "learning_rate": 3e-3}


def tiny_run(out, timesteps):
    from training.agents.train import train

    return train(out, env_id=ENV_ID, base=BASE, residual_mode="force", timesteps=timesteps, overrides=TINY,
                 eval_cases=CASES, eval_freq=256, checkpoint_freq=256)


def test_the_key_puts_the_success_first_then_j():
    good, better_j, short = ({"success": 1.0, "objective": 2.0}, {"success": 1.0, "objective": 1.5},
                             {"success": 0.5, "objective": 0.1})
    assert selection_key(better_j, 1.0) < selection_key(good, 1.0) < selection_key(short, 1.0)
    assert selection_key(short, None) < selection_key(better_j, None), "no base: J alone"
    assert selection_key(short, 0.5) < selection_key(better_j, 0.5), "both meet the base's success"


def test_best_is_the_best_row_and_reloads_to_its_score(tmp_path):
    from training.evaluation.policies import ClassicalPolicy, LearnedPolicy
    from training.evaluation.rollout import suite_means

    run = tiny_run(tmp_path / "run", 768)
    suite = load_suite(SUITE)
    record = json.loads((run / "run.json").read_text())
    required = record["selection"]["required_success"]
    assert required == suite_means(ClassicalPolicy(BASE), suite, CASES)["success"]
    rows = read_rows(run / SELECTION)
    assert [r["timesteps"] for r in rows] == [256, 512, 768]
    best = read_rows(run / "best" / SELECTION)[0]
    assert best == min(rows, key=lambda r: selection_key(r, required))
    again = suite_means(LearnedPolicy("best", run, best=True), suite, CASES)
    assert again["objective"] == best["objective"] and again["success"] == best["success"]
    assert len({r["objective"] for r in rows}) > 1, "the model changed between evaluations"


def test_the_rows_survive_a_resume_once_each(tmp_path):
    from training.agents.train import train

    run = tiny_run(tmp_path / "run", 512)
    record = json.loads((run / "run.json").read_text())
    record["timesteps"] = 1024  # as if stopped early
    (run / "run.json").write_text(json.dumps(record))
    train(run, resume=True, eval_cases=CASES, eval_freq=256, checkpoint_freq=256)
    steps = [r["timesteps"] for r in read_rows(run / SELECTION)]
    assert steps == [256, 512, 768, 1024]
    best = read_rows(run / "best" / SELECTION)[0]
    assert best in read_rows(run / SELECTION)
    assert np.isfinite(best["objective"])


@pytest.mark.parametrize("text", ["not json", '{"rows": 3}', '{"rows": [{"objective": 1}]}', "[]"])
def test_a_hand_edited_history_is_refused_naming_the_file(tmp_path, text):
    (tmp_path / SELECTION).write_text(text)
    with pytest.raises(RuntimeError, match="selection.json: not a selection history"):
        read_rows(tmp_path / SELECTION)
