"""Plots and the markdown report of a comparison."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from auv_gym import registry
from auv_gym.suite import Suite

BAR_METRICS = (
    ("iae", "IAE [m s]", 1.0),
    ("max_steady_error", "max steady error [mm]", 1e3),
    ("total_variation", "control total variation [N]", 1.0),
    ("effort", "control effort [N² s]", 1.0),
    ("dead_band_fraction", "time in dead band [%]", 100.0),
    ("return", "return", 1.0),
)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def representative_case(suite: Suite, results: dict[str, Any], best: str | None) -> int:
    """Paper A's case if the suite has it, else the case of median IAE for the best classical controller."""
    for i, case in enumerate(suite.cases):
        if "paper" in case.tags:
            return i
    if best is None:
        return 0
    iae = results[best]["per_case"]["iae"]
    return int(np.argsort(iae)[len(iae) // 2])


def plots(out: Path, suite: Suite, results: dict[str, Any], summary: dict[str, Any], curves: list[str]) -> list[str]:
    plt = _pyplot()
    labels = list(results)
    names = []
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5))
    for ax, (metric, title, scale) in zip(axes.flat, BAR_METRICS):
        means = [summary["policies"][k]["metrics"][metric]["mean"] * scale for k in labels]
        lo = [summary["policies"][k]["metrics"][metric]["ci95"][0] * scale for k in labels]
        hi = [summary["policies"][k]["metrics"][metric]["ci95"][1] * scale for k in labels]
        err = np.array([np.subtract(means, lo), np.subtract(hi, means)])
        colors = ["tab:gray" if results[k].get("oracle") else "tab:blue" if results[k]["classical"] else "tab:orange"
                  for k in labels]
        ax.bar(range(len(labels)), means, yerr=err, color=colors, capsize=3)
        ax.set_xticks(range(len(labels)), labels, rotation=30, ha="right", fontsize=8)
        ax.set_title(title, fontsize=10)
    fig.suptitle(f"{suite.name}: means over {len(suite.cases)} cases with 95 % bootstrap intervals "
                 "(blue: classical, orange: learned, grey: oracle)")
    fig.tight_layout()
    fig.savefig(out / "metrics.png", dpi=100)
    plt.close(fig)
    names.append("metrics.png")

    idx = representative_case(suite, results, summary.get("best_classical"))
    case = suite.cases[idx]
    env = registry.spec(suite.env_id)
    fig, (a, b) = plt.subplots(1, 2, figsize=(13, 4))
    ref_drawn = False
    for label in labels:
        tr = results[label]["traces"][case.id]
        if not ref_drawn:
            a.plot(tr.time, tr.reference, "k--", lw=1, label="reference")
            ref_drawn = True
        a.plot(tr.time, tr.value, lw=1.2, label=label)
        b.plot(tr.time, tr.error * 1e3, lw=1.0, label=label)
    if env.down_positive:
        a.invert_yaxis()
    a.set_xlabel("time [s]")
    a.set_ylabel(env.tracked)
    a.set_title(f"{env.tracked.split(' [')[0]} response, case {case.id}")
    a.legend(fontsize=8)
    b.set_xlabel("time [s]")
    b.set_ylabel(env.error_label)
    b.set_ylim(-60 if env.signed_error else 0, 60)
    b.set_title(f"{env.error_label.split(' [')[0]} (clipped to 60 mm)")
    fig.tight_layout()
    fig.savefig(out / "responses.png", dpi=100)
    plt.close(fig)
    names.append("responses.png")

    runs = [Path(c) for c in curves if (Path(c) / "evaluations.npz").exists()]
    if runs:
        fig, ax = plt.subplots(figsize=(7, 4))
        for run in runs:
            with np.load(run / "evaluations.npz") as data:
                ax.plot(data["timesteps"], data["results"].mean(axis=1), marker=".", label=run.name)
        ax.set_xlabel("timesteps")
        ax.set_ylabel("mean validation return")
        ax.set_title("learning curves (validation suite, deterministic policy)")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "learning_curves.png", dpi=100)
        plt.close(fig)
        names.append("learning_curves.png")
    return names


def _fmt(entry: dict[str, Any], scale: float = 1.0, digits: int = 3) -> str:
    m, (lo, hi) = entry["mean"] * scale, entry["ci95"]
    return f"{m:.{digits}f} [{lo * scale:.{digits}f}, {hi * scale:.{digits}f}]"


def markdown(suite: Suite, summary: dict[str, Any], figures: list[str]) -> str:
    env = registry.spec(suite.env_id)
    what = env.error_name
    lines = [
        f"# Policy comparison on `{suite.name}` ({suite.env_id})",
        "",
        f"{summary['cases']} cases (suite checksum `{summary['checksum'][:16]}`), every policy on exactly the same cases. "
        "Means over cases with 95 % percentile-bootstrap intervals in brackets.",
        "",
        "| policy | IAE [m s] | max steady error [mm] | TV | effort [N² s] | dead band [%] | at limit [%] | success [%] "
        "| return | objective J |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    oracles = summary.get("oracles", [])
    for label, entry in summary["policies"].items():
        m = entry["metrics"]
        name = f"{label} (oracle: not a baseline)" if label in oracles else label
        lines.append(
            f"| {name} | {_fmt(m['iae'])} | {_fmt(m['max_steady_error'], 1e3, 2)} | {_fmt(m['total_variation'], 1, 0)} "
            f"| {_fmt(m['effort'], 1, 0)} | {_fmt(m['dead_band_fraction'], 100, 1)} "
            f"| {_fmt(m['saturation_fraction'], 100, 2)} | {_fmt(m['success'], 100, 0)} "
            f"| {_fmt(m['return'], 1, 1)} | {_fmt(m['objective'])} |"
        )
    best = summary["best_classical"]
    if best is None:
        lines += ["", "No classical controller is in this comparison, so there are no paired differences against "
                  "one and no claim: add one with `--policy` (e.g. the strongest tuned preset) to test a claim.", ""]
    else:
        lines += [
            "",
            f"## Paired differences against the best classical controller (`{best}`, lowest mean IAE)",
            "",
            "Negative is better for IAE, steady error and TV. Intervals are over the same cases.",
            "",
            "| policy | Δ IAE [m s] | Δ max steady error [mm] | Δ TV | Δ effort [N² s] |",
            "|---|---|---|---|---|",
        ]
        for label, entry in summary["policies"].items():
            if label == best:
                continue
            v = entry["vs_best_classical"]
            lines.append(f"| {label} | {_fmt(v['iae'])} | {_fmt(v['max_steady_error'], 1e3, 2)} "
                         f"| {_fmt(v['total_variation'], 1, 0)} | {_fmt(v['effort'], 1, 0)} |")
    if summary["claim"]:
        lines += ["", "## The claim", "",
                  f"Does the learned agent reduce {what} IAE against the best classical controller "
                  "without raising the control total variation? 'Reduces' means the 95 % interval of the paired "
                  "IAE difference lies below zero; 'without raising' means the interval of the TV difference "
                  "reaches zero or below.", ""]
        for c in summary["claim"]:
            verdict = "**yes**" if c["holds_pooled"] else "**no**"
            per_seed = ", ".join("yes" if s else "no" for s in c["holds_per_seed"])
            lines.append(
                f"- `{c['policy']}` ({c['seeds']} seed{'s' if c['seeds'] != 1 else ''}): {verdict} pooled "
                f"(IAE lower: {'yes' if c['iae_lower'] else 'no'}, TV not higher: "
                f"{'yes' if c['tv_not_higher'] else 'no'}); seed by seed: {per_seed}."
            )
        lines += ["", "Target of the learned corrections: mean IAE at least 20 % below the best classical controller's "
                  "in every seed, with TV not higher (95 % interval) and success no lower.", ""]
        for c in summary["claim"]:
            changes = ", ".join(f"{100 * x:+.1f} %" for x in c.get("iae_change_per_seed", []))
            lines.append(f"- `{c['policy']}`: {'**met**' if c.get('meets_target') else '**missed**'} "
                         f"(mean IAE change per seed: {changes or 'n/a'}).")
        rows = [(label, e["aggregates"]) for label, e in summary["policies"].items() if "aggregates" in e]
        if rows:
            lines += ["", "rliable-style aggregates over seeds x cases (stratified bootstrap, 95 % intervals): "
                      "the interquartile mean of the per-case relative IAE improvement 1 - IAE / IAE_best, and the "
                      "probability that a seed's IAE on a case is below the best classical controller's.", "",
                      "| policy | IQM IAE improvement [%] | P(IAE below best) |", "|---|---|---|"]
            for label, a in rows:
                q, pi = a["iqm_iae_improvement"], a["p_iae_below_best"]
                lines.append(f"| {label} | {100 * q[0]:.1f} [{100 * q[1]:.1f}, {100 * q[2]:.1f}] "
                             f"| {pi[0]:.2f} [{pi[1]:.2f}, {pi[2]:.2f}] |")
        lines += ["", "| policy | seed | mean IAE | Δ IAE vs best [CI] | mean TV | Δ TV vs best [CI] |", "|---|---|---|---|---|---|"]
        for label, entry in summary["policies"].items():
            if not entry["runs"]:
                continue
            for run, s in zip(entry["runs"], entry["per_seed"]):
                di, dt = s["iae"]["vs_best"], s["total_variation"]["vs_best"]
                lines.append(f"| {label} | `{Path(run).name}` | {s['iae']['mean']:.3f} | {di[0]:.3f} [{di[1]:.3f}, {di[2]:.3f}] "
                             f"| {s['total_variation']['mean']:.0f} | {dt[0]:.0f} [{dt[1]:.0f}, {dt[2]:.0f}] |")
    lines += [
        "",
        "## Definitions",
        "",
        "- Errors at the agent rate (20 Hz): e = z_d - z for the AUV, the position error norm for the ROV "
        "(yaw separately in `iae_yaw` of results.json); IAE, ISE, ITAE and effort are rectangle sums.",
        "- Max steady error: max |e| over samples at least 4 s after the latest reference change (t = 0 counts).",
        "- Settling time (2 % band of the initial error, at least 1 mm) and overshoot: over the first reference segment.",
        f"- TV: the sum of |u_k - u_{{k-1}}|_1 over every 1 ms physics step (from `info['{env.tv_key}']`), with u "
        "the generalized forces [N, N, N m] for the AUV and the eight thrusters for the ROV"
        + (", as applied (after saturation and the dead zone)." if env.tv_key == "applied_tv" else ", as commanded."),
        f"- Effort: the integral of |tau|^2 with tau = `info['{env.effort_key}']` at the agent rate.",
        "- Objective J (the -v1 envs' benchmark, whose return is -J): IAE (+ yaw IAE for the ROV, 1 m per rad) "
        "+ tv_weight x TV + effort_weight x the integral of |tau / actuator limit|^2, with the weights of "
        "`reward.tracking`; empty for the -v0 envs.",
        "- Dead band: share of physics steps and channels with the command inside the dead band.",
        "- At limit: share of agent steps and actuator channels whose command was at or beyond its limit "
        "(0 without limits).",
        "- Success: no termination and |e| <= 0.1 m over the last 2 s.",
        "- Return: the sum of the rewards of the policy's own env; a learned policy trained with other reward "
        "weights (`reward.tracking`) earns other returns, so compare policies on J, which always uses the "
        "benchmark's default weights.",
        "",
    ]
    lines += [f"![{f}]({f})" for f in figures]
    return "\n".join(lines) + "\n"
