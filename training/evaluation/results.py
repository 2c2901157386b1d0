"""What a comparison concludes from per-case metrics: each policy's results (per-case
means over its seeds), means with 95 % bootstrap intervals, paired differences against
the best classical controller, rliable-style aggregates and the learned-corrections
claim. The serial loop (``training.evaluation.compare``) and the Ray one
(``training.distributed.compare``) assemble the same results."""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_gym.suite import Suite
from training.evaluation.rollout import Trace
from training.evaluation.stats import (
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
    "total_variation", "dead_band_fraction", "saturation_fraction", "success", "return", "iae_yaw", "iae_attitude",
    "max_attitude",
)
"""The per-case metrics a comparison keeps (keys of ``rollout.case_metrics``), in its files' column order."""


def policy_result(dirs: list[str], oracle: bool, per_seed: list[dict[str, np.ndarray]],
                  traces: dict[str, Trace]) -> dict[str, Any]:
    """One policy's entry of a comparison's results (per-case means over its seeds)."""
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
    (interval of the TV difference not above 0), pooled and seed by seed? Empty when the
    comparison has no classical controller (a run against its own export, say)."""
    out: list[dict[str, Any]] = []
    if summary["best_classical"] is None:
        return out  # nothing to pair against: the report says so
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
