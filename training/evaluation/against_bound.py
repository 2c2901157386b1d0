"""Results read against a ``training.bound`` report of the same suite: per case, and as
the share of the headroom each controller closes, (J_base - J) / (J_base - J_ref) on the
means of the cases the report holds, where J_base is the strongest classical
controller's (the bound's base) and the reference the hindsight bound or the causal
oracle. Neither reference is a baseline: both know the true plant, the bound also the
future.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.suite import Suite

REFERENCES = {"bound": "hindsight bound", "causal": "causal oracle"}
"""The references a ``training.bound`` row may hold, by key."""


def references_of(path: Path | None, suite: Suite) -> dict[int, dict[str, float]]:
    """Per case seed, the J of the bound's base (``"base"``) and of each reference
    (:data:`REFERENCES`) a ``training.bound`` report of ``suite`` holds; {} without one."""
    if path is None:
        return {}
    data = json.loads(Path(path).read_text())
    if data.get("suite") != suite.name or data.get("checksum") not in (None, suite.checksum):
        raise SystemExit(f"{path} bounds {data.get('suite')!r}, not {suite.name!r} (or another version of it)")
    return {int(r["seed"]): {k: float(r[k]["objective"]) for k in ("base", *REFERENCES) if k in r}
            for r in data["cases"]}


def shares(j: dict[str, np.ndarray], seeds: list[int], refs: dict[int, dict[str, float]]) -> dict[str, Any]:
    """Per reference: the cases it holds, the mean J of the base and of the reference on
    them, and per controller (``j``: J per case, in ``seeds`` order) its mean J there, the
    share of the headroom it closes and the cases where it ends below the reference."""
    out: dict[str, Any] = {}
    for ref in REFERENCES:
        idx = [i for i, s in enumerate(seeds) if ref in refs.get(s, {})]
        if not idx:
            continue
        jr = np.array([refs[seeds[i]][ref] for i in idx])
        jb = np.array([refs[seeds[i]]["base"] for i in idx])
        gap = jb.mean() - jr.mean()
        out[ref] = {"cases": len(idx), "base": float(jb.mean()), "reference": float(jr.mean()),
                    "headroom": float(gap / jb.mean()),
                    "controllers": {name: {"objective": float(v[idx].mean()),
                                           "share": float((jb.mean() - v[idx].mean()) / gap) if gap > 0 else None,
                                           "below": int((v[idx] < jr - 1e-9 * np.maximum(1.0, jr)).sum())}
                                    for name, v in j.items()}}
    return out


def markdown(result: dict[str, Any], base: str | None = None) -> list[str]:
    """The report's lines for :func:`shares`' ``result``."""
    lines: list[str] = []
    for ref, r in result.items():
        lines += ["", f"### Against the {REFERENCES[ref]}", "",
                  f"On the {r['cases']} cases the bound report holds: the strongest classical controller"
                  f"{f' ({base})' if base else ''} {r['base']:.3f}, the {REFERENCES[ref]} {r['reference']:.3f} "
                  f"(headroom {r['headroom']:.1%}). Share closed = (J_base - J) / (J_base - J_{ref}) on the means; "
                  f"negative: worse than the base. Not a baseline: it knows the true plant"
                  + (" and the future." if ref == "bound" else "."), "",
                  "| controller | mean J | share of the headroom closed | cases below it |", "|---|---|---|---|"]
        for name, c in r["controllers"].items():
            share = "-" if c["share"] is None else f"{c['share']:.0%}"
            lines.append(f"| {name} | {c['objective']:.3f} | {share} | {c['below']} |")
    return lines


def plot(path: Path, j: dict[str, np.ndarray], seeds: list[int], refs: dict[int, dict[str, float]],
         title: str) -> None:
    """Each controller's J per case against the hindsight bound and the causal oracle,
    the cases sorted by the bound's J (log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    idx = [i for i, s in enumerate(seeds) if "bound" in refs.get(s, {})]
    order = sorted(idx, key=lambda i: refs[seeds[i]]["bound"])
    x = np.arange(len(order))
    fig, ax = plt.subplots(figsize=(9, 3.8), constrained_layout=True)
    for k, (name, v) in enumerate(j.items()):
        ax.plot(x, v[order], ".", ms=3, color=f"C{k % 10}", label=name)
    for ref, style in (("bound", "k-"), ("causal", "k--")):
        if all(ref in refs[seeds[i]] for i in order):
            ax.plot(x, [refs[seeds[i]][ref] for i in order], style, lw=1.0, label=REFERENCES[ref] + " (not a baseline)")
    ax.set_yscale("log")
    ax.set_xticks([])
    ax.set_xlabel("cases, sorted by the hindsight bound's J", fontsize=8)
    ax.set_ylabel("J (lower is better)", fontsize=8)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, ncol=3, loc="upper left")
    ax.grid(True, axis="y", which="both", lw=0.3, alpha=0.5)
    fig.savefig(path, dpi=130)
    plt.close(fig)
