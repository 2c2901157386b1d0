"""Soak benchmark: ``python -m auv_gym.bench.soak [--substeps 1e8] [--json PATH]``.

Steps native vector envs of every kind, with and without a base controller, under
random actions (autoresets included) until the requested number of 1 ms physics
substeps has run, and reports the resident memory after warm-up and at the end
(growth would mean a leak) and every non-finite value seen in observations,
rewards or infos (there must be none). Not a unit test: it takes about a minute.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401  (registers the envs)

CONFIGS = (
    ("AUVDepth-v0", {}),
    ("AUVDepth-v0", {"base_controller": "ct-aftc-dzc"}),
    ("ROVPositioning-v0", {}),
    ("ROVPositioning-v0", {"base_controller": "afsmc"}),
)


def rss_mib() -> float:
    """Current resident set size [MiB] (Linux /proc; peak RSS elsewhere)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def non_finite(info: dict) -> int:
    bad = 0
    for key, value in info.items():
        if key.startswith("_") or key == "termination":
            continue
        if isinstance(value, dict):
            bad += non_finite(value)
        elif isinstance(value, np.ndarray) and value.dtype.kind == "f":
            bad += int((~np.isfinite(value)).sum())
    return bad


def soak(total_substeps: float, num_envs: int, threads: int, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    envs = []
    for env_id, kwargs in CONFIGS:
        v = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", threads=threads, **kwargs)
        v.reset(seed=seed)
        envs.append((env_id, kwargs, v))
    per_config = total_substeps / len(envs)
    substeps_per_step = 50  # control_dt / physics_dt of every default config
    rows = []
    # Warm-up so allocator pools and Python caches are in place before the baseline.
    for _, _, v in envs:
        for _ in range(5):
            v.step(rng.uniform(-1, 1, v.action_space.shape))
    start_rss = rss_mib()
    start = time.perf_counter()
    for env_id, kwargs, v in envs:
        steps = int(np.ceil(per_config / (num_envs * substeps_per_step)))
        bad = 0
        episodes = 0
        reasons: dict[str, int] = {}
        t0 = time.perf_counter()
        for _ in range(steps):
            obs, rew, term, trunc, info = v.step(rng.uniform(-1.2, 1.2, v.action_space.shape))
            bad += int((~np.isfinite(obs)).sum() + (~np.isfinite(rew)).sum()) + non_finite(info)
            done = term | trunc
            episodes += int(done.sum())
            for r in info["termination"][term]:
                reasons[r] = reasons.get(r, 0) + 1
        rows.append({
            "env_id": env_id,
            "base": kwargs.get("base_controller", "none"),
            "substeps": steps * num_envs * substeps_per_step,
            "episodes_ended": episodes,
            "terminations": reasons,
            "non_finite": bad,
            "seconds": time.perf_counter() - t0,
            "rss_mib_after": rss_mib(),
        })
        v.close()
    return {
        "num_envs": num_envs,
        "threads": threads,
        "total_substeps": sum(r["substeps"] for r in rows),
        "seconds": time.perf_counter() - start,
        "rss_mib_start": start_rss,
        "rss_mib_end": rss_mib(),
        "configs": rows,
    }


def report(result: dict) -> str:
    lines = [
        f"soak: {result['total_substeps']:.3g} physics substeps in {result['seconds']:.0f} s "
        f"({result['num_envs']} envs per batch, {result['threads']} thread(s))",
        f"resident memory: {result['rss_mib_start']:.1f} MiB after warm-up, {result['rss_mib_end']:.1f} MiB at the end",
        "",
        "| env | base | substeps | episodes ended | terminations | non-finite values | RSS after [MiB] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in result["configs"]:
        lines.append(f"| {r['env_id']} | {r['base']} | {r['substeps']:.3g} | {r['episodes_ended']} | "
                     f"{r['terminations'] or '-'} | {r['non_finite']} | {r['rss_mib_after']:.1f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m auv_gym.bench.soak", description=__doc__)
    p.add_argument("--substeps", type=float, default=1e8)
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)
    result = soak(args.substeps, args.num_envs, args.threads)
    print(report(result))
    if args.json is not None:
        args.json.write_text(json.dumps(result, indent=2))
    bad = sum(r["non_finite"] for r in result["configs"])
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
