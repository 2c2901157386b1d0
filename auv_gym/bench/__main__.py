"""``python -m auv_gym.bench [--quick] [--json PATH]``: speed figures measured side
by side, interleaved round by round, reported as medians (see BENCHMARKS.md)."""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np

import auv_gym
from auv_gym.bench.reference_numpy import NumpyRemusBatch
from auv_gym.bench.reference_python import NoopEnv, PythonDepthEnv
from auv_gym.vector import AUVDepthVectorEnv, ROVPositioningVectorEnv

PAPER = auv_gym.default_config("AUVDepth-v0", "paper")
# G2, G3 and G6 are measured under both info levels; their targets are for lean info
# (issue 27: the opt-in lean info meets them, full info is for evaluation).
TARGETS = {
    "G1": (">=", 12.0),
    "G2": ("", None),
    "G2_lean": ("<=", 1.05),
    "G3": ("", None),
    "G3_lean": ("<=", 3.0),
    "G4": (">=", 10.0),
    "G6": ("", None),
    "G6_lean": ("<=", 0.02),
    "physics": ("<=", 40.0),
    "controller_ratio": ("<=", 2.5),
}
PHYSICS = "none, 1 thread, auto"
CONTROLLER = "ct-aftc-dzc, 1 thread, auto"
CONTROLLER_2MS = "ct-aftc-dzc at 2 ms, 1 thread, auto"
# ROVPositioning-v0 case1 (no controller, and Paper B's AFSMC), 1 thread, both paths.
ROV_BASES = ("none", "afsmc")


def timed(fn: Callable[[], Any], repeat: int) -> float:
    """Seconds per call of ``fn``, over ``repeat`` calls."""
    start = time.perf_counter()
    for _ in range(repeat):
        fn()
    return (time.perf_counter() - start) / repeat


def single_env_step(env: gym.Env) -> Callable[[], None]:
    action = np.zeros(env.action_space.shape, dtype=np.float32)

    def step() -> None:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

    return step


def measure_round(s: dict[str, Any], n: int, reps: int) -> dict[str, float]:
    """One interleaved round of every figure but G6."""
    out: dict[str, float] = {}
    zeros = np.zeros((n, 3))
    out["numpy_batch_s_per_env_step"] = timed(lambda: s["numpy"].step(zeros), reps) / n
    out["rust_batch_s_per_env_step"] = timed(lambda: s["vec"].step(zeros), reps) / n
    out["G1"] = out["numpy_batch_s_per_env_step"] / out["rust_batch_s_per_env_step"]
    single = 20 * reps
    out["noop_env_s_per_step"] = timed(s["noop_step"], single)
    for level in ("full", "lean"):
        suffix = "" if level == "full" else "_lean"
        vec = s[f"vec{suffix}"]
        python_call = timed(lambda: vec.step(zeros), reps)
        native_call = vec.time_native_steps(reps) / reps
        out[f"G2{suffix}"] = python_call / native_call
        out[f"rust_env_s_per_step{suffix}"] = timed(s[f"rust_step{suffix}"], single)
        out[f"rust_native_s_per_step{suffix}"] = s[f"rust_core{suffix}"].time_native_steps(single) / single
        # The single env's overhead above its own Rust step, against a whole no-op env step.
        overhead = out[f"rust_env_s_per_step{suffix}"] - out[f"rust_native_s_per_step{suffix}"]
        out[f"single_overhead_s_per_step{suffix}"] = overhead
        out[f"G3{suffix}"] = overhead / out["noop_env_s_per_step"]
    out["python_env_s_per_step"] = timed(s["python_step"], max(2, single // 20))
    out["G4"] = out["python_env_s_per_step"] / timed(s["rust_step"], single)
    for key, batch in s["physics"].items():
        settle()
        # Two untimed steps first: the figures measured before evict the batch's state
        # from the caches, which a short timing would otherwise count.
        batch.time_native_steps(2)
        out[f"ns_per_env_substep[{key}]"] = batch.time_native_steps(reps) / (reps * n * 50) * 1e9
    out["physics"] = out[f"ns_per_env_substep[{PHYSICS}]"]
    out["controller_ratio"] = out[f"ns_per_env_substep[{CONTROLLER}]"] / out["physics"]
    # Halving the update rate halves the controller's share: twice the difference is one
    # update's cost, and physics plus that cost bounds the ratio from below (whatever
    # the rest of the step costs).
    slow = out[f"ns_per_env_substep[{CONTROLLER_2MS}]"]
    out["controller_update_ns"] = 2 * (out[f"ns_per_env_substep[{CONTROLLER}]"] - slow)
    out["controller_ratio_floor"] = (out["physics"] + out["controller_update_ns"]) / out["physics"]
    for base in ("none", "ct-aftc-dzc", *(f"rov {b}" for b in ROV_BASES)):
        scalar, lanes = (out[f"ns_per_env_substep[{base}, 1 thread, {k}]"] for k in ("scalar", "auto"))
        out[f"simd_speedup[{base}]"] = scalar / lanes
    return out


def settle() -> None:
    """Lets the worker threads of the batch measured before go to sleep: rayon's idle
    workers spin for a while and would take a core from the next measurement."""
    time.sleep(0.05)


def build(n: int) -> dict[str, Any]:
    s: dict[str, Any] = {}
    s["numpy"] = NumpyRemusBatch(PAPER, n)
    for level, suffix in (("full", ""), ("lean", "_lean")):
        s[f"vec{suffix}"] = AUVDepthVectorEnv(n, scenario="paper", info=level)
        s[f"vec{suffix}"].reset(seed=0)
        rust = gym.make("AUVDepth-v0", scenario="paper", info=level)
        rust.reset(seed=0)
        s[f"rust_core{suffix}"] = rust.unwrapped._core
        s[f"rust_step{suffix}"] = single_env_step(rust)
    for env_id, entry in (("AUVBenchNoop-v0", NoopEnv), ("AUVBenchPythonDepth-v0", PythonDepthEnv)):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry)
    noop = gym.make("AUVBenchNoop-v0")
    noop.reset(seed=0)
    py = gym.make("AUVBenchPythonDepth-v0", config=PAPER)
    py.reset(seed=0)
    s["noop_step"], s["python_step"] = single_env_step(noop), single_env_step(py)
    s["physics"] = {}
    for base in ("none", "ct-aftc-dzc"):
        for threads in (1, 2):
            for kernel in ("auto", "scalar"):
                v = AUVDepthVectorEnv(n, scenario="paper", base_controller=base, threads=threads, kernel=kernel)
                v.reset(seed=0)
                s["physics"][f"{base}, {threads} thread{'s' if threads > 1 else ''}, {kernel}"] = v
    v = AUVDepthVectorEnv(n, scenario="paper", base_controller="ct-aftc-dzc", controller={"period": 0.002})
    v.reset(seed=0)
    s["physics"][CONTROLLER_2MS] = v
    for base in ROV_BASES:
        for kernel in ("auto", "scalar"):
            v = ROVPositioningVectorEnv(n, scenario="case1", base_controller=base, kernel=kernel)
            v.reset(seed=0)
            s["physics"][f"rov {base}, 1 thread, {kernel}"] = v
    s["kernel"] = s["vec"].kernel
    return s


def scaling(sizes: list[int], reps_substeps: float = 2e6) -> list[dict[str, Any]]:
    """ns per env-substep (no controller, the lane kernel) for each N and 1 or 2 threads,
    interleaved over 5 rounds; each timing covers about `reps_substeps` substeps. The best
    of the rounds is reported (with the median beside it): on a 2-vCPU virtual machine
    other tenants' load hits 2-thread runs hardest."""
    envs = {}
    for n in sizes:
        for threads in (1, 2):
            v = AUVDepthVectorEnv(n, scenario="paper", threads=threads)
            v.reset(seed=0)
            envs[(n, threads)] = v
    samples: dict[tuple[int, int], list[float]] = {k: [] for k in envs}
    for _ in range(5):
        for (n, threads), v in envs.items():
            steps = max(2, int(reps_substeps / (n * 50)))
            settle()
            samples[(n, threads)].append(v.time_native_steps(steps) / (steps * n * 50) * 1e9)
    return [
        {"num_envs": n, "threads": t, "ns_per_env_substep": min(v), "median": statistics.median(v)}
        for (n, t), v in samples.items()
    ]


def plot_scaling(rows: list[dict[str, Any]], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for threads, style in ((1, "o-"), (2, "s--")):
        pts = sorted((r["num_envs"], r["ns_per_env_substep"]) for r in rows if r["threads"] == threads)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=f"{threads} thread{'s' if threads > 1 else ''}")
    ax.axhline(40, color="gray", lw=0.8, ls=":", label="target 40 ns (1 thread)")
    ax.set(xscale="log", xlabel="num_envs N", ylabel="ns per env per 1 ms substep", title="cost per env-substep")
    ax.set_ylim(bottom=0)
    ax.legend()
    one = {r["num_envs"]: r["ns_per_env_substep"] for r in rows if r["threads"] == 1}
    two = {r["num_envs"]: r["ns_per_env_substep"] for r in rows if r["threads"] == 2}
    ns = sorted(set(one) & set(two))
    ax2.plot(ns, [one[n] / two[n] for n in ns], "o-")
    ax2.axhline(2, color="gray", lw=0.8, ls=":", label="ideal on 2 cores")
    ax2.set(xscale="log", xlabel="num_envs N", ylabel="speed-up", title="2 threads / 1 thread")
    ax2.set_ylim(0, 2.2)
    ax2.legend()
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def ppo_env_share(iterations: int, n_steps: int, batch_size: int, n_epochs: int, info: str = "full") -> list[float]:
    """Per PPO iteration, the share of wall time spent in the env's step_async and
    step_wait (the SB3 VecEnv at info level ``info``)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor

    from auv_gym.sb3 import AUVDepthSB3VecEnv

    torch.set_num_threads(1)

    class Timed(VecEnvWrapper):
        def __init__(self, venv):
            super().__init__(venv)
            self.env_time = 0.0

        def reset(self):
            return self.venv.reset()

        def step_wait(self):
            start = time.perf_counter()
            out = self.venv.step_wait()
            self.env_time += time.perf_counter() - start
            return out

        def step_async(self, actions):
            start = time.perf_counter()
            self.venv.step_async(actions)
            self.env_time += time.perf_counter() - start

    venv = Timed(VecMonitor(AUVDepthSB3VecEnv(8, seed=0, info=info)))
    shares: list[float] = []

    class Iterations(BaseCallback):
        def _on_rollout_start(self) -> None:
            now = time.perf_counter()
            if hasattr(self, "t0"):
                shares.append((venv.env_time - self.e0) / (now - self.t0))
            self.t0, self.e0 = now, venv.env_time

        def _on_step(self) -> bool:
            return True

    model = PPO("MlpPolicy", venv, n_steps=n_steps, batch_size=batch_size, n_epochs=n_epochs, seed=0, device="cpu")
    model.learn(total_timesteps=(iterations + 1) * n_steps * 8 + 1, callback=Iterations())
    return shares


def machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "auv_gym": auv_gym.__version__,
        "platform": platform.platform(),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m auv_gym.bench", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="tiny sizes, for a smoke test (numbers meaningless)")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--num-envs", type=int, default=1024)
    parser.add_argument("--json", type=Path, default=None, help="write the figures here")
    parser.add_argument("--skip-ppo", action="store_true", help="skip G6 (SB3 PPO)")
    parser.add_argument("--scaling", type=Path, default=None, metavar="PNG",
                        help="also measure N = 8 .. 16384 on 1 and 2 threads and plot it here (about 1 minute)")
    args = parser.parse_args(argv)
    n, reps, rounds = (16, 2, 2) if args.quick else (args.num_envs, 10, max(7, args.rounds))
    state = build(n)
    per_round = [measure_round(state, n, reps) for _ in range(rounds)]
    medians = {k: statistics.median(r[k] for r in per_round) for k in per_round[0]}
    if not args.skip_ppo:
        for level, key in (("full", "G6"), ("lean", "G6_lean")):
            if args.quick:
                shares = ppo_env_share(iterations=2, n_steps=16, batch_size=32, n_epochs=1, info=level)
            else:
                shares = ppo_env_share(iterations=rounds, n_steps=2048, batch_size=64, n_epochs=10, info=level)
            medians[key] = statistics.median(shares)
    result = {"machine": machine(), "num_envs": n, "rounds": rounds, "quick": args.quick, "kernel": state["kernel"],
              "medians": medians}
    if args.scaling is not None:
        sizes = [8, 32] if args.quick else [8, 64, 256, 1024, 4096, 16384]
        result["scaling"] = scaling(sizes, 2e4 if args.quick else 2e6)
        title = f"AUVDepth-v0 paper, no controller, kernel {state['kernel']}, {result['machine']['cpu']}"
        plot_scaling(result["scaling"], args.scaling, title)
    print(report(result))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2))
    return 0


def report(result: dict[str, Any]) -> str:
    m = result["medians"]
    lines = [
        f"auv-gym benchmark on {result['machine']['cpu']} ({result['machine']['cores']} cores), "
        f"N = {result['num_envs']}, batch kernel {result['kernel']}, medians of {result['rounds']} rounds"
        + (" [QUICK: not meaningful]" if result["quick"] else ""),
        "",
        "| figure | meaning | value | target |",
        "|---|---|---|---|",
    ]
    meaning = {
        "G1": "NumPy batched reference / Rust batch (vector env step, copies), per env-step",
        "G2": "Rust batch called from Python / the same loop inside Rust (full info)",
        "G2_lean": "the same, info='lean'",
        "G3": "single env: (step via gymnasium.make - the same step inside Rust) / a no-op env's step via gymnasium.make (full info)",
        "G3_lean": "the same, info='lean'",
        "G4": "pure-Python reference env / Rust env, both via gymnasium.make",
        "G6": "share of SB3 PPO wall time spent stepping the env (8 envs, 1 torch thread, full info)",
        "G6_lean": "the same, info='lean'",
        "physics": "ns per env per 1 ms substep, no controller, 1 thread, batch kernel",
        "controller_ratio": "the same with ct-aftc-dzc / without a controller",
    }
    for key, text in meaning.items():
        if key not in m:
            continue
        op, target = TARGETS[key]
        share = key.startswith("G6")
        value = f"{m[key] * 100:.2f} %" if share else f"{m[key]:.2f}"
        if target is None:
            tgt = "(lean info's)"
        else:
            tgt = f"{op} {target * 100:.0f} %" if share else f"{op} {target}"
        lines.append(f"| {key} | {text} | {value} | {tgt} |")
    lines += ["", "| ns per env per 1 ms substep (base, threads, kernel) | value |", "|---|---|"]
    for key, value in m.items():
        if key.startswith("ns_per_env_substep"):
            lines.append(f"| {key[len('ns_per_env_substep') + 1:-1]} | {value:.1f} |")
    for key, value in m.items():
        if key.startswith("simd_speedup"):
            lines.append(f"| SIMD speed-up, scalar / lanes, {key[len('simd_speedup') + 1:-1]}, 1 thread | {value:.2f}x |")
    if "controller_update_ns" in m:
        lines.append(
            f"| one ct-aftc-dzc update, ns per env (2 x (1 ms - 2 ms update period rows)) | {m['controller_update_ns']:.1f} |"
        )
        lines.append(
            f"| controller ratio floor, (physics + one update) / physics | {m['controller_ratio_floor']:.2f}x |"
        )
    lines.append("")
    lines.append(
        f"single env step: Rust via gymnasium.make {m['rust_env_s_per_step'] * 1e6:.2f} us "
        f"(lean info {m['rust_env_s_per_step_lean'] * 1e6:.2f} us), inside Rust "
        f"{m['rust_native_s_per_step'] * 1e6:.2f} us, no-op {m['noop_env_s_per_step'] * 1e6:.2f} us, pure Python "
        f"{m['python_env_s_per_step'] * 1e6:.0f} us; batch per env-step: Rust "
        f"{m['rust_batch_s_per_env_step'] * 1e6:.2f} us, NumPy {m['numpy_batch_s_per_env_step'] * 1e6:.2f} us"
    )
    if "scaling" in result:
        lines += ["", "| N | ns per env-substep, 1 thread | 2 threads | speed-up |", "|---|---|---|---|"]
        rows = {(r["num_envs"], r["threads"]): r["ns_per_env_substep"] for r in result["scaling"]}
        for n in sorted({r["num_envs"] for r in result["scaling"]}):
            one, two = rows.get((n, 1)), rows.get((n, 2))
            if one is not None and two is not None:
                lines.append(f"| {n} | {one:.1f} | {two:.1f} | {one / two:.2f}x |")
    return "\n".join(lines)


if __name__ == "__main__":
    # OpenBLAS worker threads spin for a while after every matrix product of the NumPy
    # reference and take the second core from the Rust batch's 2-thread rows; they are
    # started when NumPy is imported, so the benchmark runs itself again without them.
    if os.environ.get("OPENBLAS_NUM_THREADS") != "1":
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
        os.execv(sys.executable, [sys.executable, "-m", "auv_gym.bench", *sys.argv[1:]])
    sys.exit(main())
