"""The report of ``training.bound``: its Markdown tables and the plot of J per case
against the bound and the causal planners."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

CAUSAL_NAMES = ("causal", "mpc")
"""The causal planners a result may hold (``--causal``, ``--mpc``), in report order."""

CAUSAL_LABEL = {"causal": "causal oracle", "mpc": "MPC (nominal model)"}

CAUSAL_TEXT = {
    "causal": "The causal oracle (the same planner, residual on the base, receding horizon only, on models "
              "with the true plant, dead zone and state but no future: the external force held at its latest "
              "estimate, no sensor noise or event to come) knows the vehicle, so it is not a baseline either. "
              "Causal headroom H_c =",
    "mpc": "The MPC (the same planner, residual on the base, receding horizon only, on the controller's "
           "nominal plant and dead zone at the measured state, with no external force or event) knows what "
           "every baseline knows: it is a causal baseline. Its share",
}

def variant_label(key: str, base: str) -> str:
    """A bound variant's key (``bound_case``'s) in words."""
    if key == "residual":
        return f"the residual on {base}"
    if key == "scratch":
        return "the plan from scratch"
    if key.startswith("classical:"):
        return f"the residual on {key.removeprefix('classical:')}"
    return f"the residual on `{key.removeprefix('base:')}`'s base"


def markdown(result: dict[str, Any]) -> str:
    s = result["summary"]
    b, lo, hi = s["base"]
    j, jlo, jhi = s["bound"]
    lines = [f"# {result['env_id']}: the hindsight bound on `{result['suite']}`", "",
             f"Base: **{result['base']}** (the strongest classical controller). Planner: "
             f"`{json.dumps(result['planner'])}`; residual on the base"
             + (" and from scratch, the lower J kept." if result["scratch"] else " only."), "",
             "The bound knows the plant, the dead zone, the disturbance, the events and the noise-free "
             "state: it is not a baseline, and no causal controller can reach it.", "",
             "| | cases | J [95 % CI] |", "|---|---|---|",
             f"| {result['base']} | {s['cases']} | {b:.3f} [{lo:.3f}, {hi:.3f}] |",
             f"| hindsight bound | {s['cases']} | {j:.3f} [{jlo:.3f}, {jhi:.3f}] |"]
    for name in CAUSAL_NAMES:
        if name in s:
            c, clo, chi = s[name]
            lines.append(f"| {CAUSAL_LABEL[name]} | {s['cases']} | {c:.3f} [{clo:.3f}, {chi:.3f}] |")
    starts = s.get("starts", {})
    for preset, st in starts.items():
        c, clo, chi = st["objective"]
        lines.append(f"| MPC base `{preset}` | {s['cases']} | {c:.3f} [{clo:.3f}, {chi:.3f}] |")
    lines += ["",
             f"Headroom H = 1 - J_bound / J_base on the suite means: **{s['headroom']:.1%}**; per case "
             f"{s['headroom_per_case'][0]:.1%} [{s['headroom_per_case'][1]:.1%}, {s['headroom_per_case'][2]:.1%}]. "
             f"Cases where the bound is above the base: {s['bound_above_base']}. Bound from scratch on "
             f"{s['from_scratch']} cases. Planner time: {s['plan_seconds']:.0f} s.", ""]
    if "classical_below_planned" in s:
        lines += [f"Every classical controller of the env (its oracle included) also ran alone on each case: one "
                  f"ended below the planned bound on {s['classical_below_planned']} cases, whose bound then also "
                  f"planned a residual on that controller. Cases where the bound is above one: "
                  f"{s['bound_above_classical']}.", ""]
    if starts:
        lines += [f"The bound also refines from each MPC base's own episode (the actions it applies, replayed as "
                  f"a residual on its base alone; on another base than {result['base']}, that base gets a "
                  f"residual bound of its own), so it ends no higher than any of them on any case. Cases "
                  f"where it is above one: "
                  + ", ".join(f"`{k}` {v['bound_above']}" for k, v in starts.items())
                  + ". The bound came from: " + ", ".join(f"{variant_label(k, result['base'])} on {n}"
                                                          for k, n in s.get("from", {}).items())
                  + " cases. MPC episodes' time: "
                  + ", ".join(f"`{k}` {v['seconds']:.0f} s" for k, v in starts.items()) + ".", ""]
    for name in CAUSAL_NAMES:
        if name in s:
            hc = s[f"{name}_headroom_per_case"]
            lines += [f"{CAUSAL_TEXT[name]} 1 - J / J_base on the suite means: **{s[f'{name}_headroom']:.1%}**; "
                      f"per case {hc[0]:.1%} [{hc[1]:.1%}, {hc[2]:.1%}]. Cases where it is above the base: "
                      f"{s[f'{name}_above_base']}. Its planner time: {s[f'{name}_seconds']:.0f} s.", ""]
    if "convergence" in result:
        c = result["convergence"]
        verdict = {True: "converged", False: "**not converged**", None: "no headroom to converge on"}[c["converged"]]
        lines += [f"Convergence ({c['cases']} stratified cases, twice the samples): mean bound J "
                  f"{c['bound']:.3f} -> {c['bound_double']:.3f}, headroom {c['headroom_j']:.3f}: {verdict}.", ""]
    tags = sorted({t for r in result["cases"] for t in r["tags"]})
    if tags:
        lines += ["| condition | cases | J base | J bound | H | approach IAE base / bound | hold IAE base / bound |"
                  + "".join(f" J `{k}` |" for k in starts),
                  "|---|---|---|---|---|---|---|" + "---|" * len(starts)]
        for tag in tags:
            rows = [r for r in result["cases"] if tag in r["tags"]]
            jb = np.mean([r["base"]["objective"] for r in rows])
            jo = np.mean([r["bound"]["objective"] for r in rows])
            ab, hb = np.mean([r["base"]["phase_iae"] for r in rows], axis=0)
            ao, ho = np.mean([r["bound"]["phase_iae"] for r in rows], axis=0)
            lines.append(f"| {tag} | {len(rows)} | {jb:.3f} | {jo:.3f} | {1 - jo / jb:.1%} | {ab:.3f} / {ao:.3f} | "
                         f"{hb:.3f} / {ho:.3f} |"
                         + "".join(f" {np.mean([r['starts'][k]['objective'] for r in rows]):.3f} |" for k in starts))
        for name in (n for n in CAUSAL_NAMES if n in s):
            lines += ["", f"| condition | cases | J base | J {CAUSAL_LABEL[name]} | 1 - J / J_base | approach IAE | "
                      "hold IAE |", "|---|---|---|---|---|---|---|"]
            for tag in tags:
                rows = [r for r in result["cases"] if tag in r["tags"]]
                jb = np.mean([r["base"]["objective"] for r in rows])
                jc = np.mean([r[name]["objective"] for r in rows])
                ac, hc_ = np.mean([r[name]["phase_iae"] for r in rows], axis=0)
                lines.append(f"| {tag} | {len(rows)} | {jb:.3f} | {jc:.3f} | {1 - jc / jb:.1%} | {ac:.3f} | "
                             f"{hc_:.3f} |")
    return "\n".join(lines) + "\n"


def plot(result: dict[str, Any], path: Path) -> None:
    """J of the base and of the bound on every case, grouped by condition and sorted by
    the base's J within each (log scale): the gap is each case's headroom."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["cases"]

    def condition(row: dict[str, Any]) -> str:
        return row["tags"][0] if row["tags"] else ""

    fig, ax = plt.subplots(figsize=(10.5, 3.6), constrained_layout=True)
    x = 0
    for g in dict.fromkeys(map(condition, rows)):
        mine = sorted((r for r in rows if condition(r) == g), key=lambda r: r["base"]["objective"])
        xs = np.arange(x, x + len(mine))
        base = np.array([r["base"]["objective"] for r in mine])
        bound = np.array([r["bound"]["objective"] for r in mine])
        ax.vlines(xs, bound, base, color="0.75", lw=0.8)
        ax.plot(xs, base, "o", color="C0", ms=3, label=result["base"] if x == 0 else None)
        ax.plot(xs, bound, "v", color="C3", ms=3, label="hindsight bound" if x == 0 else None)
        for name, (marker, color) in zip(CAUSAL_NAMES, [("x", "C2"), ("+", "C1")]):
            if all(name in r for r in mine):
                j = np.array([r[name]["objective"] for r in mine])
                ax.plot(xs, j, marker, color=color, ms=4, label=CAUSAL_LABEL[name] if x == 0 else None)
        for k, color in zip(result.get("starts", []), ["C4", "C5", "C6"]):
            j = np.array([r["starts"][k]["objective"] for r in mine])
            ax.plot(xs, j, "_", color=color, ms=6, label=f"MPC base {k}" if x == 0 else None)
        if g:
            ax.text(x + len(mine) / 2 - 0.5, 1.02, g, transform=ax.get_xaxis_transform(), ha="center", fontsize=8)
            ax.axvline(x + len(mine) - 0.5, color="0.85", lw=0.6)
        x += len(mine)
    ax.set_yscale("log")
    ax.set_xticks([])
    ax.set_xlabel("test cases (by condition, sorted by the base's J)", fontsize=8)
    ax.set_ylabel("J (lower is better)", fontsize=8)
    ax.set_title(f"{result['env_id']} on {result['suite']}: J per case against the hindsight bound", fontsize=9,
                 pad=14)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.grid(True, axis="y", which="both", lw=0.3, alpha=0.5)
    fig.savefig(path, dpi=130)
    plt.close(fig)
