"""The Ray path of ``training.tune`` (``--ray``): the same Optuna study, its trials
run as Ray Tune trials, ``--jobs`` at a time, on this machine or a cluster.

    python -m training.tune --ray --jobs 2 --env AUVDepth-v1 --algo ppo --residual-mode gains --trials 30
    python -m training.tune --ray --jobs 16 --address auto ...     # a Ray cluster

Ray Tune's ``OptunaSearch`` asks the study (TPE, seeded) for each trial through a
define-by-run function that calls the serial path's search-space functions
(``training.tuning.spaces``: ``agent_space`` and ``env_space``), so both paths search the
same space under the same parameter names. The study lives in the same storage as the
serial path's (``--storage``: a journal file or an RDB URL), so ``--write`` and the
summary work unchanged, and a search resumes up to ``--trials`` from what the
storage holds. A trial rebuilds its hyperparameters from the sampled values with
``optuna.trial.FixedTrial``, trains like a serial trial (seed ``--seed`` + trial
number) and reports the tuning score every quarter of its budget; Tune's
``MedianStoppingRule`` (grace period a third of the budget, after ``--startup``
trials) stops the poor ones, as the serial path's median pruner does, and such a
trial is recorded as pruned in the study. Finished trials' run folders come back
from Tune's storage (``OUT/ray``) to ``OUT/trial-<number>``; a pruned trial leaves
none (the serial path keeps its partial folder).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any

from auv_gym import registry
from training.tuning.study import TRIAL_ATTRS
from training.tuning.spaces import agent_space, env_space


class SearchSpace:
    """The define-by-run space ``OptunaSearch`` calls with an Optuna trial: the serial
    path's space functions (a class, not a closure, because Tune pickles its searcher)."""

    def __init__(self, algo: str, env_id: str, mode: str) -> None:
        self.algo, self.env_id, self.mode = algo, env_id, mode

    def __call__(self, trial: Any) -> dict[str, Any]:
        agent_space(self.algo)(trial)
        env_space(trial, self.env_id, self.mode)
        return {"trial_number": trial.number}  # names the run folder and the seed, as in the serial path


def _searcher_class():
    from ray.tune.search.optuna import OptunaSearch

    class StudySearch(OptunaSearch):
        """``OptunaSearch`` that records a trial the scheduler stopped as pruned (its
        last result is not final). A finished trial's run folder, env keywords and
        scores travel in its run folder's ``tuning.json`` (``training.tuning.study.trial_attrs``
        reads them), not as Optuna user attributes: the searcher would have to reach
        into OptunaSearch's private trial table to set those."""

        def on_trial_complete(self, trial_id: str, result: dict[str, Any] | None = None,
                              error: bool = False) -> None:
            final = bool(result and result.get("final"))
            super().on_trial_complete(trial_id, result if final else None, error)

    return StudySearch


def trial(config: dict[str, Any], settings: dict[str, Any]) -> None:
    """One tuning trial inside a Ray worker: the serial objective's training and score,
    reported to Tune (intermediate scores, then the final one with the run folder)."""
    import optuna
    import torch
    from ray import tune

    from auv_gym.suite import load_suite
    from training.agents.train import train
    from training.evaluation.policies import LearnedPolicy
    from training.evaluation.rollout import suite_means
    from training.tuning.objective import score

    torch.set_num_threads(1)
    s = settings
    number = int(config["trial_number"])
    fixed = optuna.trial.FixedTrial({k: v for k, v in config.items() if k != "trial_number"})
    overrides = agent_space(s["algo"])(fixed)
    env_kwargs = env_space(fixed, s["env"], s["residual_mode"])
    variant = registry.spec(s["env"]).residual(s["residual_mode"])
    kwargs = {"base_controller": s["base"], **variant.kwargs, **env_kwargs}
    suite, base = load_suite(s["suite"]), s["base_scores"]
    report = _ScoreCallback(suite, s["cases"], kwargs, base, max(1, s["timesteps"] // 4 // s["n_envs"]))
    with tempfile.TemporaryDirectory(prefix=f"trial-{number}-") as scratch:
        run = Path(scratch) / f"trial-{number}"
        train(run, env_id=s["env"], base=s["base"], residual_mode=s["residual_mode"], seed=s["seed"] + number,
              timesteps=s["timesteps"], algo=s["algo"], overrides=overrides, eval_suite=s["suite"],
              eval_cases=s["cases"], eval_freq=max(s["timesteps"] // 4, 1), checkpoint_freq=s["timesteps"],
              env_kwargs=env_kwargs, callback=report)
        final = suite_means(LearnedPolicy("trial", run, best=False), suite, s["cases"])
        attrs = {"run_dir": str(Path(s["out"]) / run.name), "env_kwargs": env_kwargs, "scores": final,
                 "base_scores": base}
        (run / TRIAL_ATTRS).write_text(json.dumps(attrs, indent=1))  # comes back with the run folder
        tune.report({"score": score(final, base), "timesteps": report.timesteps(), "final": True,
                     "run_dir": attrs["run_dir"]},
                    checkpoint=tune.Checkpoint.from_directory(str(run)))


def trial_name(t: Any) -> str:
    """Tune trial (and trial folder) names: ``trial-<number>``, the run folder's."""
    return f"trial-{t.config['trial_number']}"


def _ScoreCallback(suite: Any, cases: int | None, env_kwargs: dict[str, Any], base: dict[str, float],
                   every: int):
    """The serial path's pruning callback for Tune: every ``every`` calls, the score of
    the model being trained, reported (Tune's scheduler decides about stopping)."""
    from ray import tune
    from stable_baselines3.common.callbacks import BaseCallback

    from training.evaluation.policies import ModelPolicy
    from training.evaluation.rollout import suite_means
    from training.tuning.objective import score

    class ScoreCallback(BaseCallback):
        def _on_step(self) -> bool:
            if self.n_calls % every == 0:
                value = score(suite_means(ModelPolicy(self.model, env_kwargs), suite, cases), base)
                tune.report({"score": value, "timesteps": int(self.num_timesteps), "final": False})
            return True

        def timesteps(self) -> int:
            return int(self.model.num_timesteps)

    return ScoreCallback()


def run_search(args: argparse.Namespace) -> None:
    """Runs the rest of the study's trials (up to ``args.trials``) on Ray, ``args.jobs``
    at a time (``args``: ``training.tune``'s parsed arguments)."""
    import optuna
    from ray import tune
    from ray.tune.schedulers import MedianStoppingRule

    from auv_gym.suite import load_suite
    from training.distributed.session import ray_session, storage_uri
    from training.evaluation.policies import ClassicalPolicy
    from training.evaluation.rollout import suite_means
    from training.tuning.study import open_storage, open_study, sampler_seed, trial_n_envs

    study = open_study(args)  # creates it where it does not exist yet, with the serial path's name
    done = len([t for t in study.trials if t.state.is_finished()])
    remaining = args.trials - done
    if remaining <= 0:
        return
    base = suite_means(ClassicalPolicy(args.base), load_suite(args.suite), args.cases)
    n_envs = trial_n_envs(args)
    settings = {"env": args.env, "algo": args.algo, "residual_mode": args.residual_mode, "base": args.base,
                "suite": args.suite, "cases": args.cases, "timesteps": args.timesteps, "seed": args.seed,
                "n_envs": n_envs, "base_scores": base, "out": str(Path(args.out).resolve())}
    searcher = _searcher_class()(
        SearchSpace(args.algo, args.env, args.residual_mode), metric="score", mode="min",
        # Seeded like the serial sampler, offset by the trials already done so that a
        # resumed search does not draw its first points again.
        sampler=optuna.samplers.TPESampler(seed=sampler_seed(args, done), n_startup_trials=args.startup),
        study_name=study.study_name, storage=open_storage(str(args.storage)),
    )
    scheduler = MedianStoppingRule(time_attr="timesteps", metric="score", mode="min",
                                   grace_period=max(1, args.timesteps // 3), min_samples_required=max(1, args.startup))
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    name = "search-" + re.sub(r"[^A-Za-z0-9_.-]+", "-", study.study_name) + "-" + stamp
    storage = getattr(args, "ray_storage_path", None) or Path(args.out) / "ray"
    fn = tune.with_resources(tune.with_parameters(trial, settings=settings), {"cpu": 1})
    address = getattr(args, "address", None) or os.environ.get("RAY_ADDRESS")
    with ray_session(address, None if address else max(1, args.jobs)):
        tuner = tune.Tuner(
            fn,
            tune_config=tune.TuneConfig(search_alg=searcher, scheduler=scheduler, num_samples=remaining,
                                        max_concurrent_trials=max(1, args.jobs), reuse_actors=True,
                                        trial_name_creator=trial_name,
                                        trial_dirname_creator=trial_name),
            run_config=tune.RunConfig(name=name, storage_path=storage_uri(storage), verbose=1),
        )
        for result in tuner.fit():
            if result.error is None and result.checkpoint is not None and (result.metrics or {}).get("final"):
                target = Path(result.metrics["run_dir"])
                shutil.rmtree(target, ignore_errors=True)
                result.checkpoint.to_directory(str(target))
