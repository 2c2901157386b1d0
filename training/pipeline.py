"""The main job: train residual PPO over ct-aftc-dzc and PPO from scratch on
AUVDepth-v0 for several seeds, then compare both with Paper A's four controllers
on the test suite and write the report; then Paper B's SMC and AFSMC on the ROV
suite (``compare_rov/``), and the fair benchmark's classical, tuned and oracle
controllers on the v2 test suites (``compare_fair/``, ``compare_fair_rov/``).

    python -m training.pipeline --budget quick --out runs/main     # README's main command (< 15 min on 2 cores)
    python -m training.pipeline --budget full --out runs/full      # RESULTS.md's numbers
    python -m training.pipeline --pretrained --out runs/pretrained  # compare the shipped full-budget models

Training runs go in parallel worker processes (``--jobs``, default: the CPU count),
each with one torch thread.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

BUDGETS = {
    # timesteps per run, validation cases, timesteps between evaluations
    "smoke": (4_096, 2, 2_048),
    "quick": (300_000, 8, 50_000),
    "full": (1_500_000, 16, 100_000),
}
BASE = "ct-aftc-dzc"
PRETRAINED = Path(__file__).parent / "pretrained"


def _train(args: tuple[str, str | None, int, int, int, int]) -> str:
    from training.train import train

    out, base, seed, timesteps, eval_cases, eval_freq = args
    train(Path(out), base=base, seed=seed, timesteps=timesteps, eval_cases=eval_cases, eval_freq=eval_freq,
          checkpoint_freq=max(timesteps // 4, 1))
    return out


def run(out: Path, budget: str, seeds: list[int], jobs: int, limit: int | None, pretrained: bool) -> Path:
    from training import compare

    out.mkdir(parents=True, exist_ok=True)
    if pretrained:
        runs = {v: sorted(str(p) for p in PRETRAINED.glob(f"{v}-s*")) for v in ("residual", "scratch")}
        if not runs["residual"]:
            raise SystemExit(f"no pretrained runs under {PRETRAINED}")
    else:
        timesteps, eval_cases, eval_freq = BUDGETS[budget]
        tasks = [(str(out / f"{v}-s{s}"), BASE if v == "residual" else None, s, timesteps, eval_cases, eval_freq)
                 for s in seeds for v in ("residual", "scratch")]
        start = time.perf_counter()
        with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
            for done in pool.map(_train, tasks):
                print(f"[{time.perf_counter() - start:6.0f} s] trained {done}", flush=True)
        runs = {v: [t[0] for t in tasks if Path(t[0]).name.startswith(v)] for v in ("residual", "scratch")}
    specs = ["ct", "ct-aftc", "ct-dzc", "ct-aftc-dzc",
             f"PPO residual ({BASE})=" + ",".join(runs["residual"]), "PPO scratch=" + ",".join(runs["scratch"])]
    argv = ["--out", str(out / "compare"), *(a for s in specs for a in ("--policy", s))]
    if limit:
        argv += ["--limit", str(limit)]
    compare.main(argv)
    # Paper B's controllers on the ROV suite (classical only: no ROV agent is trained here).
    rov = ["--suite", "rov-test-v1", "--out", str(out / "compare_rov"), "--policy", "smc", "--policy", "afsmc"]
    compare.main(rov + (["--limit", str(limit)] if limit else []))
    # The fair benchmark (v1 envs, v2 test suites): every classical controller, the tuned
    # presets and the oracle under the shared actuator limits (learned agents: next issue).
    for suite, folder in (("depth-test-v2", "compare_fair"), ("rov-test-v2", "compare_fair_rov")):
        compare.main(["--suite", suite, "--out", str(out / folder)] + (["--limit", str(limit)] if limit else []))
    return out / "compare" / "report.md"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.pipeline", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--budget", choices=sorted(BUDGETS), default="quick")
    p.add_argument("--seeds", type=int, default=3, help="training seeds 0..N-1")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--limit", type=int, default=None, help="compare on the first N test cases only")
    p.add_argument("--pretrained", action="store_true", help="skip training: compare the shipped models")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    report = run(args.out, args.budget, list(range(args.seeds)), args.jobs, args.limit, args.pretrained)
    print(f"\nreport: {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
