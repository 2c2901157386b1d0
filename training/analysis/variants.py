"""The table of every learned variant tried, on the validation suite:

    python -m training.variants runs/tune/*/trial-* runs/algos/* --out runs/variants.md

For every run folder: its algorithm, residual mode, base, budget, wall time and
reward weights, and its validation scores relative to its base controller alone on
the same cases (mean IAE change, mean TV change, and ``training.tune``'s score).
Each run's validation suite is the one it was trained with (``run.json``); test
suites are refused. Each run's validation-selected model (``best/``: the lowest
validation J among the evaluations that succeed as often as the base,
:mod:`training.agents.selection`) is scored, the one the test comparison reads; runs
without ``best/`` score their final model, as ``--final`` does for every run (the
v3 table of RESULTS.md, from before the selection by J).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from auv_gym.suite import load_suite
from training.agents.algorithms import run_algo
from training.agents.resume import read_run
from training.atomic import emit_report
from training.evaluation.policies import ClassicalPolicy, LearnedPolicy
from training.evaluation.rollout import suite_means
from training.tuning.objective import score


def row(run_dir: Path, best: bool, cache: dict[tuple[str, str], dict[str, float]]) -> dict[str, Any]:
    run = read_run(run_dir)
    suite_name = run["eval_suite"]
    if "-val-" not in suite_name:
        raise SystemExit(f"{run_dir}: trained against {suite_name!r}, not a validation suite")
    suite = load_suite(suite_name)
    key = (suite_name, run["base"])
    if key not in cache:
        cache[key] = suite_means(ClassicalPolicy(run["base"]), suite, None)
    base = cache[key]
    mine = suite_means(LearnedPolicy(run_dir.name, run_dir, best=best), suite, None)
    tracking = run["env_kwargs"].get("reward", {}).get("tracking", {})
    return {
        "run": str(run_dir), "env": run["env_id"], "algo": run_algo(run), "mode": run["residual_mode"],
        "base": run["base"], "timesteps": run.get("completed_timesteps", run["timesteps"]),
        "wall_s": run.get("wall_time_s"), "tv_weight": tracking.get("tv_weight"),
        "effort_weight": tracking.get("effort_weight"), "suite": suite_name,
        "iae_change": mine["tracking"] / base["tracking"] - 1.0,
        "tv_change": mine["total_variation"] / base["total_variation"] - 1.0,
        "success": mine["success"], "score": score(mine, base),
    }


def markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["| run | env | algo | mode | base | steps | wall [s] | tv_weight | effort_weight "
             "| Δ IAE vs base | Δ TV vs base | success | score |", "|" + "---|" * 13]
    for r in sorted(rows, key=lambda r: (r["env"], r["score"])):
        def w(v):
            return "default" if v is None else f"{v:.2g}"

        wall = "" if r["wall_s"] is None else f"{r['wall_s']:.0f}"
        lines.append(
            f"| `{Path(r['run']).parent.name}/{Path(r['run']).name}` | {r['env']} | {r['algo']} | {r['mode']} "
            f"| {r['base']} | {r['timesteps']:,} | {wall} | {w(r['tv_weight'])} | {w(r['effort_weight'])} "
            f"| {100 * r['iae_change']:+.1f} % | {100 * r['tv_change']:+.1f} % | {100 * r['success']:.0f} % "
            f"| {r['score']:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.variants", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="+", type=Path, help="run folders (those without a model are skipped)")
    p.add_argument("--final", action="store_true",
                   help="score the final model instead of the validation-selected one (best/), as the table did before the selection by J")
    p.add_argument("--out", type=Path, default=None, help="markdown table (a .json beside it holds the rows)")
    args = p.parse_args(argv)
    cache: dict[tuple[str, str], dict[str, float]] = {}
    rows = [row(r, not args.final, cache) for r in args.runs if (r / "model.zip").exists() and (r / "run.json").exists()]
    emit_report(args.out, markdown(rows), rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
