"""How much a learned correction could gain, bounded from two sides, on a suite:

    python -m training.headroom --suite depth-val-v2 --base ct-aftc-tuned --trials 60

1. **Hindsight gains** (an oracle of gain scheduling): for every case on its own, the
   base controller's gains tuned on that very case (Optuna TPE, ``--trials`` per case,
   the same search space as ``training.tune_classical``), subject to no more total
   variation than the base on that case. A gains-mode agent that picked constant gains
   per case from what it observes could at best match this.
2. **A two-phase gain schedule** (``--schedule-trials``): gains-mode factors
   ``a_far`` while the tracking error exceeds a threshold and ``a_near`` below it, the
   13 (AUV) or 17 (ROV) numbers searched with Optuna TPE on the whole suite for the
   tuning score of ``training.tune`` (IAE relative to the base, TV above the base's
   penalized), within factors of ``gain_range ^ +-0.3``. A scripted scheduler: what
   the simplest error-driven schedule gains.
3. **Where the IAE and the TV accrue**: the shares of the base's IAE and TV in the
   first ``--early`` seconds (the approach from the initial offset, where the
   actuators saturate) and after it (disturbance and dead-zone ripple).

Prints a table and writes ``--out`` (JSON) when given. Uses validation suites for
tuning decisions; run it on a test suite only to report.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from auv_gym.suite import load_suite
from training.evaluation.policies import ClassicalPolicy, Policy
from training.evaluation.rollout import case_metrics, run_case, suite_means
from training.tuning.objective import score
from training.tuning.spaces import SPACES


def _base_name(controller: str) -> str:
    return controller.removesuffix("-tuned")


def hindsight_case(case, env_id: str, base: str, trials: int, seed: int) -> dict[str, float]:
    """The best per-case gains' IAE (+ yaw IAE) and TV, and the base's, on one case."""
    import optuna

    reference = case_metrics(run_case(ClassicalPolicy(base), case, env_id))
    space = SPACES[_base_name(base)](_base_name(base))

    def objective(trial: optuna.Trial) -> float:
        m = case_metrics(run_case(ClassicalPolicy(base, controller=space(trial)), case, env_id))
        trial.set_user_attr("m", {k: m[k] for k in ("iae", "iae_yaw", "total_variation", "terminated")})
        feasible = m["total_variation"] <= reference["total_variation"] and m["terminated"] <= reference["terminated"]
        value = m["iae"] + m["iae_yaw"]
        return value if feasible and np.isfinite(value) else 1e9

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    # The base's own gains first: the result is never worse than the base.
    study.enqueue_trial({}, skip_if_exists=False)
    study.optimize(objective, n_trials=trials)
    best = min(study.best_value, reference["iae"] + reference["iae_yaw"])
    return {"base": reference["iae"] + reference["iae_yaw"], "hindsight": float(best),
            "base_tv": reference["total_variation"]}


def accrual(case, env_id: str, base: str, early: float) -> dict[str, float]:
    trace = run_case(ClassicalPolicy(base), case, env_id)
    e = np.abs(trace.error) * trace.dt
    first = trace.time <= early
    return {"early": float(e[first].sum()), "late": float(e[~first].sum()),
            "early_tv": float(trace.command_tv[first].sum()), "late_tv": float(trace.command_tv[~first].sum())}


class TwoPhaseSchedule(Policy):
    """Gains-mode factors ``far`` while the tracking error exceeds ``threshold`` [m],
    ``near`` below it (the error read from the observation: the AUV's first component
    is e_z / 2 m, the ROV's first three the body-frame position error over 1 m)."""

    def __init__(self, env_id: str, base: str, far: np.ndarray, near: np.ndarray, threshold: float) -> None:
        from auv_gym import registry

        super().__init__("two-phase schedule", {"base_controller": base, **registry.spec(env_id).residual("gains").kwargs})
        self.auv = env_id.startswith("AUV")
        self.far, self.near, self.threshold = far.astype(np.float32), near.astype(np.float32), threshold

    def act(self, obs: np.ndarray) -> np.ndarray:
        error = abs(float(obs[0])) * 2.0 if self.auv else float(np.linalg.norm(obs[:3]))
        return self.far if error > self.threshold else self.near


def schedule_search(suite, base: str, trials: int, seed: int, span: float = 0.3) -> dict:
    """The best two-phase schedule on ``suite`` (module docstring, item 2)."""
    import optuna

    from auv_gym import registry

    dim = registry.spec(suite.env_id).residual("gains").length
    reference = suite_means(ClassicalPolicy(base), suite, None)

    def objective(trial: optuna.Trial) -> float:
        far = np.array([trial.suggest_float(f"far{i}", -span, span) for i in range(dim)])
        near = np.array([trial.suggest_float(f"near{i}", -span, span) for i in range(dim)])
        threshold = trial.suggest_float("threshold", 0.01, 1.0, log=True)
        m = suite_means(TwoPhaseSchedule(suite.env_id, base, far, near, threshold), suite, None)
        trial.set_user_attr("m", m)
        return score(m, reference)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    study.enqueue_trial({**{f"far{i}": 0.0 for i in range(dim)}, **{f"near{i}": 0.0 for i in range(dim)},
                         "threshold": 0.1})
    study.optimize(objective, n_trials=trials)
    m = study.best_trial.user_attrs["m"]
    return {"score": study.best_value, "params": study.best_params,
            "iae_change": m["tracking"] / reference["tracking"] - 1.0,
            "tv_change": m["total_variation"] / reference["total_variation"] - 1.0}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.headroom", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--suite", default="depth-val-v2")
    p.add_argument("--base", default="ct-aftc-tuned")
    p.add_argument("--trials", type=int, default=60, help="Optuna trials per case")
    p.add_argument("--cases", type=int, default=None, help="only the first N cases")
    p.add_argument("--early", type=float, default=2.0, help="seconds of the initial approach")
    p.add_argument("--schedule-trials", type=int, default=0, help="trials of the two-phase schedule search (0: skip)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    suite = load_suite(args.suite)
    cases = suite.cases[: args.cases]
    rows = []
    for case in cases:
        row = {"case": case.id, **hindsight_case(case, suite.env_id, args.base, args.trials, args.seed),
               **accrual(case, suite.env_id, args.base, args.early)}
        rows.append(row)
        print(f"{case.id}: base {row['base']:.3f}  hindsight gains {row['hindsight']:.3f}  "
              f"first {args.early:g} s {row['early']:.3f}", flush=True)
    base = np.array([r["base"] for r in rows])
    hind = np.array([r["hindsight"] for r in rows])
    early = np.array([r["early"] for r in rows])
    summary = {
        "suite": suite.name, "base": args.base, "trials_per_case": args.trials, "cases": len(rows),
        "mean_base": float(base.mean()), "mean_hindsight": float(hind.mean()),
        "hindsight_change": float(hind.mean() / base.mean() - 1.0),
        "early_share": float(early.sum() / sum(r["early"] + r["late"] for r in rows)),
        "early_tv_share": float(sum(r["early_tv"] for r in rows) / sum(r["early_tv"] + r["late_tv"] for r in rows)),
        "rows": rows,
    }
    if args.schedule_trials:
        subset = replace(suite, cases=tuple(cases))
        summary["two_phase_schedule"] = schedule_search(subset, args.base, args.schedule_trials, args.seed)
    print(json.dumps({k: v for k, v in summary.items() if k != "rows"}, indent=2))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
