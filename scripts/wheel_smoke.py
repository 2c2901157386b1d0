"""The wheel's smoke test (run by scripts/wheel-check.sh in a fresh venv holding only the
wheel and its dependencies, with no cargo on PATH; no torch): every env makes, resets,
steps and resets with a suite case, and two classical controllers are compared on two
cases of each vehicle's validation suite."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import auv_gym
from auv_gym.suite import load_suite

assert shutil.which("cargo") is None, "cargo is on PATH: this would not test an install without Rust"
site = Path(auv_gym.__file__).resolve()
assert "site-packages" in site.parts, f"auv_gym imported from {site}, not from the installed wheel"
print(f"auv_gym from {site.parent}")

for env_id in auv_gym.ENV_IDS:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert np.all(np.isfinite(obs)) and np.isfinite(reward), env_id
    print(f"{env_id}: obs {obs.shape}, reward {reward:+.4f}")

for suite_name, controllers in (("depth-val-v2", ("ct-aftc-dzc-tuned", "ct-tuned")),
                                ("rov-val-v2", ("afsmc-tuned", "smc"))):
    suite = load_suite(suite_name)
    returns = {}
    for name in controllers:
        env = gym.make(suite.env_id, base_controller=name)
        total = 0.0
        for case in suite.cases[:2]:
            env.reset(options={"case": case})
            done = False
            while not done:
                _, reward, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
                total += reward
                done = terminated or truncated
        returns[name] = -total / 2  # the return is minus the benchmark objective J
    assert all(np.isfinite(j) for j in returns.values()) and len(set(returns.values())) == 2, returns
    print(f"{suite_name}, first 2 cases, mean J: " + ", ".join(f"{k} {v:.3f}" for k, v in returns.items()))
sys.exit(0)
