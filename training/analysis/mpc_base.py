"""The MPC base against the strongest classical controller on a test suite, read
against the hindsight bound where one was computed:

    python -m training.mpc_base --env AUVDepth-v2 --out runs/mpc_base/AUVDepth-v2.md \\
        --bound runs/bound/AUVDepth-v2-depth-test-v3-causal.json

runs ``--base`` (default: the env's strongest classical controller, ``training.bound``'s
``STRONGEST``) and each MPC preset (``--mpc``, default the env's tuned one,
``mpc<suffix>``) on every case of the suite (or ``--cases N`` stratified over its
conditions), in ``--workers`` processes, with a zero agent action: the env's own base
is the MPC (``base_controller="mpc-..."``). Reports each one's mean J with a 95 %
bootstrap interval, the paired difference to the base per case with its interval and
the cases won, per condition, the real-time factor, and, on the cases a ``--bound``
report (``training.bound --out``, the same suite) holds, the share of the bound's
headroom each closes, (J_base - J) / (J_base - J_bound) on the means, and of the causal
oracle's where the report has one (``training.bound --causal``).
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym import registry
from auv_gym.suite import Suite, load_suite
from training.atomic import emit_report
from training.evaluation.against_bound import REFERENCES, references_of
from training.evaluation.policies import ClassicalPolicy
from training.evaluation.rollout import case_metrics, run_case
from training.evaluation.stats import bootstrap_ci, paired_difference


def case_row(job: tuple[str, dict[str, Any] | None, Suite, int]) -> dict[str, Any]:
    """One case under controller ``name`` (a classical name or an MPC preset), with the
    planner settings ``mpc`` over the preset's where given."""
    name, mpc, suite, k = job
    case = suite.cases[k]
    t = time.perf_counter()
    trace = run_case(ClassicalPolicy(name, **({"mpc": mpc} if mpc else {})), case, suite.env_id)
    seconds = time.perf_counter() - t
    m = case_metrics(trace)
    return {"seed": case.seed, "tags": list(case.tags), "objective": float(m["objective"]),
            "total_variation": float(m["total_variation"]), "success": float(m["success"]),
            "seconds": seconds, "simulated": float(trace.time[-1]) if len(trace.time) else 0.0}


def run(suite: Suite, base: str, mpcs: list[str], planner: dict[str, Any] | None,
        workers: int) -> dict[str, list[dict[str, Any]]]:
    """Per controller (the base, then each MPC base), one row per case (in suite order)."""
    names = [base, *mpcs]
    jobs = [(name, planner if name != base else None, suite, k) for name in names for k in range(len(suite.cases))]
    with ProcessPoolExecutor(workers) as pool:
        rows = list(pool.map(case_row, jobs))
    n = len(suite.cases)
    return {name: rows[i * n:(i + 1) * n] for i, name in enumerate(names)}


def rows_of(path: Path, env_id: str, suite: Suite, base: str) -> dict[str, list[dict[str, Any]]]:
    """The rows of an earlier run (its ``--out`` JSON) of the same env, suite cases and
    base, to read against a bound computed later without running the cases again."""
    data = json.loads(path.read_text())
    seeds = [c.seed for c in suite.cases]
    for key, want in (("env_id", env_id), ("suite", suite.name), ("base", base)):
        if data.get(key) != want:
            raise SystemExit(f"{path}: {key} is {data.get(key)!r}, not {want!r}")
    rows = data["rows"]
    bad = [name for name, rs in rows.items() if [r["seed"] for r in rs] != seeds]
    if base not in rows or bad:
        raise SystemExit(f"{path}: rows.{(bad or [base])[0]} do not hold this suite's cases in order")
    return rows


def markdown(env_id: str, suite: Suite, base: str, rows: dict[str, list[dict[str, Any]]],
             bound: dict[int, dict[str, float]]) -> str:
    j = {name: np.array([r["objective"] for r in rs]) for name, rs in rows.items()}
    lines = [f"# {env_id}: the MPC base against `{base}` on `{suite.name}`", "",
             f"{len(suite.cases)} cases; the env's base is each controller, the agent's action zero. "
             "The MPC presets plan on the nominal model at the measured state (what every baseline knows).", "",
             "| controller | mean J [95 % CI] | J - base, paired [95 % CI] | better on | mean TV | success | "
             "real-time factor |", "|---|---|---|---|---|---|---|"]
    for name, rs in rows.items():
        m, lo, hi = bootstrap_ci(j[name])
        d = paired_difference(j[name], j[base]) if name != base else None
        diff = f"{d[0]:+.3f} [{d[1]:+.3f}, {d[2]:+.3f}]" if d else "-"
        wins = f"{int((j[name] < j[base]).sum())} of {len(rs)}" if d else "-"
        rtf = sum(r["simulated"] for r in rs) / max(sum(r["seconds"] for r in rs), 1e-12)
        lines.append(f"| {name} | {m:.3f} [{lo:.3f}, {hi:.3f}] | {diff} | {wins} | "
                     f"{np.mean([r['total_variation'] for r in rs]):.0f} | "
                     f"{np.mean([r['success'] for r in rs]):.3f} | {rtf:.1f} |")
    tags = sorted({t for r in rows[base] for t in r["tags"]})
    if tags:
        lines += ["", "| condition | cases | " + " | ".join(f"J {n}" for n in rows) + " |",
                  "|---|---|" + "---|" * len(rows)]
        for tag in tags:
            idx = [i for i, r in enumerate(rows[base]) if tag in r["tags"]]
            lines.append(f"| {tag} | {len(idx)} | " + " | ".join(f"{j[n][idx].mean():.3f}" for n in rows) + " |")
    common = [i for i, r in enumerate(rows[base]) if r["seed"] in bound]
    for ref, label in REFERENCES.items():
        cases = [i for i in common if ref in bound[rows[base][i]["seed"]]]
        if not cases:
            continue
        jr = np.array([bound[rows[base][i]["seed"]][ref] for i in cases])
        jbase = j[base][cases].mean()
        lines += ["", f"Against the {label} on the {len(cases)} cases the report holds (mean J {jr.mean():.3f}, "
                  f"base {jbase:.3f}, headroom {1.0 - jr.mean() / jbase:.1%}): share of it closed, "
                  f"(J_base - J) / (J_base - J_{ref}) on the means:", ""]
        for name in rows:
            if name != base:
                share = (jbase - j[name][cases].mean()) / (jbase - jr.mean())
                lines.append(f"- {name}: {share:.0%} (mean J {j[name][cases].mean():.3f})")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    from training.analysis.bound import DEFAULT_SUITE, STRONGEST, stratified

    p = argparse.ArgumentParser(prog="python -m training.mpc_base", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="AUVDepth-v2", choices=sorted(STRONGEST))
    p.add_argument("--suite", default=None, help="default: the env's test suite")
    p.add_argument("--base", default=None, help="default: the env's strongest classical controller")
    p.add_argument("--mpc", action="append", default=None,
                   help="an MPC base (repeatable); default: the env's tuned MPC preset")
    p.add_argument("--planner", default=None, help="JSON planner settings over every MPC base's (smoke runs)")
    p.add_argument("--cases", type=int, default=None, metavar="N", help="only N stratified cases")
    p.add_argument("--bound", type=Path, default=None, help="a training.bound JSON report of the same suite")
    p.add_argument("--rows", type=Path, default=None,
                   help="re-read the rows of an earlier run (its --out .json) instead of running the cases")
    p.add_argument("--workers", type=int, default=2, help="cases run at once (processes)")
    p.add_argument("--out", type=Path, default=None, help="write the report here (and the rows as .json)")
    args = p.parse_args(argv)
    spec = registry.spec(args.env)
    suite = load_suite(args.suite or DEFAULT_SUITE[args.env])
    if args.cases:
        suite = stratified(suite, args.cases)
    base = args.base or STRONGEST[args.env]
    mpcs = args.mpc or [n for n in spec.predictive if n != registry.MPC] or [registry.MPC]
    if args.rows:
        rows = rows_of(args.rows, args.env, suite, base)
    else:
        rows = run(suite, base, mpcs, json.loads(args.planner) if args.planner else None, args.workers)
    emit_report(args.out, markdown(args.env, suite, base, rows, references_of(args.bound, suite)),
                {"env_id": args.env, "suite": suite.name, "base": base, "rows": rows})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
