"""Compare policies on a benchmark suite and write a report.

    python -m training.compare --out runs/compare \
        --policy ct --policy ct-aftc --policy ct-dzc --policy ct-aftc-dzc \
        --policy "PPO residual=runs/residual-s0,runs/residual-s1,runs/residual-s2" \
        --policy "PPO scratch=runs/scratch-s0"

Every policy meets exactly the same cases (``--suite`` shipped, or ``--cases FILE``).
Writes ``report.md``, ``results.json``, ``per_case.csv`` and PNG plots into ``--out``.
With ``--bound`` (a ``training.bound`` JSON report of the same suite) the report also
reads every policy against the hindsight bound and the causal oracle: the share of their
headroom it closes, and a plot of its J per case against them (``j_vs_bound.png``).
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
from training import atomic
from training.evaluation.policies import parse_policy, policies_of
from training.evaluation.results import METRICS, policy_result, summarize
from training.evaluation.rollout import Trace, case_metrics, run_case


def evaluate(suite: Suite, specs: list[str], best: bool = True) -> dict[str, Any]:
    """Per policy: per-case metrics (mean over seeds), per-seed metrics and the traces of seed 0."""
    results: dict[str, Any] = {}
    for spec in specs:
        label, dirs = parse_policy(spec)
        policies = policies_of(spec, best)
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


def write_outputs(out: Path, suite: Suite, results: dict[str, Any], summary: dict[str, Any], curves: list[str],
                  refs: dict[int, dict[str, float]] | None = None) -> None:
    from training.evaluation import against_bound, report

    out.mkdir(parents=True, exist_ok=True)
    if refs:
        j = {label: np.asarray(res["per_case"]["objective"]) for label, res in results.items()}
        seeds = [c.seed for c in suite.cases]
        summary["against_bound"] = against_bound.shares(j, seeds, refs)
    atomic.write_text(out / "results.json", json.dumps(summary, indent=2))
    with atomic.atomic_path(out / "per_case.csv") as tmp, tmp.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["policy", "case", *METRICS])
        for label, res in results.items():
            for i, case in enumerate(suite.cases):
                writer.writerow([label, case.id, *(f"{res['per_case'][m][i]:.9g}" for m in METRICS)])
    figures = report.plots(out, suite, results, summary, curves)
    text = report.markdown(suite, summary, figures)
    if refs:
        against_bound.plot(out / "j_vs_bound.png", j, seeds, refs, f"{suite.env_id} on {suite.name}: J per case "
                           "against the hindsight bound")
        text += "\n".join(["", "## Against the bound", *against_bound.markdown(summary["against_bound"]), "",
                           "![J per case against the bound](j_vs_bound.png)", ""])
    atomic.write_text(out / "report.md", text)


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
    p.add_argument("--bound", type=Path, default=None,
                   help="a training.bound JSON report of the same suite: read every policy against it")
    p.add_argument("--ray", action="store_true", help="spread cases x policies over Ray workers (same output)")
    p.add_argument("--address", default=None, help="--ray: a Ray cluster to join (default: RAY_ADDRESS, else local)")
    p.add_argument("--num-cpus", type=int, default=None, help="--ray: CPUs of the Ray started here (default: all)")
    args = p.parse_args(argv)
    suite = load_suite(args.cases or args.suite)
    if args.limit:
        suite = Suite(suite.name, suite.version, suite.env_id, suite.cases[: args.limit], suite.description, suite.raw)
    validate_cases(suite)
    from training.evaluation.against_bound import references_of

    refs = references_of(args.bound, suite)
    env = registry.spec(suite.env_id)
    oracle = env.oracle_preset  # the oracle with gains tuned like the baselines', where tuned
    specs = args.policy or list(env.controllers) + ([oracle] if oracle else [])
    if args.ray:
        from training.distributed.compare import evaluate_ray

        results = evaluate_ray(suite, specs, best=not args.final, address=args.address, num_cpus=args.num_cpus)
    else:
        results = evaluate(suite, specs, best=not args.final)
    summary = summarize(suite, results)
    curves = [d for spec in specs for d in parse_policy(spec)[1]]
    write_outputs(args.out, suite, results, summary, curves, refs)
    print((args.out / "report.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
