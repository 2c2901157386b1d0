"""The IAE-TV plane of a validation suite: the classical frontier against learned runs.

    python -m training.tune_classical --env AUVDepth-v1 --controller ct-aftc --suite depth-val-v2 \\
        --trials 150 --tv-budget 1.25 --storage runs/frontier/ct-aftc-tv1.25.journal   # one frontier point
    python -m training.frontier --suite depth-val-v2 --base ct-aftc-tuned \\
        --frontier runs/frontier/ct-aftc-tv*.journal --variants runs/variants.json --out runs/frontier.png

Each ``--frontier`` journal is a ``tune_classical --tv-budget`` study: its best
feasible trial is one point of the frontier (the lowest mean IAE the controller's
gains reach within that TV budget). ``--variants`` is the JSON ``training.variants``
writes (learned runs scored on the same suite); ``--points`` adds labelled
``label=iae_change,tv_change`` points (e.g. the two-phase schedule of
``training.headroom``). Axes are relative to ``--base`` alone on the suite.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from auv_gym.suite import load_suite
from training.evaluation.policies import ClassicalPolicy
from training.evaluation.rollout import suite_means


def frontier_points(journals: list[Path]) -> list[tuple[float, float, str]]:
    """(mean IAE, mean TV, study name) of the best feasible trial of each study."""
    import optuna

    from training.tuning.classical import best_feasible

    out = []
    for path in journals:
        storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(path)))
        for summary in optuna.get_all_study_summaries(storage):
            study = optuna.load_study(study_name=summary.study_name, storage=storage)
            best = best_feasible(study)
            if best is not None:
                s = best.user_attrs["scores"]
                out.append((s["iae"] + s["iae_yaw"], s["total_variation"], f"{summary.study_name}: {len(study.trials)}"))
    return sorted(out, key=lambda p: p[1])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.frontier", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--suite", default="depth-val-v2")
    p.add_argument("--base", default="ct-aftc-tuned")
    p.add_argument("--frontier", nargs="*", type=Path, default=[])
    p.add_argument("--variants", type=Path, default=None)
    p.add_argument("--points", nargs="*", default=[], metavar="LABEL=DIAE,DTV")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    suite = load_suite(args.suite)
    base = suite_means(ClassicalPolicy(args.base), suite, None)
    fig, ax = plt.subplots(figsize=(7, 5), dpi=120)
    front = frontier_points(args.frontier)
    if front:
        xs = [100 * (tv / base["total_variation"] - 1) for _, tv, _ in front]
        ys = [100 * (iae / base["tracking"] - 1) for iae, _, _ in front]
        trials = sorted({name.rsplit(": ", 1)[1] for *_, name in front})
        ax.plot(xs, ys, "k:o", label=f"classical frontier: gains tuned within a TV budget ({'/'.join(trials)} trials)")
    if args.variants:
        rows = [r for r in json.loads(args.variants.read_text()) if r["suite"] == suite.name]
        for algo, marker in (("ppo", "s"), ("sac", "^"), ("tqc", "v")):
            mine = [r for r in rows if r["algo"] == algo]
            if mine:
                ax.scatter([100 * r["tv_change"] for r in mine], [100 * r["iae_change"] for r in mine],
                           marker=marker, alpha=0.7, label=f"learned runs ({algo.upper()})")
    for item in args.points:
        label, _, values = item.partition("=")
        d_iae, d_tv = (float(v) for v in values.split(","))
        ax.scatter([100 * d_tv], [100 * d_iae], marker="*", s=160, label=label)
    ax.scatter([0], [0], marker="D", color="red", s=60, zorder=5, label=f"{args.base} (the base)")
    ax.axhline(-20, color="grey", ls="--", lw=1)
    ax.text(ax.get_xlim()[0], -20, " target: -20 % IAE at no more TV", va="bottom", color="grey", fontsize=8)
    ax.axvline(0, color="grey", lw=0.5)
    ax.set_xlabel(f"mean TV change vs {args.base} [%]")
    ax.set_ylabel(f"mean IAE change vs {args.base} [%]")
    ax.set_title(f"{suite.name}: learned runs against the classical IAE-TV frontier")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
