"""The hindsight bound of every case of a suite: how low J could go, and so how much
headroom the strongest classical controller leaves.

    python -m training.bound --env AUVDepth-v2 --suite depth-test-v3 --out runs/bound/AUVDepth-v2.md

For each case the sampling planner of ``auv_core::plan`` runs the whole episode on
exact clones of the case's env: it knows the true plant and dead zone, the episode's
disturbance, sea and event draws, and the noise-free state (everything the env will
draw). It plans

- a **residual** on the strongest classical controller (``--base``), starting from a
  zero residual, so the bound starts where the baseline ends;
- with ``--scratch``, also **from scratch** (the same env without a base controller),
  and keeps the lower J.

Each plan is a receding-horizon run of the planner on exact clones, then (hindsight
only) a whole-episode refinement of the better of that run and the all-zero actions:
windows of the action sequence are perturbed and a change is kept only where the whole
episode's return rises, so the bound is never above the base.

The planned actions are then **replayed** through the Python env and scored by the
benchmark's own metrics, so the bound is an achieved J (an upper bound on the optimum,
never a model's promise); a replay whose return differs from the planner's, by even one
bit, is an error. Per case: H = 1 - J_bound / J_base, and the IAE split into the
approach (the first ``APPROACH_S`` seconds) and the hold.

``--check N`` reruns N stratified cases (spread over the case order, so over every
condition of a v3 suite) at twice the planner's samples: the bound has converged when
the mean J moves by less than 10 % of the mean headroom J_base - J_bound.

The bound is not a baseline and no causal controller can reach it: it knows the future.

``--causal`` also plans each case as the **causal oracle**: the same planner, a residual
on the same base from zero, rolled out on models that know the true plant, dead zone and
state but not the future (``auv_core::plan::causal``: the external force held at its
mean over the latest agent step, the sensors' delay line and bias kept but no noise to
come, no event to come; a thruster fault that has happened stays). It is
receding-horizon only (a whole-episode refinement would use the future), so it can end
above the base; it is replayed and scored like the bound. H_c = 1 - J_causal / J_base is the headroom a controller that knew the vehicle
could close: the reference learning is held to. It is not a baseline either (it knows the
true plant and state). Each candidate is rolled on past the horizon for ``CAUSAL_TAIL``
agent steps of the base alone, so it pays for what it sets up beyond the horizon.

``--mpc`` also plans each case with the **MPC**, the same causal planner on the model
every baseline has (``auv_core::plan::nominal``: the controller's nominal plant and dead
zone at the measured state, no external force or event): a causal baseline, a residual
on the base. With either, the residual bound also refines from the better causal
planner's actions, so it is never above them.

The bound also refines from the episode of every **MPC base** (``--starts``, default the
env's ``EnvSpec.predictive``: ``base_controller="mpc"`` and the tuned MPC presets),
their applied actions replayed as a residual on each one's own base
(``training.analysis.bound_starts``). A tuned MPC over the strongest classical
controller starts the residual bound; one over another base (``"mpc"``: the paper's full
controller) gets a residual bound of its own on that base, and the lower J is kept. So
the bound is never above a causal controller the project ships, on any case.

And every classical controller of the env (its oracle included) runs alone on the case:
where one ends below the planned bound, its base gets a residual bound of its own,
refined from that controller alone, so the bound is never above one of them either.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym import registry
from auv_gym.suite import Case, Suite, load_suite
from training.analysis.bound_report import CAUSAL_LABEL, CAUSAL_NAMES, markdown, plot
from training.analysis.bound_starts import ReplayPolicy, config_of, mpc_start
from training.atomic import emit_report
from training.evaluation.policies import ClassicalPolicy
from training.evaluation.rollout import Trace, case_metrics, run_case
from training.evaluation.stats import bootstrap_ci

STRONGEST = {
    "AUVDepth-v1": "ct-aftc-dzc-tuned",
    "ROVPositioning-v1": "afsmc-tuned",
    "AUVDepth-v2": "ct-realistic-tuned",
    "ROVPositioning-v2": "afsmc-realistic-tuned",
}
"""The strongest classical controller on each env's suites: the lowest J within the
success and attitude limits (RESULTS.md: on the v2 suites `ct-aftc-dzc-tuned`, since
`ct-aftc-tuned`, the lowest IAE, pitches to 49 degrees; on the v3 suites the
pooled-validation choice)."""

DEFAULT_SUITE = {"AUVDepth-v1": "depth-test-v2", "ROVPositioning-v1": "rov-test-v2",
                 "AUVDepth-v2": "depth-test-v3", "ROVPositioning-v2": "rov-test-v3"}

PLANNER: dict[str, Any] = {"horizon": 10, "samples": 16, "iterations": 1, "knot_spacing": 4, "noise": 0.2,
                           "refine_passes": 2, "refine_samples": 8}
"""The default budget (``auv_core::plan::PlannerConfig``'s defaults, spelled out so a
report names them)."""

CAUSAL_TAIL = 10
"""The causal planners' ``tail`` (agent steps of the base alone after each candidate's
horizon), unless the planner settings give one: selected on the validation suites
(BENCHMARKS.md, "The causal oracle and the MPC"). Without one the receding-horizon
planner is myopic: on `depth-val-v3` the causal oracle ended above the base on 3 of 12
cases, 28 % above it on the mean."""

CAUSAL = dict(zip(CAUSAL_NAMES, ("causal", "nominal")))
"""The causal planners ``--causal`` and ``--mpc`` run, and the model each plans on
(``plan_causal_episode``'s ``model``)."""

APPROACH_S = 2.0
"""The approach: the first seconds of an episode, where the vehicle closes its initial
offset (the IAE before it is reported apart from the hold's)."""

NO_BASE = "none"


def causal_planner(planner: dict[str, Any]) -> dict[str, Any]:
    """The causal oracle's settings: the bound's, receding horizon only, with the tail."""
    return {**planner, "refine_passes": 0, "tail": planner.get("tail", CAUSAL_TAIL)}


def plan_case(case: Case, env_id: str, env_kwargs: dict[str, Any], planner: dict[str, Any],
              causal: str | None = None,
              start: np.ndarray | None = None) -> tuple[Trace, float, dict[str, float], np.ndarray]:
    """Plans the case's episode in hindsight (its refinement also started from the
    actions ``start``, if given) or, with ``causal`` (``"causal"``: the causal oracle;
    ``"nominal"``: the MPC), causally, and replays it: the replay's trace, the planner's
    wall time [s], its returns along the way (hindsight: receding horizon, all-zero
    actions, refined) and the actions."""
    env = case.make_env(env_id, **env_kwargs)
    env.reset(seed=case.seed)
    t0 = time.perf_counter()
    core = env.unwrapped._core
    if causal:
        actions, rewards, _ = core.plan_causal_episode(json.dumps(causal_planner(planner)), causal)
        returns = {"receding": float(np.sum(rewards))}
    else:
        actions, rewards, _, (receding, zero, refined) = core.plan_episode(json.dumps(planner), start)
        returns = {"receding": receding, "zero": zero, "refined": refined}
    seconds = time.perf_counter() - t0
    env.close()
    trace = run_case(ReplayPolicy(actions, env_kwargs), case, env_id)
    if len(trace.rewards) != len(rewards) or not np.array_equal(trace.rewards, rewards):
        raise RuntimeError(f"case seed {case.seed}: the replay's return {trace.rewards.sum()!r} is not the "
                           f"planned {float(np.sum(rewards))!r}")
    return trace, seconds, returns, actions


def phase_iae(trace: Trace) -> tuple[float, float]:
    """(approach, hold): the tracking IAE (with the ROV's yaw) before and after APPROACH_S."""
    e = (np.abs(trace.error) + np.abs(trace.yaw_error)) * trace.dt
    early = trace.time <= APPROACH_S
    return float(e[early].sum()), float(e[~early].sum())


def _metrics(trace: Trace) -> dict[str, Any]:
    pm = case_metrics(trace)
    return {"objective": pm["objective"], "iae": pm["iae"], "total_variation": pm["total_variation"],
            "success": pm["success"], "max_attitude": pm["max_attitude"], "phase_iae": phase_iae(trace)}


def bound_case(case: Case, env_id: str, base: str, planner: dict[str, Any], scratch: bool = False,
               causal: tuple[str, ...] = (), starts: tuple[str, ...] = ()) -> dict[str, Any]:
    """The base's J and the bound's (and those of the causal planners ``causal``, of
    :data:`CAUSAL`, and of the MPC bases ``starts``) on one case (see the module
    docstring)."""
    base_trace = run_case(ClassicalPolicy(base), case, env_id)
    row: dict[str, Any] = {"seed": case.seed, "tags": list(case.tags)}
    m = case_metrics(base_trace)
    row["base"] = {"objective": m["objective"], "iae": m["iae"], "total_variation": m["total_variation"],
                   "success": m["success"], "phase_iae": phase_iae(base_trace)}
    variants: dict[str, dict[str, Any]] = {"residual": {"base_controller": base}}
    if scratch:
        variants["scratch"] = {"base_controller": NO_BASE}
    # Per variant, the episodes its refinement may also start from: (return, actions).
    given: dict[str, list[tuple[float, np.ndarray]]] = {k: [] for k in variants}
    seconds = 0.0

    def planned(kwargs: dict[str, Any], causal_model: str | None, start: np.ndarray | None = None) -> dict[str, Any]:
        nonlocal seconds
        trace, s, returns, actions = plan_case(case, env_id, kwargs, planner, causal_model, start)
        seconds += s
        return {**_metrics(trace), "returns": returns, "seconds": s, "actions": actions}

    for name in causal:
        # First, so that the residual bound also refines from the causal planners'
        # actions: a bound above a causal controller would be the planner's failure.
        row[name] = planned(variants["residual"], CAUSAL[name])
        row[f"{name}_headroom"] = 1.0 - row[name]["objective"] / row["base"]["objective"]
        given["residual"].append((row[name]["returns"]["receding"], row[name]["actions"]))
    if starts:
        row["starts"] = {}
        configs = {k: config_of(case, env_id, kw) for k, kw in variants.items() if k != "scratch"}
    for preset in starts:
        mpc = mpc_start(case, env_id, preset)
        cfg = config_of(case, env_id, mpc.base_kwargs)
        key = next((k for k, c in configs.items() if c == cfg), f"base:{preset}")
        if key not in variants:
            variants[key], configs[key], given[key] = mpc.base_kwargs, cfg, []
        given[key].append((mpc.total, mpc.actions))
        row["starts"][preset] = {**_metrics(mpc.trace), "variant": key, "seconds": mpc.seconds}
    for name, kwargs in variants.items():
        best = max(given[name], key=lambda g: g[0])[1] if given[name] else None
        row[name] = planned(kwargs, None, best)
    # Every classical controller alone is an achieved J as well. Where one ends below the
    # planned bound, its base gets a residual bound of its own (refined from it alone).
    row["classical"] = {n: case_metrics(run_case(ClassicalPolicy(n), case, env_id))["objective"]
                        for n in classical_of(env_id) if n != base}
    best = min(variants, key=lambda k: row[k]["objective"])
    lowest = min(row["classical"], key=row["classical"].get, default=None)
    row["classical_below_planned"] = bool(lowest and row["classical"][lowest] < row[best]["objective"])
    if lowest and row["classical_below_planned"]:
        variants[f"classical:{lowest}"] = {"base_controller": lowest}
        row[f"classical:{lowest}"] = planned(variants[f"classical:{lowest}"], None)
    for v in [*variants, *causal]:
        row[v].pop("actions")
    best = min(variants, key=lambda k: row[k]["objective"])
    row["bound"] = {"from": best, **row[best]}
    row["headroom"] = 1.0 - row["bound"]["objective"] / row["base"]["objective"]
    row["plan_seconds"] = seconds
    return row


def classical_of(env_id: str) -> tuple[str, ...]:
    """Every classical controller of ``env_id`` and its oracle: the episodes the bound is
    never above."""
    spec = registry.spec(env_id)
    return (*spec.controllers, *((spec.oracle_preset,) if spec.oracle_preset else ()))


def stratified(suite: Suite, n: int) -> Suite:
    """``n`` cases spread evenly over the suite's order (its conditions, in a v3 suite)."""
    if n >= len(suite.cases):
        return suite
    idx = np.unique(np.linspace(0, len(suite.cases) - 1, n).round().astype(int))
    return dataclasses.replace(suite, cases=tuple(suite.cases[i] for i in idx))


def run_suite(suite: Suite, base: str, planner: dict[str, Any], workers: int, scratch: bool = False,
              causal: tuple[str, ...] = (), starts: tuple[str, ...] = (),
              ray: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """:func:`bound_case` on every case, ``workers`` at a time (threads: the planner
    releases the GIL), or with ``ray`` (``address``, ``num_cpus``) one Ray task per case."""
    if ray is not None:
        from training.distributed.bound import bound_rows_ray

        return bound_rows_ray(bound_case, suite, base, planner, scratch, causal, starts, **ray)
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        return list(pool.map(lambda c: bound_case(c, suite.env_id, base, planner, scratch, causal, starts),
                             suite.cases))


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Suite means with 95 % bootstrap intervals."""
    j_base = np.array([r["base"]["objective"] for r in rows])
    j_bound = np.array([r["bound"]["objective"] for r in rows])
    h = 1.0 - j_bound.mean() / j_base.mean()
    causal: dict[str, Any] = {}
    for name in CAUSAL:
        if rows and all(name in r for r in rows):
            j = np.array([r[name]["objective"] for r in rows])
            causal |= {name: bootstrap_ci(j), f"{name}_headroom": float(1.0 - j.mean() / j_base.mean()),
                       f"{name}_headroom_per_case": bootstrap_ci(np.array([r[f"{name}_headroom"] for r in rows])),
                       f"{name}_above_base": int((j > j_base).sum()),
                       f"{name}_seconds": float(sum(r[name]["seconds"] for r in rows))}
    starts: dict[str, Any] = {}
    for preset in dict.fromkeys(p for r in rows for p in r.get("starts", {})):
        j = np.array([r["starts"][preset]["objective"] for r in rows])
        starts[preset] = {"objective": bootstrap_ci(j), "headroom": float(1.0 - j.mean() / j_base.mean()),
                          "above_base": int((j > j_base).sum()),
                          # The bound refines from the MPC's episode: never above it, but for rounding.
                          "bound_above": int((j_bound > j + 1e-9 * np.maximum(1.0, np.abs(j))).sum()),
                          "seconds": float(sum(r["starts"][preset]["seconds"] for r in rows))}
    return {**causal,
        "cases": len(rows),
        "base": bootstrap_ci(j_base), "bound": bootstrap_ci(j_bound),
        "headroom": float(h), "headroom_per_case": bootstrap_ci(np.array([r["headroom"] for r in rows])),
        # J is -return summed in another order: equal up to rounding when nothing was found.
        "bound_above_base": int((j_bound > j_base + 1e-9 * np.maximum(1.0, np.abs(j_base))).sum()),
        "from_scratch": int(sum(r["bound"]["from"] == "scratch" for r in rows)),
        # Cases where a classical controller alone ended below the planned bound (which
        # then planned on its base too), and where the bound is still above one.
        "classical_below_planned": int(sum(r.get("classical_below_planned", False) for r in rows)),
        "bound_above_classical": int(sum(any(r["bound"]["objective"] > j + 1e-9 * max(1.0, abs(j))
                                             for j in r.get("classical", {}).values()) for r in rows)),
        "from": {k: int(sum(r["bound"]["from"] == k for r in rows)) for k in dict.fromkeys(r["bound"]["from"]
                                                                                            for r in rows)},
        "starts": starts,
        "plan_seconds": float(sum(r["plan_seconds"] for r in rows)),
    }


def convergence(suite: Suite, rows: list[dict[str, Any]], base: str, planner: dict[str, Any], n: int,
                workers: int, scratch: bool, causal: tuple[str, ...] = (),
                starts: tuple[str, ...] = (), ray: dict[str, Any] | None = None) -> dict[str, Any]:
    """The bound of ``n`` stratified cases at twice the samples (of the receding horizon,
    its causal starts and the refinement), against the default's."""
    sub = stratified(suite, n)
    seeds = {c.seed for c in sub.cases}
    ref = [r for r in rows if r["seed"] in seeds]
    double = {**planner, "samples": 2 * planner["samples"], "refine_samples": 2 * planner["refine_samples"]}
    again = run_suite(sub, base, double, workers, scratch, causal, starts, ray)
    j1 = float(np.mean([r["bound"]["objective"] for r in ref]))
    j2 = float(np.mean([r["bound"]["objective"] for r in again]))
    gap = float(np.mean([r["base"]["objective"] for r in ref])) - j1
    return {"cases": len(ref), "planner": double, "bound": j1, "bound_double": j2, "headroom_j": gap,
            "converged": bool(abs(j2 - j1) < 0.1 * gap) if gap > 0 else None}


def evaluate(env_id: str, suite_name: str, base: str, planner: dict[str, Any], limit: int | None,
             check: int, workers: int, scratch: bool = False, causal: tuple[str, ...] = (),
             starts: tuple[str, ...] = (), ray: dict[str, Any] | None = None) -> dict[str, Any]:
    suite = load_suite(suite_name)
    if suite.env_id != env_id:
        raise ValueError(f"suite {suite_name!r} is for {suite.env_id}, not {env_id}")
    if limit is not None:
        suite = stratified(suite, limit)
    rows = run_suite(suite, base, planner, workers, scratch, causal, starts, ray)
    out = {"env_id": env_id, "suite": suite.name, "checksum": suite.checksum, "base": base, "planner": planner,
           "scratch": scratch, "causal": list(causal), "starts": list(starts), "summary": summary(rows),
           "cases": rows}
    if check:
        out["convergence"] = convergence(suite, rows, base, planner, check, workers, scratch, causal, starts, ray)
    return out


def mpc_starts(env_id: str, names: str | None) -> tuple[str, ...]:
    """The MPC bases ``--starts`` names (default: all of ``env_id``'s)."""
    predictive = registry.SPECS[env_id].predictive
    if names is None:
        return predictive
    if names == "none":
        return ()
    chosen = tuple(n.strip() for n in names.split(",") if n.strip())
    unknown = [n for n in chosen if n not in predictive]
    if unknown:
        raise SystemExit(f"--starts: {unknown} are not MPC bases of {env_id} ({', '.join(predictive)})")
    return chosen


def timing(env_id: str, base: str, seed: int = 1) -> str:
    """One line of the planner's cost on one case of ``env_id``: an env step, one plan (the
    receding horizon's, per agent step) and one bounded episode (BENCHMARKS.md)."""
    import gymnasium as gym

    env = gym.make(env_id, base_controller=base)
    env.reset(seed=seed)
    core = env.unwrapped._core
    step = core.time_native_steps(400) / 400
    env.reset(seed=seed)
    t = time.perf_counter()
    _, rewards, _, _ = core.plan_episode(json.dumps({**PLANNER, "refine_passes": 0}))
    receding = time.perf_counter() - t
    env.reset(seed=seed)
    t = time.perf_counter()
    core.plan_episode(json.dumps(PLANNER))
    bounded = time.perf_counter() - t
    n = len(rewards)
    per_plan = receding / n
    rollout = PLANNER["samples"] * PLANNER["horizon"]
    simulated = n * env.unwrapped.control_dt
    causal = {}
    for name, model in CAUSAL.items():
        env.reset(seed=seed)
        t = time.perf_counter()
        core.plan_causal_episode(json.dumps(causal_planner(PLANNER)), model)
        causal[name] = simulated / (time.perf_counter() - t)
    env.close()
    return (f"{env_id} ({base}): env step {step * 1e6:.1f} us; one plan ({rollout} env steps) {per_plan * 1e3:.2f} ms "
            f"= {per_plan / (rollout * step):.2f}x their cost; receding-horizon episode {receding:.2f} s for "
            f"{simulated:.0f} s simulated (real-time factor {simulated / receding:.1f}); bounded episode {bounded:.2f} s; "
            + "; ".join(f"{CAUSAL_LABEL[k]} with its tail: real-time factor {v:.1f}" for k, v in causal.items()))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.bound", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="AUVDepth-v2", choices=sorted(STRONGEST))
    p.add_argument("--suite", default=None, help="default: the env's test suite")
    p.add_argument("--base", default=None, help="default: the env's strongest classical controller")
    p.add_argument("--planner", default="{}", help="JSON planner settings over the default budget")
    p.add_argument("--cases", type=int, default=None, metavar="N", help="only N stratified cases")
    p.add_argument("--check", type=int, default=0, metavar="N", help="convergence check on N stratified cases")
    p.add_argument("--scratch", action="store_true", help="also plan from scratch (no base) and keep the lower J")
    p.add_argument("--causal", action="store_true",
                   help="also plan the causal oracle (true plant and state, no future) and report H_c")
    p.add_argument("--mpc", action="store_true",
                   help="also plan the MPC (nominal plant, measured state, no future): a causal baseline")
    p.add_argument("--starts", default=None, metavar="NAMES",
                   help="comma-separated MPC bases whose episodes the bound also refines from (default: the "
                        "env's, EnvSpec.predictive; 'none': no MPC start)")
    p.add_argument("--workers", type=int, default=2, help="cases planned at once (threads)")
    p.add_argument("--ray", action="store_true", help="one Ray task per case (the sweep extra) instead of threads")
    p.add_argument("--address", default=None, help="with --ray: a cluster's address (default: Ray started here)")
    p.add_argument("--num-cpus", type=int, default=None, help="with --ray: CPUs of the Ray started here")
    p.add_argument("--out", type=Path, default=None,
                   help="write the report here (the rows as .json and the plot of J per case as .png beside it)")
    p.add_argument("--timing", action="store_true", help="print the planner's cost on one case of each -v2 env")
    args = p.parse_args(argv)
    if args.timing:
        for env_id in ("AUVDepth-v2", "ROVPositioning-v2"):
            print(timing(env_id, STRONGEST[env_id]))
        return 0
    planner = {**PLANNER, **json.loads(args.planner)}
    result = evaluate(args.env, args.suite or DEFAULT_SUITE[args.env], args.base or STRONGEST[args.env], planner,
                      args.cases, args.check, args.workers, args.scratch,
                      tuple(n for n, on in (("causal", args.causal), ("mpc", args.mpc)) if on),
                      mpc_starts(args.env, args.starts),
                      {"address": args.address, "num_cpus": args.num_cpus} if args.ray else None)
    emit_report(args.out, markdown(result), result)
    if args.out is not None:
        plot(result, args.out.with_suffix(".png"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
