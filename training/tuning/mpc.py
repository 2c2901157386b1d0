"""Tune the MPC base (``base_controller="mpc"``'s planner) on a validation suite:

    python -m training.tune_mpc --env AUVDepth-v2 --suite depth-val-v3 --cases 12 --write

runs the MPC over the env's strongest classical controller (``training.bound``'s
``STRONGEST``) at every point of a small grid of planner settings (``GRID``: each point
costs an MPC episode per case, seconds each, so a grid rather than a sampler's hundreds
of trials), on ``--cases`` cases stratified over the suite's conditions, and keeps the
one with the lowest mean objective of ``training.tune_classical`` (IAE, plus yaw IAE,
plus the weighted attitude IAE under tracking-v2) under the constraints every tuned
preset met: no more mean TV, terminations or cases past the attitude limit, and no lower
success, than the base controller with the paper's gains on the same cases. It must also
beat the tuned base alone. Only validation suites are accepted.
``--write`` stores ``mpc<suffix>`` (``mpc-realistic-tuned`` on the -v2 envs) in
``rust/auv-core/presets/tuned.json``: the base's controller section and the planner
settings, with provenance; a rebuild makes it a ``base_controller`` name. Where no point
is feasible and better than the base, nothing is written.

``--budget fast`` tunes the training-time MPC instead: the grid ``FAST_GRID`` of cheaper
planners (half the default's samples or fewer), a point feasible
only if it also runs at a real-time factor of at least ``FAST_RTF`` (simulated time over
the wall time of its episodes, each case in one process on one core), stored as
``mpc-fast<suffix>``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym import registry
from auv_gym.suite import Suite, load_suite
from training import atomic
from training.evaluation.policies import ClassicalPolicy
from training.evaluation.rollout import case_metrics, run_case
from training.tuning.classical import PRESETS_FILE

BASE_MPC = {"tail": 10}
"""The planner of ``base_controller="mpc"`` (the core's defaults otherwise): the grid's
first point, so the preset is never a worse pick than it on the suite."""

GRID: list[dict[str, Any]] = [
    BASE_MPC,
    {"tail": 10, "noise": 0.1},
    {"tail": 10, "noise": 0.4},
    {"tail": 20},
    {"tail": 20, "noise": 0.1},
    {"tail": 10, "horizon": 20},
    {"tail": 10, "noise": 0.05},
    {"tail": 10, "noise": 0.1, "knot_spacing": 8},
    {"tail": 10, "noise": 0.05, "knot_spacing": 10},
    {"tail": 10, "noise": 0.05, "knot_spacing": 20},
    {"tail": 10, "noise": 0.025, "knot_spacing": 10},
    {"tail": 10, "horizon": 20, "noise": 0.05, "knot_spacing": 10},
]
"""Planner settings tried (over the core's defaults: horizon 10, 16 samples, noise 0.2,
knots every 4 steps): the tail, the noise, the horizon, and smoother, smaller
perturbations (less TV)."""

FAST_GRID: list[dict[str, Any]] = [
    {"samples": 4, "tail": 10},
    {"samples": 4, "tail": 10, "noise": 0.1},
    {"samples": 4, "tail": 10, "noise": 0.05, "knot_spacing": 10},
    {"samples": 4, "horizon": 20},
    {"samples": 8, "tail": 0},
    {"samples": 8, "tail": 0, "noise": 0.1},
    {"samples": 8, "horizon": 5, "tail": 5},
    {"samples": 8, "horizon": 5, "tail": 5, "noise": 0.05, "knot_spacing": 10},
    {"samples": 8, "tail": 10},
    {"samples": 8, "horizon": 20},
    {"samples": 8, "horizon": 20, "tail": 10},
    {"samples": 8, "tail": 10, "noise": 0.05, "knot_spacing": 20},
    {"samples": 8, "tail": 10, "noise": 0.025, "knot_spacing": 20},
    {"samples": 8, "horizon": 5, "tail": 5, "noise": 0.025, "knot_spacing": 20},
    {"samples": 4, "tail": 10, "noise": 0.025, "knot_spacing": 20},
]
"""The fast budget's planner settings: 4 or 8 samples over a horizon and tail of 10 to
30 agent steps (the default plans 16 over 20); the real-time factor decides."""
FAST_RTF = 20.0
"""The real-time factor the fast budget must reach: a residual base and teacher in training."""
BUDGETS = {"default": ("mpc", GRID, 0.0), "fast": ("mpc-fast", FAST_GRID, FAST_RTF)}
"""Per ``--budget``: the preset's name (before the env's suffix), its grid and the least real-time factor."""

METRICS = ("iae", "iae_yaw", "attitude_cost", "total_variation", "success", "terminated", "attitude_violation",
           "objective")
CONSTRAINTS = ("total_variation", "terminated", "attitude_violation")
"""Means no higher than the paper gains' (and success no lower) for a point to be feasible."""


def case_row(args: tuple[str, dict[str, Any] | None, Suite, int]) -> dict[str, float]:
    """The metrics of one case under ``base`` with the MPC ``mpc`` (None: the base alone)."""
    base, mpc, suite, k = args
    policy = ClassicalPolicy(base, **({"mpc": mpc} if mpc is not None else {}))
    start = time.perf_counter()
    trace = run_case(policy, suite.cases[k], suite.env_id)
    seconds = time.perf_counter() - start
    m = case_metrics(trace)
    return {**{key: float(m[key]) for key in METRICS}, "seconds": seconds,
            "simulated": float(trace.time[-1]) if len(trace.time) else 0.0}


def scores(base: str, mpc: dict[str, Any] | None, suite: Suite, cases: int, workers: int) -> dict[str, Any]:
    """Suite means of ``case_row`` over the first ``cases`` cases; ``tracking`` is the
    tuning objective (``training.tune_classical``'s), ``objective`` the benchmark's J, and
    ``case_objectives`` each case's J (as ``{seed: J}``, so a test can replay one)."""
    jobs = [(base, mpc, suite, k) for k in range(cases)]
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            rows = list(pool.map(case_row, jobs))
    else:
        rows = [case_row(j) for j in jobs]
    out: dict[str, Any] = {key: float(np.mean([r[key] for r in rows])) for key in METRICS}
    out["tracking"] = out["iae"] + out["iae_yaw"] + out.pop("attitude_cost")
    out["case_objectives"] = {str(suite.cases[k].seed): r["objective"] for k, r in enumerate(rows)}
    # Each case ran in one process on one core: the real-time factor of one core.
    out["real_time_factor"] = sum(r["simulated"] for r in rows) / max(sum(r["seconds"] for r in rows), 1e-12)
    return out


def feasible(point: dict[str, float], reference: dict[str, float], min_rtf: float = 0.0) -> bool:
    """No more TV, terminations or attitude violations, and no lower success, than
    ``reference``, at a real-time factor of at least ``min_rtf``."""
    return (all(point[k] <= reference[k] for k in CONSTRAINTS) and point["success"] >= reference["success"]
            and bool(np.isfinite(point["tracking"])) and point["real_time_factor"] >= min_rtf)


def paper_controller(env_id: str, base: str) -> str:
    """The controller a tuned preset ``base`` tuned (with the paper's gains)."""
    from auv_gym import _core

    return json.loads(_core.tuned_presets())[registry.spec(env_id).core][base]["base_controller"]


def tune(env_id: str, suite: Suite, cases: int, workers: int, grid: list[dict[str, Any]],
         min_rtf: float = 0.0) -> tuple[str, dict[str, dict[str, Any]], list[dict[str, Any]]]:
    """The base; the scores of the base alone (``"base"``) and of its paper gains
    (``"paper"``, the constraints); each grid point's settings and scores (feasible at
    a real-time factor of at least ``min_rtf``)."""
    from training.analysis.bound import STRONGEST

    base = STRONGEST[env_id]
    reference = {"base": scores(base, None, suite, cases, workers),
                 "paper": scores(paper_controller(env_id, base), None, suite, cases, workers)}
    points = []
    for mpc in grid:
        s = scores(base, mpc, suite, cases, workers)
        points.append({"mpc": mpc, "scores": s, "feasible": feasible(s, reference["paper"], min_rtf)})
        print(f"  {json.dumps(mpc):40s} tracking {s['tracking']:.4f}  J {s['objective']:.4f}  "
              f"TV {s['total_variation']:.0f}  success {s['success']:.3f}  terminated {s['terminated']:.3f}  "
              f"attitude {s['attitude_violation']:.3f}  RTF {s['real_time_factor']:.1f}  "
              f"feasible {points[-1]['feasible']}", flush=True)
    return base, reference, points


def best_point(points: list[dict[str, Any]], reference: dict[str, float]) -> dict[str, Any] | None:
    """The feasible point of lowest tracking objective, if it beats ``reference`` (the base alone)."""
    ok = [p for p in points if p["feasible"]]
    best = min(ok, key=lambda p: p["scores"]["tracking"]) if ok else None
    return best if best is not None and best["scores"]["tracking"] < reference["tracking"] else None


def grid_of(points: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The planner settings the grid ``points`` tried, in order."""
    return [p["mpc"] for p in points]


def write_preset(env_id: str, base: str, best: dict[str, Any], reference: dict[str, dict[str, float]], suite: Suite,
                 cases: int, points: list[dict[str, Any]], path: Path = PRESETS_FILE, budget: str = "default") -> str:
    """Stores ``mpc<suffix>`` (``mpc-fast<suffix>`` for the fast budget): the base
    preset's controller with the best planner."""
    spec = registry.spec(env_id)
    data = json.loads(path.read_text())
    family = data.setdefault(spec.core, {})
    if base not in family:
        raise SystemExit(f"the base {base!r} is not a tuned preset in {path}")
    prefix, default_grid, min_rtf = BUDGETS[budget]
    name = f"{prefix}{spec.preset_suffix}"
    family[name] = {
        "base_controller": family[base]["base_controller"],
        "controller": family[base]["controller"],
        "mpc": best["mpc"],
        "provenance": {
            "base": base,
            "suite": suite.name,
            "suite_checksum": suite.checksum,
            "cases": cases,
            "env_id": env_id,
            "objective": "mean IAE (+ yaw IAE, + weighted attitude IAE under tracking-v2) over a grid of planner "
                         "settings, subject to mean TV, terminations, success and cases past the attitude limit "
                         "no worse than the paper gains' of the base's controller, and better than the base alone"
                         + (f", at a real-time factor of at least {min_rtf:g} on one core" if min_rtf else ""),
            "budget": budget,
            "grid": grid_of(points),
            "date": datetime.date.today().isoformat(),
            "scores": best["scores"],
            "base_scores": reference["base"],
            "paper_gains": reference["paper"],
            "command": f"python -m training.tune_mpc --env {env_id} --suite {suite.name} --cases {cases} --write"
                       + ("" if budget == "default" else f" --budget {budget}")
                       + ("" if grid_of(points) == default_grid else f" --grid '{json.dumps(grid_of(points))}'"),
        },
    }
    atomic.write_text(path, json.dumps(data, indent=1, sort_keys=True) + "\n")
    return name


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.tune_mpc", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="AUVDepth-v2", help="AUVDepth-v2 or ROVPositioning-v2 (or -v1)")
    p.add_argument("--suite", required=True, help="a validation suite (name with '-val-') or a JSON file")
    p.add_argument("--cases", type=int, default=12, help="N cases, stratified over the suite's conditions")
    p.add_argument("--workers", type=int, default=2, help="cases run at once (processes)")
    p.add_argument("--budget", default="default", choices=sorted(BUDGETS),
                   help=f"default: the evaluation MPC (mpc<suffix>); fast: the training-time one, at a real-time "
                        f"factor of at least {FAST_RTF:g} (mpc-fast<suffix>)")
    p.add_argument("--grid", default=None, help="a JSON list of planner settings instead of the budget's grid (smoke runs)")
    p.add_argument("--write", action="store_true", help=f"store the best planner in {PRESETS_FILE.name}")
    p.add_argument("--presets", type=Path, default=PRESETS_FILE, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    suite = load_suite(args.suite)
    if "-val-" not in suite.name:
        p.error(f"{suite.name!r} is not a validation suite: tune on validation cases only")
    if suite.env_id != args.env:
        p.error(f"suite {suite.name} is for {suite.env_id}, not {args.env}")
    cases = min(args.cases, len(suite.cases))
    from training.analysis.bound import stratified

    _, budget_grid, min_rtf = BUDGETS[args.budget]
    grid = budget_grid if args.grid is None else json.loads(args.grid)
    if not (isinstance(grid, list) and grid and all(isinstance(g, dict) for g in grid)):
        p.error("--grid must be a non-empty JSON list of planner settings (objects)")
    base, reference, points = tune(args.env, stratified(suite, cases), cases, args.workers, grid, min_rtf)
    for name, r in reference.items():
        print(f"{name} ({base if name == 'base' else paper_controller(args.env, base)}) alone: tracking "
              f"{r['tracking']:.4f}  J {r['objective']:.4f}  TV {r['total_variation']:.0f}  "
              f"success {r['success']:.3f}  terminated {r['terminated']:.3f}  attitude {r['attitude_violation']:.3f}")
    best = best_point(points, reference["base"])
    if best is None:
        print("no planner setting met the constraints and beat the base alone: nothing written")
        return 1
    print(f"best: {json.dumps(best['mpc'])} tracking {best['scores']['tracking']:.4f} "
          f"({100 * (best['scores']['tracking'] / reference['base']['tracking'] - 1):+.1f} % on the base alone)")
    if args.write:
        name = write_preset(args.env, base, best, reference, suite, cases, points, args.presets, args.budget)
        print(f"wrote {name} to {args.presets}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
