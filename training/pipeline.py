"""The main job: train the learned variants for several seeds, compare them with the
classical controllers on the test suites and write the reports.

``--study fair`` (the default, the README's main command) is the fair benchmark: the
v1 envs, shared actuator limits, the best learned variant of each env (chosen on the
validation suites, RESULTS.md) against every classical controller, the tuned presets
and the oracle, on the v2 test suites (``compare_fair/``, ``compare_fair_rov/``), then
every classical controller on the v3 condition suites of the -v2 envs
(``conditions_v3/``, ``training.condition_suites``; the quick budget takes the first 8
cases of each condition), and the hindsight bound, the causal oracle and the MPC on the
strongest of them (``bound_v3/``, ``training.bound``; the quick budget takes 12 stratified
test cases; the bound also refines from the MPC bases' episodes, so its report gives the
tuned MPC's J too). The condition reports read every controller against the bound on the
test cases both hold.
``--study v0`` is the first version's study (residual PPO over ct-aftc-dzc and PPO
from scratch on AUVDepth-v0, ``compare/``; Paper B's controllers on rov-test-v1,
``compare_rov/``), kept so its numbers stay reproducible.

    python -m training.pipeline --budget quick --out runs/main                # README's main command (< 15 min, 2 cores)
    python -m training.pipeline --budget full --seeds 5 --out runs/full       # RESULTS.md's numbers
    python -m training.pipeline --pretrained --out runs/pretrained            # compare the shipped full-budget models
    python -m training.pipeline --study v0 --budget full --out runs/full-v0   # the first version's study

Training runs go in parallel worker processes (``--jobs``, default: the CPU count),
each with one torch thread; an interrupted study continues where it stopped (runs
that finished are kept, interrupted ones resume from their last checkpoint).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from training.agents.resume import read_run, resumable

PRETRAINED = Path(__file__).parent / "pretrained"


@dataclass(frozen=True)
class Variant:
    """One learned variant of a study: what ``training.train`` is given."""

    name: str
    """Run folders are ``{name}-s{seed}``."""
    label: str
    env_id: str
    algo: str = "ppo"
    base: str | None = None
    mode: str = "force"


V0_BUDGETS = {
    # timesteps per run, validation cases, timesteps between evaluations
    "smoke": (4_096, 2, 2_048),
    "quick": (300_000, 8, 50_000),
    "full": (1_500_000, 16, 100_000),
}
V0 = (
    Variant("residual", "PPO residual (ct-aftc-dzc)", "AUVDepth-v0", base="ct-aftc-dzc"),
    Variant("scratch", "PPO scratch", "AUVDepth-v0"),
)

FAIR_BUDGETS = {
    "smoke": (4_096, 2, 2_048),
    "quick": (100_000, 8, 25_000),
    "full": (300_000, 16, 50_000),
}
FAIR = (
    # The best variant of each env on the validation suites (RESULTS.md, "every variant tried").
    Variant("auv-ppo-gains", "PPO gains (ct-aftc-tuned)", "AUVDepth-v1", base="ct-aftc-tuned", mode="gains"),
    Variant("rov-ppo-gains", "PPO gains (afsmc-tuned)", "ROVPositioning-v1", base="afsmc-tuned", mode="gains"),
)
STUDIES = {"v0": (V0, V0_BUDGETS), "fair": (FAIR, FAIR_BUDGETS)}
CONDITION_CASES = {"smoke": 1, "quick": 8, "full": None}
"""The fair study's v3 part (``training.condition_suites`` on each -v2 env): cases per
condition of each suite (None: every case)."""
BOUND_CASES = {"smoke": 1, "quick": 12, "full": None}
"""The hindsight bound, the causal oracle and the MPC (``training.bound --causal --mpc``) on
each -v2 env's test suite: stratified cases (None: every case), at the planner's default
budget (a token one in the smoke budget)."""
SMOKE_PLANNER = '{"horizon": 20, "samples": 2, "refine_passes": 1, "refine_samples": 2}'


def _train(task: tuple[str, Variant, int, int, int, int]) -> str:
    from training.agents.train import train

    out, v, seed, timesteps, eval_cases, eval_freq = task
    path = Path(out)
    if (path / "run.json").exists():
        record = read_run(path)
        if record.get("completed_timesteps", 0) >= record["timesteps"]:
            return out  # finished before an interruption
        if resumable(path):
            train(path, resume=True, eval_cases=eval_cases, eval_freq=eval_freq)
            return out
    train(path, env_id=v.env_id, base=v.base, residual_mode=v.mode, algo=v.algo, seed=seed, timesteps=timesteps,
          eval_cases=eval_cases, eval_freq=eval_freq, checkpoint_freq=max(timesteps // 4, 1))
    return out


def train_study(out: Path, variants: tuple[Variant, ...], budget: tuple[int, int, int], seeds: list[int],
                jobs: int) -> dict[str, list[str]]:
    timesteps, eval_cases, eval_freq = budget
    tasks = [(str(out / f"{v.name}-s{s}"), v, s, timesteps, eval_cases, eval_freq) for s in seeds for v in variants]
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        for done in pool.map(_train, tasks):
            print(f"[{time.perf_counter() - start:6.0f} s] trained {done}", flush=True)
    return {v.name: [t[0] for t in tasks if t[1] == v] for v in variants}


def pretrained_runs(study: str, variants: tuple[Variant, ...]) -> dict[str, list[str]]:
    root = PRETRAINED if study == "v0" else PRETRAINED / study
    runs = {v.name: sorted(str(p) for p in root.glob(f"{v.name}-s*")) for v in variants}
    if not any(runs.values()):
        raise SystemExit(f"no pretrained runs under {root}")
    return runs


def run(out: Path, study: str, budget: str, seeds: list[int], jobs: int, limit: int | None,
        pretrained: bool) -> list[Path]:
    """Trains (or takes the shipped runs) and compares; returns the reports."""
    from auv_gym import registry
    from training.evaluation import compare

    variants, budgets = STUDIES[study]
    out.mkdir(parents=True, exist_ok=True)
    runs = pretrained_runs(study, variants) if pretrained else train_study(out, variants, budgets[budget], seeds, jobs)
    extra = ["--limit", str(limit)] if limit else []
    learned = {v: f"{v.label}=" + ",".join(runs[v.name]) for v in variants if runs[v.name]}
    reports = []
    if study == "v0":
        specs = ["ct", "ct-aftc", "ct-dzc", "ct-aftc-dzc", *learned.values()]
        compare.main(["--out", str(out / "compare"), *(a for s in specs for a in ("--policy", s)), *extra])
        rov = ["--suite", "rov-test-v1", "--out", str(out / "compare_rov"), "--policy", "smc", "--policy", "afsmc"]
        compare.main(rov + extra)
        return [out / "compare" / "report.md", out / "compare_rov" / "report.md"]
    for env_id, folder in (("AUVDepth-v1", "compare_fair"), ("ROVPositioning-v1", "compare_fair_rov")):
        spec = registry.spec(env_id)
        specs = [*spec.controllers, *([spec.oracle_preset] if spec.oracle_preset else []),
                 *(s for v, s in learned.items() if v.env_id == env_id)]
        compare.main(["--suite", spec.suites["test"], "--out", str(out / folder),
                      *(a for s in specs for a in ("--policy", s)), *extra])
        reports.append(out / folder / "report.md")
    # How much each -v2 test suite leaves: the hindsight bound on the strongest classical
    # controller (refined from the MPC bases' episodes too), the causal oracle and the MPC.
    from training.analysis import bound, condition_suites

    n = BOUND_CASES[budget] if limit is None else min(limit, BOUND_CASES[budget] or limit)
    bounds = {}
    for env_id in (e for e, s in registry.SPECS.items() if s.realistic):
        bounds[env_id] = out / "bound_v3" / f"{env_id}.md"
        bound.main(["--env", env_id, "--out", str(bounds[env_id]), "--causal", "--mpc",
                    *(["--cases", str(n)] if n else []), *(["--planner", SMOKE_PLANNER] if budget == "smoke" else [])])
    # The v3 study: every classical controller on each -v2 env's condition suites, read
    # against the bound on the test cases both hold.
    cases = CONDITION_CASES[budget] if limit is None else min(limit, CONDITION_CASES[budget] or limit)
    for env_id, bound_report in bounds.items():
        report = out / "conditions_v3" / f"{env_id}.md"
        condition_suites.main(["--env", env_id, "--out", str(report), "--bound", str(bound_report.with_suffix(".json")),
                               *(["--quick", str(cases)] if cases else [])])
        reports.append(report)
    reports += list(bounds.values())
    return reports


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.pipeline", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--study", choices=sorted(STUDIES), default="fair")
    p.add_argument("--budget", choices=sorted(FAIR_BUDGETS), default="quick")
    p.add_argument("--seeds", type=int, default=3, help="training seeds 0..N-1")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--limit", type=int, default=None, help="compare on the first N test cases only")
    p.add_argument("--pretrained", action="store_true", help="skip training: compare the shipped models")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    reports = run(args.out, args.study, args.budget, list(range(args.seeds)), args.jobs, args.limit, args.pretrained)
    print("\nreports:\n" + "\n".join(f"  {r}" for r in reports))
    return 0


if __name__ == "__main__":
    sys.exit(main())
