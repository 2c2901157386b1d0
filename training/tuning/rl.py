"""Search an agent's hyperparameters on a validation suite (Optuna, as rl-zoo3 does it):

    python -m training.tune --env AUVDepth-v1 --algo ppo --residual-mode gains --trials 30 \\
        --timesteps 200000 --storage runs/tune/auv-ppo-gains.journal --jobs 2 --write

Each trial trains a residual agent on the strongest classical baseline (``--base``,
default the env's best tuned preset) and scores it on the validation suite with the
benchmark's own metrics, relative to the base controller alone on the same cases:

    score = IAE / IAE_base + 2 max(0, TV / TV_base - 1) + terminations + success deficit

(IAE includes the yaw IAE on the ROV), so a trial wins by tracking better without
more total variation, which is the benchmark's target rather than the agent's reward.
Intermediate scores feed a median pruner; the sampler is TPE. The study lives in
``--storage`` (an Optuna journal file, or an RDB URL), so an interrupted search
resumes where it stopped and ``--jobs`` workers share it. Trial runs are normal run
folders under ``--out``. Only validation suites are accepted. ``--write`` stores the
best trial's values as ``<env>-residual-<mode>`` in ``training/hyperparams/<algo>.yml``
with their provenance (study, suite, score, trials, date).
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from auv_gym import registry
from auv_gym.suite import Suite, load_suite
from training import atomic
from training.agents import hyperparameters
from training.agents.algorithms import ALGOS
from training.evaluation.policies import ClassicalPolicy, LearnedPolicy
from training.evaluation.policies import ModelPolicy
from training.evaluation.rollout import suite_means
from training.tuning.objective import score
from training.tuning.spaces import agent_space, env_space
from training.tuning.study import TRIAL_ATTRS, open_study, sampler_seed, trial_attrs, trial_n_envs

STRONGEST_BASE = {"AUVDepth-v1": "ct-aftc-tuned", "ROVPositioning-v1": "afsmc-tuned"}
"""The strongest classical baseline on each env's v2 test suite (RESULTS.md)."""


def _pruning_callback(trial: Any, suite: Suite, cases: int | None, env_kwargs: dict[str, Any],
                      base: dict[str, float], every: int):
    import optuna
    from stable_baselines3.common.callbacks import BaseCallback

    class Report(BaseCallback):
        def _on_step(self) -> bool:
            if self.n_calls % every:
                return True
            value = score(suite_means(ModelPolicy(self.model, env_kwargs), suite, cases), base)
            trial.report(value, int(self.num_timesteps))
            if trial.should_prune():
                raise optuna.TrialPruned()
            return True

    return Report()


def _worker(args: argparse.Namespace, worker: int) -> None:
    """One process's share of the trials (workers share the study's storage)."""
    import optuna

    from training.agents.train import train

    study = open_study(args, worker)
    suite = load_suite(args.suite)
    base = suite_means(ClassicalPolicy(args.base), suite, args.cases)
    space = agent_space(args.algo)

    def objective(trial: optuna.Trial) -> float:
        overrides = space(trial)
        env_kwargs = env_space(trial, args.env, args.residual_mode)
        run_dir = Path(args.out) / f"trial-{trial.number}"
        kwargs = {"base_controller": args.base, **registry.spec(args.env).residual(args.residual_mode).kwargs,
                  **env_kwargs}
        trial.set_user_attr("run_dir", str(run_dir))
        trial.set_user_attr("env_kwargs", env_kwargs)
        report = _pruning_callback(trial, suite, args.cases, kwargs, base, max(1, args.timesteps // 4 // trial_n_envs(args)))
        train(run_dir, env_id=args.env, base=args.base, residual_mode=args.residual_mode, seed=args.seed + trial.number,
              timesteps=args.timesteps, algo=args.algo, overrides=overrides, eval_suite=args.suite,
              eval_cases=args.cases, eval_freq=max(args.timesteps // 4, 1), checkpoint_freq=args.timesteps,
              env_kwargs=env_kwargs, callback=report)
        final = suite_means(LearnedPolicy("trial", run_dir, best=False), suite, args.cases)
        trial.set_user_attr("scores", final)
        trial.set_user_attr("base_scores", base)
        atomic.write_text(run_dir / TRIAL_ATTRS, json.dumps(trial.user_attrs, indent=1))
        return score(final, base)

    done = lambda: len([t for t in study.trials if t.state.is_finished()])  # noqa: E731
    while done() < args.trials:
        study.optimize(objective, n_trials=1)


def write_best(args: argparse.Namespace, study: Any) -> dict[str, Any]:
    """Store the best trial as ``<env>-residual-<mode>`` in the algorithm's YAML."""
    import optuna
    import yaml

    best = study.best_trial
    values = agent_space(args.algo)(optuna.trial.FixedTrial(best.params))
    if "policy_kwargs" in values:
        kw = values["policy_kwargs"]
        values["policy_kwargs"] = "dict(" + ", ".join(f"{k}={v!r}" for k, v in kw.items()) + ")"
    entry = {
        **values,
        "env_kwargs": trial_attrs(best, args.out)["env_kwargs"],
        "provenance": {
            "study": study.study_name, "suite": args.suite, "base": args.base, "trial": best.number,
            "score": round(best.value, 4), "trials": len(study.trials), "timesteps_per_trial": args.timesteps,
            "seed": args.seed, "sampler_seed": sampler_seed(args), "date": datetime.date.today().isoformat(),
            "command": (f"python -m training.tune --env {args.env} --algo {args.algo} --residual-mode "
                        f"{args.residual_mode} --base {args.base} --trials {len(study.trials)} --timesteps "
                        f"{args.timesteps} --startup {args.startup} --seed {args.seed}"
                        + (" --shared-seed" if args.shared_seed else "")),
        },
    }
    key = f"{args.env}-residual-{args.residual_mode}"
    path = Path(args.hyperparams)
    text = path.read_text()
    begin, end = f"# --- tuned: {key}\n", f"# --- end: {key}\n"
    if begin in text:
        head, rest = text.split(begin, 1)
        text = head + rest.split(end, 1)[1]
    block = yaml.safe_dump({key: entry}, sort_keys=False, default_flow_style=None, width=120)
    atomic.write_text(path, text.rstrip("\n") + "\n\n" + begin + block + end)
    return entry


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.tune", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="AUVDepth-v1", choices=sorted(STRONGEST_BASE))
    p.add_argument("--algo", default="ppo", choices=ALGOS)
    p.add_argument("--residual-mode", default="gains")
    p.add_argument("--base", default=None, help="default: the env's strongest classical baseline")
    p.add_argument("--suite", default=None, help="a validation suite (default: the env's)")
    p.add_argument("--cases", type=int, default=None, help="score on the first N cases only")
    p.add_argument("--trials", type=int, default=20, help="total trials of the study (resumes up to this many)")
    p.add_argument("--timesteps", type=int, default=200_000, help="training steps per trial")
    p.add_argument("--startup", type=int, default=5, help="random trials before TPE, and before pruning")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--shared-seed", action="store_true",
                   help="seed the sampler with --seed alone, as for every study before 2026-12-25 (by default the "
                        "study's name is mixed in, so two studies do not draw the same startup trials)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes sharing the study (--ray: trials at once)")
    p.add_argument("--ray", action="store_true", help="run the trials on Ray Tune (training.distributed.tune)")
    p.add_argument("--address", default=None, help="--ray: a Ray cluster (default: RAY_ADDRESS, else local)")
    p.add_argument("--ray-storage-path", default=None, help="--ray: Tune's storage (default: OUT/ray)")
    p.add_argument("--storage", default=None, help="journal file or RDB URL (default: OUT/study.journal)")
    p.add_argument("--study", default=None, help="study name (default: env/algo/mode/base)")
    p.add_argument("--out", type=Path, default=None, help="trial run folders (default: runs/tune/ENV-ALGO-MODE)")
    p.add_argument("--write", action="store_true", help="store the best trial in --hyperparams")
    p.add_argument("--hyperparams", type=Path, default=None, help="the YAML --write stores into (default: training/hyperparams/ALGO.yml)")
    args = p.parse_args(argv)
    spec = registry.spec(args.env)
    spec.residual(args.residual_mode)
    args.base = args.base or STRONGEST_BASE[args.env]
    args.hyperparams = args.hyperparams or hyperparameters.default_file(args.algo)
    args.suite = args.suite or spec.suites["val"]
    if "-val-" not in args.suite:
        p.error(f"--suite must be a validation suite (a name with -val-), got {args.suite!r}")
    args.out = args.out or Path("runs/tune") / f"{args.env}-{args.algo}-{args.residual_mode}"
    args.storage = args.storage or str(Path(args.out) / "study.journal")
    Path(args.out).mkdir(parents=True, exist_ok=True)
    if args.ray:
        from training.distributed.tune import run_search

        run_search(args)
    elif args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            list(pool.map(_worker, [args] * args.jobs, range(args.jobs)))
    else:
        _worker(args, 0)
    study = open_study(args)
    done = [t for t in study.trials if t.value is not None]
    print(f"{len(study.trials)} trials ({len(done)} complete); best #{study.best_trial.number}: "
          f"score {study.best_value:.4f} {json.dumps(trial_attrs(study.best_trial, args.out).get('scores', {}))}")
    if args.write:
        entry = write_best(args, study)
        print(f"wrote {args.env}-residual-{args.residual_mode} to {args.hyperparams}: {entry}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
