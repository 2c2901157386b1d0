"""Policies that see over time: training with an observation history (``--history``)
and with RecurrentPPO on a realistic env, their evaluation (a recurrent state restarts
with each episode), and a history policy exported and run in Rust against SB3 on the
same episode."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")  # CI installs the train extra
pytest.importorskip("sb3_contrib")

from auv_gym.suite import load_suite  # noqa: E402
from training.agents.algorithms import load_model  # noqa: E402
from training.evaluation.policies import LearnedPolicy  # noqa: E402
from training.evaluation.rollout import case_metrics, run_case  # noqa: E402

ENV_ID, BASE, SUITE = "AUVDepth-v2", "ct-realistic-tuned", "depth-val-v3"
TINY = {"n_steps": 64, "batch_size": 64, "n_epochs": 1, "n_envs": 2}


def tiny_run(out, algo="ppo", **kw):
    from training.agents.train import train

    return train(out, env_id=ENV_ID, base=BASE, residual_mode="force", algo=algo, timesteps=256,
                 eval_cases=1, eval_freq=128, checkpoint_freq=256, **kw)


@pytest.fixture(scope="module")
def history_run(tmp_path_factory):
    return tiny_run(tmp_path_factory.mktemp("history") / "run", history=3, overrides=TINY)


@pytest.fixture(scope="module")
def case():
    return load_suite(SUITE).cases[0]


def test_a_history_run_records_its_history_and_evaluates_the_same_twice(history_run, case):
    record = json.loads((history_run / "run.json").read_text())
    assert record["env_kwargs"]["observation"] == {"history": 3}
    frame = gym.make(ENV_ID, base_controller=BASE).observation_space.shape[0]
    model, _, _ = load_model(history_run, best=False)
    assert model.observation_space.shape == (4 * frame,)
    policy = LearnedPolicy("h3", history_run, best=False)
    first, second = (case_metrics(run_case(policy, case, ENV_ID)) for _ in range(2))
    np.testing.assert_equal(first, second)  # NaN (a settling time never reached) included
    assert np.isfinite(first["objective"])


def test_a_history_policy_runs_in_rust_as_in_python(history_run, case, tmp_path):
    pytest.importorskip("safetensors")
    from training.evaluation.policies import ExportPolicy
    from training.export import export

    # Python steps the env and SB3 chooses (run_case), against the whole episode in Rust:
    # the depth at every step depends on every action before it.
    trace = run_case(LearnedPolicy("h3", history_run, best=False), case, ENV_ID)
    exported = ExportPolicy("h3", export(history_run, tmp_path / "export", best=False, onnx=False))
    episode = exported.rollout(case)
    frame = gym.make(ENV_ID, base_controller=BASE).observation_space.shape[0]
    assert episode["obs"].shape[1] == 4 * frame
    np.testing.assert_allclose(episode["info"]["depth"], trace.value, atol=1e-6)


def test_recurrent_ppo_carries_its_state_and_restarts_it_each_episode(tmp_path, case):
    run = tiny_run(tmp_path / "lstm", algo="recurrentppo",
                   overrides={**TINY, "policy_kwargs": {"net_arch": [16], "lstm_hidden_size": 8}})
    assert json.loads((run / "run.json").read_text())["algo"] == "recurrentppo"
    policy = LearnedPolicy("lstm", run, best=False)
    assert policy.actor.recurrent
    first, second = (case_metrics(run_case(policy, case, ENV_ID)) for _ in range(2))
    np.testing.assert_equal(first, second)  # NaN (a settling time never reached) included
    assert np.isfinite(first["objective"])
    # The state matters: the same observations without it (a fresh state at every
    # step) give other actions once the episode is under way.
    env = case.make_env(ENV_ID, **policy.env_kwargs)
    obs, _ = env.reset(seed=case.seed)
    policy.start()
    differ = 0
    for _ in range(30):
        carried = policy.act(obs)
        fresh = policy.model.predict(policy.normalizer.normalize_obs(obs), deterministic=True)[0]
        differ += not np.array_equal(carried, fresh)
        obs, *_ = env.step(carried)
    assert differ > 0


def test_a_recurrent_policy_is_refused_by_the_export_by_name(tmp_path):
    from training.export import export

    run = tiny_run(tmp_path / "lstm", algo="recurrentppo",
                   overrides={**TINY, "policy_kwargs": {"net_arch": [16], "lstm_hidden_size": 8}})
    with pytest.raises(ValueError, match="recurrentppo"):
        export(run, tmp_path / "export", best=False, onnx=False)
