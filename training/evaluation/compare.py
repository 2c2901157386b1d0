"""Compare policies on a benchmark suite and write a report.

    python -m training.compare --out runs/compare \
        --policy ct --policy ct-aftc --policy ct-dzc --policy ct-aftc-dzc \
        --policy "PPO residual=runs/residual-s0,runs/residual-s1,runs/residual-s2" \
        --policy "PPO scratch=runs/scratch-s0"

Every policy meets exactly the same cases (``--suite`` shipped, or ``--cases FILE``).
Writes ``report.md``, ``results.json``, ``per_case.csv`` and PNG plots into ``--out``.
A PPO policy with several run folders is evaluated seed by seed; its per-case
metric is the mean over seeds, and each seed is also reported on its own.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym import registry
from auv_gym.suite import Suite, load_suite, validate_cases
from training.evaluate import ClassicalPolicy, LearnedPolicy, Trace, case_metrics, run_case
from training.export_policy import ExportPolicy, is_export_spec
from training.stats import (
    bootstrap_ci,
    iqm,
    paired_difference,
    probability_of_improvement,
    stratified_bootstrap_ci,
)

TARGET_IAE_CHANGE = -0.20
"""The learned-corrections target: mean IAE at least 20 % below the best classical
controller's, in every seed."""

METRICS = (
    "objective", "iae", "ise", "itae", "rmse", "max_steady_error", "settling_time", "overshoot", "effort",
    "total_variation", "dead_band_fraction", "saturation_fraction", "success", "return", "iae_yaw",
)


def parse_policy(spec: str) -> tuple[str, list[str]]:
    """``"ct"`` -> a classical controller; ``"label=dir1,dir2"`` -> PPO runs."""
    if "=" not in spec:
        return spec, []
    label, dirs = spec.split("=", 1)
    return label.strip(), [d.strip() for d in dirs.split(",") if d.strip()]


def evaluate(suite: Suite, specs: list[str], best: bool = True) -> dict[str, Any]:
    """Per policy: per-case metrics (mean over seeds), per-seed metrics and the traces of seed 0."""
    results: dict[str, Any] = {}
    for spec in specs:
        label, dirs = parse_policy(spec)
        policies = [ClassicalPolicy(label)] if not dirs else [
            ExportPolicy.from_spec(label, d) if is_export_spec(d) else LearnedPolicy(label, Path(d), best) for d in dirs]
        oracle = bool(policies[0].oracle)
        per_seed = []
        traces: dict[str, Trace] = {}
        for k, policy in enumerate(policies):
            rows = []
            for case in suite.cases:
                trace = run_case(policy, case, suite.env_id)
                rows.append(case_metrics(trace))
                if k == 0:
                    traces[case.id] = trace
            per_seed.append({m: np.array([r[m] for r in rows]) for m in METRICS})
        results[label] = policy_result(dirs, oracle, per_seed, traces)
    return results


def policy_result(dirs: list[str], oracle: bool, per_seed: list[dict[str, np.ndarray]],
                  traces: dict[str, Trace]) -> dict[str, Any]:
    """One policy's entry of :func:`evaluate`'s results (per-case means over its seeds)."""
    return {
        "classical": not dirs and not oracle,
        "oracle": oracle,
        "runs": dirs,
        "per_case": {m: np.mean([s[m] for s in per_seed], axis=0) for m in METRICS},
        "per_seed": per_seed,
        "traces": traces,
    }


def summarize(suite: Suite, results: dict[str, Any]) -> dict[str, Any]:
    """Means with 95 % intervals, and paired differences against the best classical controller."""
    summary: dict[str, Any] = {"suite": suite.name, "checksum": suite.checksum, "cases": len(suite.cases), "policies": {}}
    classical = [k for k, v in results.items() if v["classical"]]
    best = min(classical, key=lambda k: np.nanmean(results[k]["per_case"]["iae"])) if classical else None
    summary["best_classical"] = best
    summary["oracles"] = [k for k, v in results.items() if v.get("oracle")]
    for label, res in results.items():
        entry: dict[str, Any] = {"runs": res["runs"], "metrics": {}, "vs_best_classical": {}, "per_seed": []}
        for m in METRICS:
            mean, lo, hi = bootstrap_ci(res["per_case"][m])
            entry["metrics"][m] = {"mean": mean, "ci95": [lo, hi]}
            if best is not None and label != best:
                d, dlo, dhi = paired_difference(res["per_case"][m], results[best]["per_case"][m])
                entry["vs_best_classical"][m] = {"mean": d, "ci95": [dlo, dhi]}
        for seed_metrics in res["per_seed"]:
            seed_entry = {}
            for m in ("iae", "total_variation"):
                d = paired_difference(seed_metrics[m], results[best]["per_case"][m]) if best else (np.nan,) * 3
                seed_entry[m] = {"mean": float(np.nanmean(seed_metrics[m])), "vs_best": list(d)}
            entry["per_seed"].append(seed_entry)
        if best is not None and res["runs"] and label != best:
            entry["aggregates"] = aggregates(res, results[best])
        summary["policies"][label] = entry
    summary["claim"] = claim(summary, results)
    return summary


def aggregates(res: dict[str, Any], best: dict[str, Any]) -> dict[str, Any]:
    """rliable-style aggregates of a learned policy's seeds x cases against the best
    classical controller: the IQM of the per-case relative IAE improvement
    1 - IAE / IAE_best, the probability that a seed's IAE on a case is below the
    best's, both with stratified-bootstrap 95 % intervals, and per seed the change of
    mean IAE (mean IAE / mean IAE_best - 1)."""
    seeds = np.array([s["iae"] for s in res["per_seed"]])
    base = np.asarray(best["per_case"]["iae"], float)[None, :]
    improvement = 1.0 - seeds / base
    keep = np.all(np.isfinite(improvement), axis=0)
    out = {
        "iqm_iae_improvement": list(stratified_bootstrap_ci(iqm, improvement[:, keep])),
        "p_iae_below_best": list(stratified_bootstrap_ci(probability_of_improvement, -seeds[:, keep], -base[:, keep])),
        "iae_change_per_seed": [float(np.nanmean(s) / np.nanmean(base) - 1.0) for s in seeds],
    }
    return out


def claim(summary: dict[str, Any], results: dict[str, Any]) -> list[dict[str, Any]]:
    """For every learned policy: does it lower IAE against the best classical controller
    (95 % interval of the paired difference below 0) without raising the total variation
    (interval of the TV difference not above 0), pooled and seed by seed?"""
    out = []
    for label, entry in summary["policies"].items():
        if results[label]["classical"] or results[label].get("oracle"):
            continue
        vs = entry["vs_best_classical"]
        iae_lower = vs["iae"]["ci95"][1] < 0
        tv_not_higher = vs["total_variation"]["ci95"][0] <= 0
        seeds = [s["iae"]["vs_best"][2] < 0 and s["total_variation"]["vs_best"][1] <= 0 for s in entry["per_seed"]]
        changes = entry.get("aggregates", {}).get("iae_change_per_seed", [])
        success_no_lower = vs["success"]["ci95"][0] >= 0 if "success" in vs else True
        out.append({
            "policy": label,
            "seeds": len(seeds),
            "iae_lower": bool(iae_lower),
            "tv_not_higher": bool(tv_not_higher),
            "holds_pooled": bool(iae_lower and tv_not_higher),
            "holds_per_seed": seeds,
            "iae_change_per_seed": changes,
            # The learned-corrections target: >= 20 % lower mean IAE in every seed, TV not
            # higher (95 % interval) and success no lower.
            "meets_target": bool(changes) and all(c <= TARGET_IAE_CHANGE for c in changes)
            and bool(tv_not_higher) and bool(success_no_lower),
        })
    return out


def write_outputs(out: Path, suite: Suite, results: dict[str, Any], summary: dict[str, Any], curves: list[str]) -> None:
    from training import report

    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(summary, indent=2))
    with (out / "per_case.csv").open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["policy", "case", *METRICS])
        for label, res in results.items():
            for i, case in enumerate(suite.cases):
                writer.writerow([label, case.id, *(f"{res['per_case'][m][i]:.9g}" for m in METRICS)])
    figures = report.plots(out, suite, results, summary, curves)
    (out / "report.md").write_text(report.markdown(suite, summary, figures))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.compare", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--suite", default="depth-test-v1", help="shipped suite name")
    p.add_argument("--cases", type=Path, default=None, help="a suite JSON file (overrides --suite)")
    p.add_argument("--policy", action="append", default=None,
                   help="classical name or 'label=run_dir[,run_dir...]'; default: the suite env's classical controllers")
    p.add_argument("--limit", type=int, default=None, help="evaluate only the first N cases")
    p.add_argument("--final", action="store_true", help="use each run's final model instead of the best one")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--ray", action="store_true", help="spread cases x policies over Ray workers (same output)")
    p.add_argument("--address", default=None, help="--ray: a Ray cluster to join (default: RAY_ADDRESS, else local)")
    p.add_argument("--num-cpus", type=int, default=None, help="--ray: CPUs of the Ray started here (default: all)")
    args = p.parse_args(argv)
    suite = load_suite(args.cases or args.suite)
    if args.limit:
        suite = Suite(suite.name, suite.version, suite.env_id, suite.cases[: args.limit], suite.description, suite.raw)
    validate_cases(suite)
    env = registry.spec(suite.env_id)
    oracle = env.oracle
    if oracle and f"{oracle}-tuned" in registry.tuned_presets(env.core):
        oracle = f"{oracle}-tuned"  # the oracle with gains tuned like the baselines'
    specs = args.policy or list(env.controllers) + ([oracle] if oracle else [])
    if args.ray:
        from training.parallel_eval import evaluate_ray

        results = evaluate_ray(suite, specs, best=not args.final, address=args.address, num_cpus=args.num_cpus)
    else:
        results = evaluate(suite, specs, best=not args.final)
    summary = summarize(suite, results)
    curves = [d for spec in specs for d in parse_policy(spec)[1]]
    write_outputs(args.out, suite, results, summary, curves)
    print((args.out / "report.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
