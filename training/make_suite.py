"""Generate a benchmark suite of explicit cases from the documented randomized
ranges: ``python -m training.make_suite --name depth-test-v1 --seed 2000000 --cases 40``.

The ranges are read from ``auv_gym.default_config("AUVDepth-v0", "randomized")``,
so the cases follow the same distribution as training episodes, but every draw is
written out so the suite does not depend on any RNG implementation.

A ``-v2`` env makes a v3 condition suite: ``--cases`` per condition of
``auv_gym.conditions``, each case tagged with its condition and pinning every process
on or off (``python -m training.make_suite --env AUVDepth-v2 --name depth-val-v3
--seed 11000000 --cases 8``); ``--transient`` makes the large-offset suite instead. The
processes' realizations (event times, sea states, sensor noise) come from the case's
seed through the core's streams.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

import auv_gym
from auv_gym import registry
from auv_gym.conditions import CONDITIONS, condition_config
from auv_gym.suite import SUITE_FORMAT_VERSION, SUITES_DIR, cases_checksum
from training import atomic

RIGID = {"mass", "iy"}


def draw_case(rng: np.random.Generator, cfg: dict[str, Any], case_id: str, seed: int) -> dict[str, Any]:
    u = cfg["uncertainty"]
    scale = {
        name: float(rng.uniform(1 - (u["rigid_range"] if name in RIGID else u["hydro_range"]),
                                1 + (u["rigid_range"] if name in RIGID else u["hydro_range"])))
        for name in u["scale"]
    }
    dz = cfg["dead_zone"]
    lo, hi = dz["scale_range"]
    b_minus = [float(b * rng.uniform(lo, hi)) for b in dz["b_minus"]]
    b_plus = [float(b * rng.uniform(lo, hi)) for b in dz["b_plus"]]
    d = cfg["disturbance"]
    amplitude = [float(a * rng.uniform(*d["amplitude_scale_range"])) for a in d["amplitude"]]
    frequency = float(d["frequency"] * rng.uniform(*d["frequency_scale_range"]))
    phase = [float(rng.uniform(0, 2 * math.pi)) for _ in range(3)]
    i = cfg["initial"]
    initial = {
        "randomize": False,
        "depth_offset": float(rng.uniform(-i["depth_offset_range"], i["depth_offset_range"])),
        "pitch": float(rng.uniform(-i["pitch_range"], i["pitch_range"])),
        "surge": float(rng.uniform(*i["surge_range"])),
        "heave": float(rng.uniform(-i["heave_range"], i["heave_range"])),
        "pitch_rate": float(rng.uniform(-i["pitch_rate_range"], i["pitch_rate_range"])),
    }
    r = cfg["reference"]
    segments = math.ceil(cfg["episode_time"] / r["step_interval"]) + 1
    targets = [r["depth"]] + [float(r["depth"] + rng.uniform(-r["step_range"], r["step_range"])) for _ in range(segments)]
    return {
        "id": case_id,
        "scenario": "randomized",
        "seed": seed,
        "config": {
            "uncertainty": {"randomize": False, "scale": scale},
            "dead_zone": {"randomize": False, "b_minus": b_minus, "b_plus": b_plus},
            "disturbance": {"randomize": False, "kind": d["kind"], "amplitude": amplitude, "frequency": frequency,
                            "phase": phase},
            "initial": initial,
            "reference": {"profile": "steps", "targets": targets},
        },
    }


def _version(name: str) -> int:
    """The suite version its name ends with (``depth-val-v2`` -> 2)."""
    tail = name.rsplit("-v", 1)[-1]
    return int(tail) if tail.isdigit() else 1


def _generator(env_id: str, name: str, seed: int, n: int, with_paper: bool) -> str:
    env = "" if env_id == "AUVDepth-v0" else f" --env {env_id}"
    return f"python -m training.make_suite{env} --name {name} --seed {seed} --cases {n}" + ("" if with_paper else " --no-paper")


def make_rov_suite(name: str, seed: int, n: int, env_id: str = "ROVPositioning-v0", with_paper: bool = True) -> dict[str, Any]:
    """Paper B's two cases (optional) plus ``n`` episodes of the env's default scenario.
    ROV cases are seeds of that scenario (stable while the Rust streams are), not
    explicit draws."""
    scenario = registry.spec(env_id).default_scenario
    cases: list[dict[str, Any]] = []
    if with_paper:
        cases += [
            {"id": "paper-b-case1", "scenario": "case1", "seed": seed, "config": {}, "tags": ["paper"]},
            {"id": "paper-b-case2", "scenario": "case2", "seed": seed, "config": {}, "tags": ["paper"]},
        ]
    cases += [{"id": f"{name}-{k:03d}", "scenario": scenario, "seed": seed + 1 + k, "config": {}} for k in range(n)]
    papers = "Paper B's Cases 1 and 2 plus " if with_paper else ""
    return {
        "format_version": SUITE_FORMAT_VERSION,
        "name": name,
        "version": _version(name),
        "env_id": env_id,
        "description": f"{papers}{n} {scenario} episodes of {env_id} with seeds from {seed + 1}",
        "generator": _generator(env_id, name, seed, n, with_paper),
        "checksum": cases_checksum(cases),
        "cases": cases,
    }


def make_suite(name: str, seed: int, n: int, with_paper: bool, env_id: str = "AUVDepth-v0") -> dict[str, Any]:
    scenario = registry.spec(env_id).default_scenario
    cfg = auv_gym.default_config(env_id, scenario)
    rng = np.random.default_rng(seed)
    cases = []
    if with_paper:
        cases.append({"id": "paper-a", "scenario": "paper", "seed": seed, "config": {}, "tags": ["paper"]})
    cases += [dict(draw_case(rng, cfg, f"{name}-{k:03d}", seed + 1 + k), scenario=scenario) for k in range(n)]
    return {
        "format_version": SUITE_FORMAT_VERSION,
        "name": name,
        "version": _version(name),
        "env_id": env_id,
        "description": f"{n} cases drawn from the {env_id} {scenario} ranges with numpy seed {seed}"
        + (", plus Paper A's case" if with_paper else ""),
        "generator": _generator(env_id, name, seed, n, with_paper),
        "checksum": cases_checksum(cases),
        "cases": cases,
    }


# The transient suite: the nominal condition started as far from the reference as the
# v2 suites are (the -v1 benchmark's initial ranges), reported apart.
_TRANSIENT_INITIAL = {"AUVDepth-v2": {"depth_offset_range": 3.0},
                      "ROVPositioning-v2": {"pose_range": [0.5, 0.5, 0.5, 0.3]}}


def make_condition_suite(name: str, seed: int, n: int, env_id: str, transient: bool = False) -> dict[str, Any]:
    """``n`` cases per v3 condition of ``env_id`` (a -v2 env), each tagged with its
    condition and pinning every process on or off (:mod:`auv_gym.conditions`; the process
    parameters are the env's defaults, which its version pins, and the realizations come
    from the case's seed); ``transient``: ``n`` nominal cases from the large initial
    offsets instead."""
    scenario = registry.spec(env_id).default_scenario
    cfg = auv_gym.default_config(env_id, scenario)
    if transient:
        cfg["initial"].update(_TRANSIENT_INITIAL[env_id])
    rng = np.random.default_rng(seed)
    conditions = ("transient",) if transient else tuple(CONDITIONS)
    cases = []
    for c, condition in enumerate(conditions):
        flags = condition_config(env_id, "nominal" if transient else condition)
        for k in range(n):
            case_seed = seed + 1 + c * n + k
            case_id = f"{name}-{condition}-{k:03d}"
            if env_id.startswith("ROVPositioning"):
                extra = {"initial": dict(_TRANSIENT_INITIAL[env_id])} if transient else {}
                case = {"id": case_id, "scenario": scenario, "seed": case_seed, "config": {**extra, **flags}}
            else:
                case = draw_case(rng, cfg, case_id, case_seed)
                case = {**case, "scenario": scenario, "config": {**case["config"], **flags}}
            cases.append({**case, "tags": [condition]})
    what = "nominal cases from the large initial offsets" if transient else f"cases per condition ({', '.join(conditions)})"
    return {
        "format_version": SUITE_FORMAT_VERSION,
        "name": name,
        "version": _version(name),
        "env_id": env_id,
        "description": f"{n} {what} of {env_id}'s {scenario} scenario, seeds from {seed + 1}; "
        f"`{name}:CONDITION` selects one condition",
        "generator": f"python -m training.make_suite --env {env_id} --name {name} --seed {seed} --cases {n}"
        + (" --transient" if transient else ""),
        "checksum": cases_checksum(cases),
        "cases": cases,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.make_suite", description=__doc__)
    p.add_argument("--env", default="AUVDepth-v0",
                   choices=["AUVDepth-v0", "ROVPositioning-v0", "AUVDepth-v1", "ROVPositioning-v1", *_TRANSIENT_INITIAL],
                   help="a -v2 env makes a v3 condition suite: --cases per condition, each tagged")
    p.add_argument("--name", required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--cases", type=int, default=40)
    p.add_argument("--no-paper", action="store_true", help="leave the paper cases out")
    p.add_argument("--transient", action="store_true",
                   help="-v2 envs: the nominal condition from the large initial offsets (the transient suite)")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    if args.env in _TRANSIENT_INITIAL:
        suite = make_condition_suite(args.name, args.seed, args.cases, args.env, args.transient)
    elif args.env.startswith("ROVPositioning"):
        suite = make_rov_suite(args.name, args.seed, args.cases, args.env, not args.no_paper)
    else:
        suite = make_suite(args.name, args.seed, args.cases, not args.no_paper, args.env)
    out = args.out or SUITES_DIR / f"{args.name}.json"
    atomic.write_text(out, json.dumps(suite, indent=1) + "\n")
    print(f"wrote {out} ({len(suite['cases'])} cases, checksum {suite['checksum'][:12]})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
