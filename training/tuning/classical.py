"""Tune a classical controller's gains on a validation suite (Optuna, TPE):

    python -m training.tune_classical --env AUVDepth-v1 --controller ct --suite depth-val-v2 \\
        --trials 200 --seed 0 --storage runs/tune_classical/ct.journal --write

minimizes the mean IAE over the suite's cases (position plus yaw IAE for the ROV; a
suite scored on tracking-v2 adds the weighted attitude IAE, and its success asks the
attitude limit) subject to a mean total variation no higher, and terminations and success no worse,
than the same controller's with the paper's gains, under the env's own actuator limits. Only validation suites are
accepted (a name with ``-val-``): test suites are for final numbers. The search
resumes from ``--storage`` (an Optuna journal file). ``--write`` stores the best
feasible gains as the preset ``<controller>-tuned`` in
``rust/auv-core/presets/tuned.json`` with its provenance (suite, objective, trials,
seed, date); the core reads that file, so a rebuild makes the preset a
``base_controller`` name.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym import registry
from auv_gym.suite import Suite, load_suite
from training import atomic
from training.evaluation.policies import ClassicalPolicy
from training.evaluation.rollout import case_metrics, run_case
from training.tuning.spaces import space_of

PRESETS_FILE = Path(__file__).resolve().parents[2] / "rust" / "auv-core" / "presets" / "tuned.json"
"""The presets file the core compiles in (the repository's, beside ``training/``)."""


def suite_scores(suite: Suite, controller: str, overrides: dict[str, Any], cases: int | None = None,
                 report: Callable[[int, float], None] | None = None) -> dict[str, float]:
    """Mean objective (the objective's tracking part: IAE, plus yaw IAE where the env has
    one, plus the weighted attitude IAE under tracking-v2), IAE, TV and success of
    ``controller`` with ``controller=overrides`` over the first ``cases`` cases."""
    policy = ClassicalPolicy(controller, controller=overrides) if overrides else ClassicalPolicy(controller)
    rows = []
    for k, case in enumerate(suite.cases[:cases]):
        rows.append(case_metrics(run_case(policy, case, suite.env_id)))
        if report is not None:
            report(k, float(np.mean([r["iae"] + r["iae_yaw"] + r["attitude_cost"] for r in rows])))
    metrics = ("iae", "iae_yaw", "total_variation", "success", "terminated", "attitude_cost", "attitude_violation")
    mean = {m: float(np.mean([r[m] for r in rows])) for m in metrics}
    mean["objective"] = mean["iae"] + mean["iae_yaw"] + mean.pop("attitude_cost")
    return mean


def tune(suite: Suite, controller: str, trials: int, seed: int, storage: Path | None, cases: int | None = None,
         tv_budget: float = 1.0):
    """The Optuna study (resumed from ``storage``) and the reference scores of the paper
    gains; feasible trials keep the mean TV within ``tv_budget`` x the paper gains'."""
    import optuna

    env = registry.spec(suite.env_id)
    if controller not in env.controllers and controller != env.oracle:
        raise SystemExit(f"{controller!r} is not a controller of {suite.env_id}")
    reference = suite_scores(suite, controller, {}, cases)
    space = space_of(controller, suite.env_id)

    def objective(trial: optuna.Trial) -> float:
        overrides = space(trial)

        def report(k: int, value: float) -> None:
            trial.report(value, k)
            if trial.should_prune():
                raise optuna.TrialPruned()

        scores = suite_scores(suite, controller, overrides, cases, report)
        trial.set_user_attr("scores", scores)
        trial.set_user_attr("overrides", overrides)
        # Feasible: no more TV, no more terminations and no lower success than the paper
        # gains (a terminated episode would otherwise look good: its IAE stops early), and
        # under tracking-v2 no more cases past the attitude limit. (No case past it at all
        # is out of reach where the pooled v3 suites' actuation and all conditions defeat
        # every gain tried: 8 of 48 cases at best for ct-aftc-dzc.)
        excess = {
            "tv_excess": scores["total_variation"] - tv_budget * reference["total_variation"],
            "terminated_excess": scores["terminated"] - reference["terminated"],
            "success_deficit": reference["success"] - scores["success"],
            "attitude_excess": scores["attitude_violation"] - reference["attitude_violation"],
        }
        for key, value in excess.items():
            trial.set_user_attr(key, value)
            trial.set_constraint(key, value)
        return scores["objective"] if np.isfinite(scores["objective"]) else 1e9

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    backend = None
    if storage is not None:
        storage.parent.mkdir(parents=True, exist_ok=True)
        from training.tuning.study import open_storage

        backend = open_storage(storage)
    study = optuna.create_study(
        study_name=f"{suite.name}/{controller}" + (f"/tv{tv_budget:g}" if tv_budget != 1.0 else ""),
        storage=backend,
        load_if_exists=True,
        direction="minimize",
        sampler=optuna.samplers.TPESampler(seed=seed, n_startup_trials=20),
        pruner=optuna.pruners.MedianPruner(n_startup_trials=20, n_warmup_steps=max(1, len(suite.cases[:cases]) // 2)),
    )
    done = len([t for t in study.trials if t.state.is_finished()])
    if trials > done:
        study.optimize(objective, n_trials=trials - done)
    return study, reference


def best_feasible(study: Any) -> Any | None:
    import optuna

    keys = ("tv_excess", "terminated_excess", "success_deficit", "attitude_excess")
    feasible = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE
                and all(t.user_attrs.get(k, 1.0) <= 0.0 for k in keys)]
    return min(feasible, key=lambda t: t.value) if feasible else None


def write_preset(env_id: str, controller: str, trial: Any | None, reference: dict[str, float], suite: Suite,
                 trials: int, seed: int, path: Path = PRESETS_FILE) -> dict[str, Any]:
    """Stores the preset (``<controller>`` and the env's ``preset_suffix``) in the presets
    file, keyed by env family, with provenance; ``trial`` None stores the paper gains
    (no feasible trial beat them)."""
    data = json.loads(path.read_text()) if path.exists() else {}
    entry = {
        "base_controller": controller,
        "controller": trial.user_attrs["overrides"] if trial is not None else {},
        "provenance": {
            "suite": suite.name,
            "suite_checksum": suite.checksum,
            "env_id": env_id,
            "objective": "mean IAE (+ yaw IAE, + weighted attitude IAE under tracking-v2) subject to mean TV, "
                         "terminations, success and cases past the attitude limit no worse than the paper gains'",
            "trials": trials,
            "seed": seed,
            "date": datetime.date.today().isoformat(),
            "scores": trial.user_attrs["scores"] if trial is not None else reference,
            "beat_paper_gains": trial is not None,
            "paper_gains": reference,
            "command": f"python -m training.tune_classical --env {env_id} --controller {controller} "
                       f"--suite {suite.name} --trials {trials} --seed {seed} --write",
        },
    }
    spec = registry.spec(env_id)
    data.setdefault(spec.core, {})[f"{controller}{spec.preset_suffix}"] = entry
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(path, json.dumps(data, indent=1, sort_keys=True) + "\n")
    return entry


def write_oracle_preset(env_id: str, source: str, path: Path = PRESETS_FILE) -> dict[str, Any]:
    """``oracle-tuned``: the oracle with the gains of the tuned preset ``source`` (e.g.
    ``ct-tuned``), so it shows what perfect model knowledge adds to that baseline."""
    env = registry.spec(env_id)
    data = json.loads(path.read_text())
    family = data.get(env.core, {})
    if source not in family:
        raise SystemExit(f"no tuned preset {source!r} in {path}; known: {sorted(family)}")
    gains = {k: v for k, v in family[source]["controller"].items() if k in ("kp", "kv")}
    family["oracle-tuned"] = {
        "base_controller": env.oracle,
        "controller": gains,
        "provenance": {"gains_of": source, "env_id": env_id, "date": datetime.date.today().isoformat(),
                       "command": f"python -m training.tune_classical --env {env_id} --oracle-from {source}"},
    }
    atomic.write_text(path, json.dumps(data, indent=1, sort_keys=True) + "\n")
    return family["oracle-tuned"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.tune_classical", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="AUVDepth-v1", help="env id (its suite's env id must match)")
    p.add_argument("--controller", help="classical controller to tune, e.g. ct or afsmc")
    p.add_argument("--suite", help="a validation suite (name with '-val-') or a JSON file")
    p.add_argument("--oracle-from", default=None, metavar="PRESET",
                   help="instead of tuning: store oracle-tuned with the gains of this tuned preset (e.g. ct-tuned)")
    p.add_argument("--trials", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cases", type=int, default=None, help="use only the first N cases (smoke runs)")
    p.add_argument("--storage", type=Path, default=None, help="Optuna journal file: the search resumes from it")
    p.add_argument("--tv-budget", type=float, default=1.0,
                   help="feasible: mean TV <= this x the paper gains' (a point of the IAE-TV frontier; 1 for presets)")
    p.add_argument("--write", action="store_true", help=f"store the best gains in {PRESETS_FILE.name}")
    p.add_argument("--presets", type=Path, default=PRESETS_FILE, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.oracle_from:
        entry = write_oracle_preset(args.env, args.oracle_from, args.presets)
        print(f"wrote oracle-tuned ({json.dumps(entry['controller'])}) to {args.presets}")
        return 0
    if not (args.controller and args.suite):
        p.error("--controller and --suite are required (or --oracle-from)")
    suite = load_suite(args.suite)
    if "-val-" not in suite.name:
        p.error(f"{suite.name!r} is not a validation suite: tune on validation cases only")
    if suite.env_id != args.env:
        p.error(f"suite {suite.name} is for {suite.env_id}, not {args.env}")
    if args.write and args.tv_budget != 1.0:
        p.error("--write stores presets tuned at the paper gains' TV: drop --tv-budget")
    study, reference = tune(suite, args.controller, args.trials, args.seed, args.storage, args.cases, args.tv_budget)
    best = best_feasible(study)
    print(f"paper gains: objective {reference['objective']:.4f}, TV {reference['total_variation']:.0f}")
    if best is None:
        print("no trial met the constraints (TV, terminations, success, attitude)")
    else:
        s = best.user_attrs["scores"]
        print(f"best feasible (trial {best.number} of {len(study.trials)}): objective {s['objective']:.4f} "
              f"({100 * (s['objective'] / reference['objective'] - 1):+.1f} %), TV {s['total_variation']:.0f}")
        print(json.dumps(best.user_attrs["overrides"]))
        if s["objective"] >= reference["objective"]:
            print("it does not beat the paper gains")
            best = None
    if best is None and not args.write:
        return 1
    if best is None:
        print("the preset keeps the paper gains")
    if args.write:
        write_preset(args.env, args.controller, best, reference, suite, args.trials, args.seed, args.presets)
        print(f"wrote {args.controller}{registry.spec(args.env).preset_suffix} to {args.presets}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
