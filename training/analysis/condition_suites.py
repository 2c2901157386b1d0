"""Every classical controller on the v3 condition suites of a -v2 env: one table per
condition (the suite's tags), the large-offset transient apart.

    python -m training.condition_suites --env AUVDepth-v2 --out runs/condition_suites/AUVDepth-v2.md

The strongest classical controller is chosen on the validation suite, pooled over its
conditions (a deployed controller is not told the condition): the lowest mean J among
the controllers with no validation case past the attitude limit (every controller when
none qualifies, which the report says). Each test table then gives, per controller, the
mean J with its 95 % bootstrap interval, J's paired difference against the strongest
(same cases), IAE, TV, success, the cases past the attitude limit and the worst
|attitude|. The oracle (the true plant) is shown and never chosen. ``--quick`` keeps the
first cases of each condition (the main job's budget). ``--bound`` (a ``training.bound``
JSON report of the test suite) reads every controller against the hindsight bound and
the causal oracle on the test cases the report holds.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym import registry
from auv_gym.errors import ConfigError
from auv_gym.suite import Suite, load_suite, tags_of
from training.atomic import emit_report
from training.evaluation.against_bound import markdown as bound_lines
from training.evaluation.against_bound import references_of, shares
from training.evaluation.policies import ClassicalPolicy
from training.evaluation.rollout import case_metrics, run_case
from training.evaluation.stats import bootstrap_ci, paired_difference

METRICS = ("objective", "iae", "total_variation", "success", "attitude_violation", "max_attitude")


def first_per_tag(suite: Suite, n: int | None) -> Suite:
    """``suite`` with only the first ``n`` cases of each tag (all with ``None``)."""
    if n is None:
        return suite
    seen: dict[str, int] = {}
    keep = []
    for case in suite.cases:
        tag = case.tags[0] if case.tags else ""
        seen[tag] = seen.get(tag, 0) + 1
        if seen[tag] <= n:
            keep.append(case)
    return dataclasses.replace(suite, cases=tuple(keep))


def per_case(suite: Suite, controller: str) -> dict[str, np.ndarray]:
    """Each metric of ``controller`` on every case of ``suite``, in case order."""
    rows = [case_metrics(run_case(ClassicalPolicy(controller), case, suite.env_id)) for case in suite.cases]
    return {m: np.array([r[m] for r in rows], float) for m in METRICS}


def strongest(val: dict[str, dict[str, np.ndarray]], oracle: set[str]) -> tuple[str, bool]:
    """The controller of lowest pooled validation J among those with no case past the
    attitude limit, and whether any qualified (else the lowest J of all)."""
    candidates = {k: v for k, v in val.items() if k not in oracle}
    within = {k: v for k, v in candidates.items() if v["attitude_violation"].sum() == 0}
    pool = within or candidates
    return min(pool, key=lambda k: float(np.nanmean(pool[k]["objective"]))), bool(within)


def table(rows: dict[str, dict[str, np.ndarray]], mask: np.ndarray, best: str) -> list[dict[str, Any]]:
    """One row per controller over the cases in ``mask``."""
    out = []
    for name, m in rows.items():
        j, lo, hi = bootstrap_ci(m["objective"][mask])
        d = paired_difference(m["objective"][mask], rows[best]["objective"][mask]) if name != best else (0.0, 0.0, 0.0)
        out.append({
            "controller": name, "cases": int(mask.sum()), "objective": j, "objective_ci": [lo, hi],
            "vs_strongest": list(d), "iae": float(np.nanmean(m["iae"][mask])),
            "total_variation": float(np.nanmean(m["total_variation"][mask])),
            "success": float(np.mean(m["success"][mask])),
            "attitude_violations": int(m["attitude_violation"][mask].sum()),
            "max_attitude_worst": float(np.max(m["max_attitude"][mask])),
        })
    return out


def evaluate(env_id: str, controllers: list[str] | None = None, quick: int | None = None,
             bound: Path | None = None) -> dict[str, Any]:
    """The whole study of ``env_id`` (see the module docstring) as a JSON-able mapping."""
    spec = registry.spec(env_id)
    names = list(controllers or spec.controllers) + ([spec.oracle] if spec.oracle and not controllers else [])
    oracle = {n for n in names if spec.is_oracle(n)}
    val = first_per_tag(load_suite(spec.suites["val"]), quick)
    test = first_per_tag(load_suite(spec.suites["test"]), quick)
    val_rows = {n: per_case(val, n) for n in names}
    best, qualified = strongest(val_rows, oracle)
    test_rows = {n: per_case(test, n) for n in names}
    tags = np.array([c.tags[0] for c in test.cases])
    out: dict[str, Any] = {
        "env_id": env_id, "val_suite": val.name, "val_checksum": val.checksum, "test_suite": test.name,
        "test_checksum": test.checksum, "strongest": best, "strongest_qualified": qualified, "oracle": sorted(oracle),
        "validation": table(val_rows, np.ones(len(val.cases), bool), best),
        "conditions": {tag: table(test_rows, tags == tag, best) for tag in tags_of(test)},
    }
    refs = references_of(bound, test)
    if refs:
        out["against_bound"] = shares({n: r["objective"] for n, r in test_rows.items()}, [c.seed for c in test.cases],
                                      refs)
    transient = f"{spec.suites['test']}-transient"
    try:
        suite = first_per_tag(load_suite(transient), quick)
    except ConfigError:  # no transient suite shipped for this env
        return out
    rows = {n: per_case(suite, n) for n in names}
    out["transient"] = {"suite": suite.name, "checksum": suite.checksum,
                        "rows": table(rows, np.ones(len(suite.cases), bool), best)}
    return out


def _lines(rows: list[dict[str, Any]], best: str, oracle: list[str]) -> list[str]:
    lines = ["| controller | J [95 % CI] | ΔJ vs strongest [95 % CI] | IAE | TV | success | past attitude limit | "
             "worst abs attitude [rad] |", "|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: r["objective"]):
        name = f"**{r['controller']}**" if r["controller"] == best else r["controller"]
        name += " (oracle)" if r["controller"] in oracle else ""
        lo, hi = r["objective_ci"]
        d, dlo, dhi = r["vs_strongest"]
        delta = "—" if r["controller"] == best else f"{d:+.3f} [{dlo:+.3f}, {dhi:+.3f}]"
        lines.append(f"| {name} | {r['objective']:.3f} [{lo:.3f}, {hi:.3f}] | {delta} | {r['iae']:.3f} | "
                     f"{r['total_variation']:.0f} | {r['success']:.2f} | {r['attitude_violations']}/{r['cases']} | "
                     f"{r['max_attitude_worst']:.3f} |")
    return lines


def _matrix(result: dict[str, Any], best: str, oracle: list[str]) -> list[str]:
    """Controllers by pooled validation J, one column per test condition (and the transient)."""
    columns = {tag: {r["controller"]: r for r in rows} for tag, rows in result["conditions"].items()}
    if "transient" in result:
        columns["transient"] = {r["controller"]: r for r in result["transient"]["rows"]}
    lines = ["| controller | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for r in sorted(result["validation"], key=lambda r: r["objective"]):
        name = r["controller"]
        label = (f"**{name}**" if name == best else name) + (" (oracle)" if name in oracle else "")
        cells = [f"{c[name]['objective']:.2f} ({c[name]['success']:.2f})" for c in columns.values()]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def markdown(result: dict[str, Any]) -> str:
    best, oracle = result["strongest"], result["oracle"]
    why = ("lowest pooled validation J among the controllers with no validation case past the attitude limit"
           if result["strongest_qualified"] else
           "lowest pooled validation J; no controller kept every validation case within the attitude limit")
    lines = [f"# {result['env_id']}: classical controllers on the v3 condition suites", "",
             f"Strongest classical controller: **{best}** ({why}, `{result['val_suite']}`, "
             f"checksum {result['val_checksum'][:12]}). Test suite `{result['test_suite']}` "
             f"(checksum {result['test_checksum'][:12]}); rows by J, ΔJ paired on the same cases.", "",
             "## Test J by condition (success rate in parentheses)", "", *_matrix(result, best, oracle),
             "", "## Validation, pooled", "", *_lines(result["validation"], best, oracle)]
    for tag, rows in result["conditions"].items():
        lines += ["", f"## Test: {tag}", "", *_lines(rows, best, oracle)]
    if "transient" in result:
        t = result["transient"]
        lines += ["", f"## Test: the large-offset transient (`{t['suite']}`, reported apart)", "",
                  *_lines(t["rows"], best, oracle)]
    if result.get("against_bound"):
        lines += ["", "## Test: against the bound", *bound_lines(result["against_bound"], best)]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.condition_suites", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="AUVDepth-v2", choices=[e for e, s in registry.SPECS.items() if s.realistic])
    p.add_argument("--controllers", default=None, help="comma-separated (default: every controller and the oracle)")
    p.add_argument("--quick", type=int, default=None, metavar="N", help="only the first N cases of each condition")
    p.add_argument("--bound", type=Path, default=None, help="a training.bound JSON report of the test suite")
    p.add_argument("--out", type=Path, default=None, help="write the report here (and the rows as .json beside it)")
    args = p.parse_args(argv)
    controllers = [c for c in args.controllers.split(",") if c] if args.controllers else None
    result = evaluate(args.env, controllers, args.quick, args.bound)
    emit_report(args.out, markdown(result), result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
