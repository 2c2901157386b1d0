"""Write the policy-export fixtures of ``rust/auv-core/tests/policy_fixtures.rs``.

    PYTHONPATH=. python scripts/make_policy_fixtures.py

Two exports (``training.export``) with SB3's own actions on 128 observations each
(``expected.safetensors``: ``obs`` [128, obs_dim] and ``action`` [128, action_dim],
float32, from ``predict(normalize(obs), deterministic=True)``):

- ``ppo-residual-s0``: the shipped PPO residual agent (``training/pretrained/residual-s0``);
- ``sac-saturating``: an untrained SAC [64, 64] agent on the residual ``AUVDepth-v1``
  with its output layer scaled up, so most actions sit deep in the tanh squash, and
  small variances on some channels, so observations normalize past the clip.

The Rust test runs the exports with ``MlpPolicy``; ``tests/test_export.py`` runs the ONNX
files with onnxruntime (and the exports through the binding).
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "rust" / "auv-core" / "tests" / "fixtures"
N_OBS = 128


def sac_run(folder: Path) -> Path:
    import gymnasium as gym
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import auv_gym  # noqa: F401

    kwargs = {"base_controller": "ct-aftc-dzc", "action_mode": "force"}
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("AUVDepth-v1", **kwargs)]))
    rng = np.random.default_rng(5)
    dim = venv.observation_space.shape[0]
    venv.obs_rms.mean = rng.normal(0.0, 0.5, dim)
    venv.obs_rms.var = rng.uniform(0.01, 2.0, dim)
    venv.obs_rms.var[::4] = 1e-3
    model = SAC("MlpPolicy", venv, policy_kwargs={"net_arch": [64, 64]}, buffer_size=100, seed=5,
                device="cpu")
    with torch.no_grad():
        model.policy.actor.mu.weight.mul_(10.0)
    folder.mkdir(parents=True)
    model.save(str(folder / "model.zip"))
    venv.save(str(folder / "vecnormalize.pkl"))
    run = {"env_id": "AUVDepth-v1", "base": "ct-aftc-dzc", "residual_mode": "force", "env_kwargs": kwargs,
           "hyperparams": {}, "algo": "sac"}
    (folder / "run.json").write_text(json.dumps(run))
    return folder


def write(name: str, run_dir: Path, seed: int) -> None:
    from safetensors.numpy import save_file

    from training.agents.algorithms import load_model
    from training.export import export, load_normalizer

    dest = OUT / name
    shutil.rmtree(dest, ignore_errors=True)
    export(run_dir, dest)
    manifest = json.loads((dest / "policy.json").read_text())
    inside = run_dir.is_relative_to(ROOT)
    manifest["source"]["run_dir"] = str(run_dir.relative_to(ROOT)) if inside else "<tmp>"
    (dest / "policy.json").write_text(json.dumps(manifest, indent=2) + "\n")
    model, run, stats = load_model(run_dir)
    normalizer = load_normalizer(stats, run["env_id"], run["env_kwargs"])
    rng = np.random.default_rng(seed)
    dim = model.observation_space.shape[0]
    obs = np.concatenate([rng.uniform(-5, 5, (N_OBS // 2, dim)), rng.normal(0, 40, (N_OBS // 2, dim))])
    obs = obs.astype(np.float32)
    action = model.predict(normalizer.normalize_obs(obs), deterministic=True)[0].astype(np.float32)
    save_file({"obs": obs, "action": action}, str(dest / "expected.safetensors"))
    print(f"{dest}: |action| >= 0.999 for {(np.abs(action) >= 0.999).mean():.0%}")


def main() -> int:
    write("ppo-residual-s0", ROOT / "training" / "pretrained" / "residual-s0", seed=1)
    with tempfile.TemporaryDirectory() as tmp:
        write("sac-saturating", sac_run(Path(tmp) / "sac"), seed=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
