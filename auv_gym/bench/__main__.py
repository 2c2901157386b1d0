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
from auv_gym.vector import AUVDepthVectorEnv

PAPER = auv_gym.default_config("AUVDepth-v0", "paper")
TARGETS = {"G1": (">=", 12.0), "G2": ("<=", 1.05), "G3": ("<=", 1.5), "G4": (">=", 10.0), "G6": ("<=", 0.01)}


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
    python_call = timed(lambda: s["vec"].step(zeros), reps)
    native_call = s["vec"].time_native_steps(reps) / reps
    out["G2"] = python_call / native_call
    single = 20 * reps
    out["rust_env_s_per_step"] = timed(s["rust_step"], single)
    out["noop_env_s_per_step"] = timed(s["noop_step"], single)
    out["G3"] = out["rust_env_s_per_step"] / out["noop_env_s_per_step"]
    out["python_env_s_per_step"] = timed(s["python_step"], max(2, single // 20))
    out["G4"] = out["python_env_s_per_step"] / timed(s["rust_step"], single)
    for key, batch in s["physics"].items():
        out[f"ns_per_env_substep[{key}]"] = batch.time_native_steps(reps) / (reps * n * 50) * 1e9
    return out


def build(n: int) -> dict[str, Any]:
    s: dict[str, Any] = {}
    s["numpy"] = NumpyRemusBatch(PAPER, n)
    s["vec"] = AUVDepthVectorEnv(n, scenario="paper")
    s["vec"].reset(seed=0)
    rust = gym.make("AUVDepth-v0", scenario="paper")
    rust.reset(seed=0)
    for env_id, entry in (("AUVBenchNoop-v0", NoopEnv), ("AUVBenchPythonDepth-v0", PythonDepthEnv)):
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry)
    noop = gym.make("AUVBenchNoop-v0")
    noop.reset(seed=0)
    py = gym.make("AUVBenchPythonDepth-v0", config=PAPER)
    py.reset(seed=0)
    s["rust_step"], s["noop_step"], s["python_step"] = single_env_step(rust), single_env_step(noop), single_env_step(py)
    s["physics"] = {}
    for base in ("none", "ct-aftc-dzc"):
        for threads in (1, 2):
            v = AUVDepthVectorEnv(n, scenario="paper", base_controller=base, threads=threads)
            v.reset(seed=0)
            s["physics"][f"{base}, {threads} thread{'s' if threads > 1 else ''}"] = v
    return s


def ppo_env_share(iterations: int, n_steps: int, batch_size: int, n_epochs: int) -> list[float]:
    """Per PPO iteration, the share of wall time spent in the env's step_wait."""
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

    venv = Timed(VecMonitor(AUVDepthSB3VecEnv(8, seed=0)))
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
    args = parser.parse_args(argv)
    n, reps, rounds = (16, 2, 2) if args.quick else (args.num_envs, 10, max(7, args.rounds))
    state = build(n)
    per_round = [measure_round(state, n, reps) for _ in range(rounds)]
    medians = {k: statistics.median(r[k] for r in per_round) for k in per_round[0]}
    if not args.skip_ppo:
        if args.quick:
            shares = ppo_env_share(iterations=2, n_steps=16, batch_size=32, n_epochs=1)
        else:
            shares = ppo_env_share(iterations=rounds, n_steps=2048, batch_size=64, n_epochs=10)
        medians["G6"] = statistics.median(shares)
    result = {"machine": machine(), "num_envs": n, "rounds": rounds, "quick": args.quick, "medians": medians}
    print(report(result))
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=2))
    return 0


def report(result: dict[str, Any]) -> str:
    m = result["medians"]
    lines = [
        f"auv-gym benchmark on {result['machine']['cpu']} ({result['machine']['cores']} cores), "
        f"N = {result['num_envs']}, medians of {result['rounds']} rounds" + (" [QUICK: not meaningful]" if result["quick"] else ""),
        "",
        "| figure | meaning | value | target |",
        "|---|---|---|---|",
    ]
    meaning = {
        "G1": "NumPy batched reference / Rust batch, per env-step",
        "G2": "Rust batch called from Python / the same loop inside Rust",
        "G3": "Rust env via gymnasium.make / no-op env via gymnasium.make",
        "G4": "pure-Python reference env / Rust env, both via gymnasium.make",
        "G6": "share of SB3 PPO wall time spent stepping the env (8 envs, 1 torch thread)",
    }
    for key, text in meaning.items():
        if key not in m:
            continue
        op, target = TARGETS[key]
        value = f"{m[key] * 100:.2f} %" if key == "G6" else f"{m[key]:.2f}"
        tgt = f"{op} {target * 100:.0f} %" if key == "G6" else f"{op} {target}"
        lines.append(f"| {key} | {text} | {value} | {tgt} |")
    for key, value in m.items():
        if key.startswith("ns_per_env_substep"):
            label = key[len("ns_per_env_substep") :]
            lines.append(f"| physics {label} | ns per env per 1 ms substep | {value:.1f} | <= 100 (1 thread, no controller) |")
    lines.append("")
    lines.append(
        f"single env step: Rust {m['rust_env_s_per_step'] * 1e6:.1f} us, no-op {m['noop_env_s_per_step'] * 1e6:.1f} us, "
        f"pure Python {m['python_env_s_per_step'] * 1e6:.0f} us; batch per env-step: Rust "
        f"{m['rust_batch_s_per_env_step'] * 1e6:.2f} us, NumPy {m['numpy_batch_s_per_env_step'] * 1e6:.2f} us"
    )
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
