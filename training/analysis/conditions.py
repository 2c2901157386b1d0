"""Classical controllers under each realistic condition, alone and all together, on the
same cases of a suite: the robustness table of the conditions the core simulates
(actuator lag, sensing, each event, the waves and the current), every one at its defaults.

    python -m training.conditions --suite depth-val-v2 --controllers ct-aftc-tuned,ct-aftc-dzc-tuned \\
        --out runs/conditions/depth.md

``--sensing-channels`` adds each state channel's default sensor alone, the others exact.
``--condition NAME=JSON`` (repeatable) adds a row of your own, the JSON being
``gym.make`` keywords; with ``--only-given`` the defaults' rows are left out (nominal
stays), e.g. a severity probe:

    python -m training.conditions --suite rov-val-v2 --controllers afsmc-tuned --only-given \
        --condition 'current 0.6={"sea": {"current": {"enabled": true, "final_range": [[0.6, 0.6], [0, 0], [0, 0]]}}}'

``--reward-kind tracking-v2`` scores every case on the objective with the attitude (and
its success criterion with the attitude limit). Each row is a controller under one
condition: the suite means of J (the benchmark's objective), IAE, TV and success, the
worst case's largest |attitude| (the AUV's pitch), and J's paired change against the same controller
without any condition (mean over cases, with its 95 % bootstrap interval). The presets
were tuned without these conditions, so this measures how the tuned designs degrade,
not how well a design for them can do.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

import auv_gym
from auv_gym.suite import load_suite
from training.atomic import emit_report
from training.evaluation.policies import ClassicalPolicy
from training.evaluation.rollout import case_metrics, run_case
from training.evaluation.stats import paired_difference

METRICS = ("objective", "iae", "total_variation", "success", "max_attitude")


def conditions_of(env_id: str) -> dict[str, dict[str, Any]]:
    """Each condition the env's config offers, as ``gym.make`` keywords (its defaults,
    switched on), then all of them together; ``nominal`` is none."""
    cfg = auv_gym.default_config(env_id)
    each: dict[str, dict[str, Any]] = {}
    if "actuator_dynamics" in cfg:
        each["actuator lag"] = {"actuator_dynamics": {"enabled": True}}
    if "sensing" in cfg:
        each["sensing"] = {"sensing": {"enabled": True}}
    for name in cfg.get("events", {}):
        each[name.replace("_", " ")] = {"events": {name: {"enabled": True}}}
    for name, part in cfg.get("sea", {}).items():
        if isinstance(part, dict) and "enabled" in part:
            each[name] = {"sea": {name: {"enabled": True}}}
    everything: dict[str, Any] = {}
    for kwargs in each.values():
        for key, section in kwargs.items():
            everything[key] = {**everything.get(key, {}), **section}
    return {"nominal": {}, **each, "all": everything}


SENSING_KEYS = ("noise_std", "bias_std", "bias_drift", "delay", "sample_period", "filter_time_constant")


def sensing_channels(env_id: str) -> dict[str, dict[str, Any]]:
    """Each state channel's default sensor alone, every other channel measured exactly
    (no noise, bias, delay, hold or filter): which sensor costs what."""
    default = auv_gym.default_config(env_id)["sensing"]
    n = len(default["noise_std"])
    out = {}
    for i in range(n):
        section = {k: [default[k][j] if j == i else 0.0 for j in range(n)] for k in SENSING_KEYS}
        out[f"sensing, channel {i} alone"] = {"sensing": {"enabled": True, **section}}
    return out


def evaluate(suite_name: str, controllers: list[str], cases: int | None,
             channels: bool = False, given: dict[str, dict[str, Any]] | None = None,
             only_given: bool = False, reward_kind: str | None = None) -> list[dict[str, Any]]:
    """One row per controller and condition (see the module docstring); ``channels``
    adds a row per sensing channel alone, ``given`` rows of its own (name: ``gym.make``
    keywords); ``only_given`` keeps of the defaults only ``nominal``; ``reward_kind``
    scores (and pays) every case under that objective instead of its own."""
    suite = load_suite(suite_name)
    chosen = suite.cases[:cases]
    if reward_kind is not None:
        chosen = [dataclasses.replace(c, config={**c.config, "reward": {**c.config.get("reward", {}), "kind": reward_kind}})
                  for c in chosen]
    conditions = {"nominal": {}} if only_given else conditions_of(suite.env_id)
    if channels:
        conditions = {**conditions, **sensing_channels(suite.env_id)}
    conditions = {**conditions, **(given or {})}
    rows = []
    for name in controllers:
        nominal_j: np.ndarray | None = None
        for condition, kwargs in conditions.items():
            per_case = [case_metrics(run_case(ClassicalPolicy(name, **kwargs), c, suite.env_id)) for c in chosen]
            values = {k: np.array([m[k] for m in per_case], float) for k in METRICS}
            if nominal_j is None:
                nominal_j = values["objective"]
            change, lo, hi = paired_difference(values["objective"], nominal_j)
            rows.append({"controller": name, "condition": condition, "cases": len(chosen),
                         **{k: float(v.mean()) for k, v in values.items()},
                         "max_attitude_worst": float(values["max_attitude"].max()),
                         "j_change": change, "j_change_ci": [lo, hi]})
    return rows


def markdown(suite_name: str, rows: list[dict[str, Any]], reward_kind: str | None = None) -> str:
    scored = f", scored under {reward_kind}" if reward_kind else ""
    lines = [f"Classical controllers under each condition at its defaults, `{suite_name}` "
             f"({rows[0]['cases']} cases; presets tuned without the conditions{scored}).", "",
             "| controller | condition | J | ΔJ vs nominal [95 % CI] | IAE | TV | success | max abs attitude [rad] |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lo, hi = r["j_change_ci"]
        lines.append(f"| {r['controller']} | {r['condition']} | {r['objective']:.3f} | "
                     f"{r['j_change']:+.3f} [{lo:+.3f}, {hi:+.3f}] | {r['iae']:.3f} | "
                     f"{r['total_variation']:.0f} | {r['success']:.2f} | {r['max_attitude_worst']:.3f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.conditions", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--suite", required=True, help="a validation suite (name or path)")
    p.add_argument("--controllers", required=True, help="comma-separated classical controllers")
    p.add_argument("--cases", type=int, default=None, help="only the suite's first N cases")
    p.add_argument("--out", type=Path, default=None, help="write the table here (and the rows as .json beside it)")
    p.add_argument("--sensing-channels", action="store_true",
                   help="also each state channel's default sensor alone (the channel order of the config's sensing)")
    p.add_argument("--condition", action="append", default=[], metavar="NAME=JSON",
                   help="a row of your own: NAME, then gym.make keywords as a JSON object (repeatable)")
    p.add_argument("--only-given", action="store_true",
                   help="leave out the default conditions' rows (nominal stays)")
    p.add_argument("--reward-kind", choices=("tracking-v1", "tracking-v2"), default=None,
                   help="score every case under this objective (tracking-v2: with the attitude) instead of the suite's")
    args = p.parse_args(argv)
    given = {}
    for item in args.condition:
        name, sep, text = item.partition("=")
        try:
            kwargs = json.loads(text)
        except json.JSONDecodeError as e:
            p.error(f"--condition {name!r}: not JSON ({e})")
        if not sep or not name or not isinstance(kwargs, dict):
            p.error(f"--condition must be NAME=JSON-object, got {item!r}")
        given[name] = kwargs
    rows = evaluate(args.suite, [c for c in args.controllers.split(",") if c], args.cases, args.sensing_channels,
                    given, args.only_given, args.reward_kind)
    emit_report(args.out, markdown(args.suite, rows, args.reward_kind), rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
