"""Severity curves: each realistic condition at increasing strengths, J against strength
per classical controller, on the same cases of a suite (issue 24's robustness picture,
reaching past the defaults).

    python -m training.severity --suite depth-val-v2 --controllers ct-aftc-dzc-tuned,ct-tuned \\
        --out runs/severity/depth

Strength s scales the condition's default magnitudes (s = 1 is the defaults, 0 would be
none): the actuator lag's time constants; the sensors' noise, bias and bias drift and
their delays (at most 1 s); a payload's weight or mass range; a thruster fault's stuck
thrust and its loss of effectiveness (1 - effectiveness, at most 1); the waves'
significant height; the current's velocities. Times, rates and filters stay at their
defaults. Writes ``OUT.md`` (J and success per strength), ``OUT.json`` (every row, with
J's paired change against the controller without any condition and its 95 % interval)
and ``OUT.png`` (one panel per condition; ``--reward-kind tracking-v2`` scores with the attitude, J against s on a log axis (J too where it
spans more than a factor of 4), a line per controller; hollow markers where fewer than
half the cases succeed).
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

import auv_gym
from auv_gym.suite import load_suite
from training.analysis.conditions import evaluate
from training.atomic import write_text

STRENGTHS = (0.25, 0.5, 1.0, 2.0, 4.0)


def _times(v: Any, s: float) -> Any:
    return np.multiply(v, s).tolist()


def _loss(e: Any, s: float) -> Any:
    # An effectiveness e loses 1 - e; the loss scales, at most to a dead thruster.
    return (1.0 - np.minimum(1.0, s * (1.0 - np.asarray(e, float)))).tolist()


def _delay(v: Any, s: float) -> Any:
    return np.minimum(1.0, np.multiply(v, s)).tolist()


# condition name (as training.conditions names it) -> its section and how a strength scales each key
SCALED: dict[str, tuple[str, dict[str, Callable[[Any, float], Any]]]] = {
    "actuator lag": ("actuator_dynamics", {"time_constant": _times}),
    "sensing": ("sensing", {"noise_std": _times, "bias_std": _times, "bias_drift": _times, "delay": _delay}),
    "payload": ("events.payload", {"weight_range": _times, "mass_range": _times}),
    "thruster fault": ("events.thruster_fault", {"stuck_range": _times, "effectiveness_range": _loss}),
    "waves": ("sea.waves", {"significant_height_range": _times}),
    "current": ("sea.current", {"initial_range": _times, "final_range": _times}),
}


def condition_at(env_id: str, condition: str, strength: float) -> dict[str, Any]:
    """``gym.make`` keywords of ``condition`` switched on at ``strength`` x its defaults."""
    path, keys = SCALED[condition]
    section = auv_gym.default_config(env_id)
    for part in path.split("."):
        section = section[part]
    section = copy.deepcopy(section)
    for key, scale in keys.items():
        if key in section and section[key] is not None:
            section[key] = scale(section[key], strength)
    section["enabled"] = True
    kwargs: dict[str, Any] = section
    for part in reversed(path.split(".")):
        kwargs = {part: kwargs}
    return kwargs


def conditions_of(env_id: str) -> list[str]:
    """The conditions of ``SCALED`` that the env's config offers."""
    cfg = auv_gym.default_config(env_id)
    out = []
    for name, (path, _) in SCALED.items():
        node: Any = cfg
        for part in path.split("."):
            node = node.get(part) if isinstance(node, dict) else None
        if isinstance(node, dict) and "enabled" in node:
            out.append(name)
    return out


def severity(suite_name: str, controllers: list[str], strengths: tuple[float, ...], cases: int | None,
             only: list[str] | None = None, reward_kind: str | None = None) -> list[dict[str, Any]]:
    """Rows of :func:`training.analysis.conditions.evaluate` (nominal first per controller),
    each with its ``condition`` and ``strength`` (0 for nominal); ``reward_kind`` scores
    every case under that objective instead of the suite's."""
    env_id = load_suite(suite_name).env_id
    names = [c for c in conditions_of(env_id) if only is None or c in only]
    given = {f"{c} x{s:g}": condition_at(env_id, c, s) for c in names for s in strengths}
    rows = evaluate(suite_name, controllers, cases, given=given, only_given=True, reward_kind=reward_kind)
    for r in rows:
        label = r["condition"]
        if label == "nominal":
            r["strength"] = 0.0
        else:
            name, _, factor = label.rpartition(" x")
            r["condition"], r["strength"] = name, float(factor)
    return rows


def markdown(suite_name: str, rows: list[dict[str, Any]], strengths: tuple[float, ...],
             reward_kind: str | None = None) -> str:
    head = " | ".join(f"x{s:g}" for s in strengths)
    scored = f", scored under {reward_kind}" if reward_kind else ""
    lines = [f"J (success) of each controller under each condition at strength x its defaults, `{suite_name}` "
             f"({rows[0]['cases']} cases; nominal: no condition{scored}).", "",
             f"| condition | controller | nominal | {head} |", "|---|---|---|" + "---|" * len(strengths)]
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    conditions = list(dict.fromkeys(r["condition"] for r in rows if r["strength"] > 0))
    for c in conditions:
        for name in controllers:
            nominal = next(r for r in rows if r["controller"] == name and r["strength"] == 0)
            cells = [f"{nominal['objective']:.3f} ({nominal['success']:.2f})"]
            for s in strengths:
                r = next(r for r in rows if r["controller"] == name and r["condition"] == c and r["strength"] == s)
                cells.append(f"{r['objective']:.3f} ({r['success']:.2f})")
            lines.append(f"| {c} | {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot(rows: list[dict[str, Any]], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    conditions = list(dict.fromkeys(r["condition"] for r in rows if r["strength"] > 0))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    cols = min(3, len(conditions))
    fig, axes = plt.subplots((len(conditions) + cols - 1) // cols, cols, figsize=(4.2 * cols, 3.2 * ((len(conditions) + cols - 1) // cols)),
                             squeeze=False, constrained_layout=True)
    for ax, c in zip(axes.flat, conditions):
        for k, name in enumerate(controllers):
            mine = sorted((r for r in rows if r["controller"] == name and r["condition"] == c), key=lambda r: r["strength"])
            s = np.array([r["strength"] for r in mine])
            j = np.array([r["objective"] for r in mine])
            ok = np.array([r["success"] >= 0.5 for r in mine])
            color = f"C{k}"
            ax.plot(s, j, color=color, lw=1.2, label=name)
            ax.plot(s[ok], j[ok], "o", color=color, ms=4)
            ax.plot(s[~ok], j[~ok], "o", mfc="none", color=color, ms=5)
            nominal = next(r for r in rows if r["controller"] == name and r["strength"] == 0)
            ax.axhline(nominal["objective"], color=color, lw=0.6, ls=":")
        ax.set_xscale("log", base=2)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        values = [r["objective"] for r in rows if r["condition"] in (c, "nominal")]
        if max(values) > 4 * min(values):  # a log axis where J spans more than a factor of 4
            ax.set_yscale("log")
            ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:g}" if f"{v:g}"[0] in "25" else ""))
        ax.set_title(c, fontsize=9)
        ax.set_xlabel("strength (x defaults)", fontsize=8)
        ax.set_ylabel("validation mean J", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
    for ax in list(axes.flat)[len(conditions):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(f"{title} (dotted: no condition; hollow: under half the cases succeed)", fontsize=9)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.severity", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--suite", required=True, help="a validation suite (name or path)")
    p.add_argument("--controllers", required=True, help="comma-separated classical controllers")
    p.add_argument("--strengths", default=",".join(f"{s:g}" for s in STRENGTHS),
                   help="comma-separated multiples of the defaults (default: %(default)s)")
    p.add_argument("--conditions", default=None, help="comma-separated subset (default: every one the env has)")
    p.add_argument("--cases", type=int, default=None, help="only the suite's first N cases")
    p.add_argument("--reward-kind", choices=("tracking-v1", "tracking-v2"), default=None,
                   help="score every case under this objective (tracking-v2: with the attitude) instead of the suite's")
    p.add_argument("--out", type=Path, required=True, help="OUT.md, OUT.json and OUT.png")
    args = p.parse_args(argv)
    try:
        strengths = tuple(float(s) for s in args.strengths.split(",") if s)
    except ValueError:
        p.error(f"--strengths must be numbers, got {args.strengths!r}")
    if not strengths or any(not np.isfinite(s) or s <= 0 for s in strengths):
        p.error(f"--strengths must be positive, got {args.strengths!r}")
    only = [c.strip() for c in args.conditions.split(",")] if args.conditions else None
    unknown = sorted(set(only or ()) - set(SCALED))
    if unknown:
        p.error(f"unknown condition {unknown[0]!r}; known: {sorted(SCALED)}")
    rows = severity(args.suite, [c for c in args.controllers.split(",") if c], strengths, args.cases, only,
                    args.reward_kind)
    table = markdown(args.suite, rows, strengths, args.reward_kind)
    sys.stdout.write(table)
    out = args.out.with_suffix("")
    out.parent.mkdir(parents=True, exist_ok=True)
    write_text(out.with_suffix(".md"), table)
    write_text(out.with_suffix(".json"), json.dumps(rows, indent=1))
    scored = f" ({args.reward_kind})" if args.reward_kind else ""
    plot(rows, out.with_suffix(".png"), f"{args.suite}{scored}: J against the strength of each condition")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
