"""Train SB3 PPO on an auv-gym env, from scratch or residual on a classical controller.

    python -m training.train --env AUVDepth-v0 --base ct-aftc-dzc --seed 0 --out runs/residual-s0
    python -m training.train --env AUVDepth-v0 --seed 0 --timesteps 200000 --out runs/scratch-s0
    python -m training.train --resume runs/residual-s0 --timesteps 100000

The run folder holds ``run.json`` (resolved hyperparameters, env kwargs, seeds,
versions), ``model.zip`` with ``vecnormalize.pkl`` beside it, ``best/`` (the
EvalCallback's best model on the validation suite, with its statistics),
``checkpoints/``, ``evaluations.npz``, ``monitor.csv`` and TensorBoard logs in ``tb/``.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import auv_gym
from auv_gym import registry
from auv_gym.suite import load_suite
from training import hyperparams

# Training episodes are drawn from Rust streams seeded here; suite cases use seeds >= 1e6.
TRAIN_SEED_STRIDE = 1000


class FixedCase(gym.Wrapper):
    """Always resets to the same case: a validation env that every evaluation replays."""

    def __init__(self, env: gym.Env, seed: int) -> None:
        super().__init__(env)
        self.case_seed = seed

    def reset(self, *, seed=None, options=None):
        return self.env.reset(seed=self.case_seed, options=options)


def make_eval_env(env_id: str, suite_name: str, env_kwargs: dict[str, Any], limit: int | None = None):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    suite = load_suite(suite_name)
    cases = suite.cases[:limit] if limit else suite.cases

    def factory(case):
        return lambda: FixedCase(case.make_env(env_id, **env_kwargs), case.seed)

    # VecMonitor like the training env, so EvalCallback can sync VecNormalize statistics.
    return VecMonitor(DummyVecEnv([factory(c) for c in cases])), len(cases)


def train(
    out: Path,
    env_id: str = "AUVDepth-v0",
    base: str | None = None,
    residual_mode: str = "force",
    seed: int = 0,
    timesteps: int | None = None,
    hyperparams_file: Path = hyperparams.DEFAULT_FILE,
    eval_suite: str | None = None,
    eval_cases: int | None = None,
    eval_freq: int = 20_000,
    checkpoint_freq: int = 100_000,
    progress_bar: bool = False,
    env_kwargs: dict[str, Any] | None = None,
    resume: bool = False,
    verbose: int = 0,
) -> Path:
    """Train one agent into ``out``; returns the run folder."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from auv_gym.sb3 import make_sb3_vec_env

    torch.set_num_threads(1)
    out = Path(out)
    if resume:
        run = json.loads((out / "run.json").read_text())
        env_id, base, residual_mode, seed = run["env_id"], run["base"], run["residual_mode"], run["seed"]
        env_kwargs = run["env_kwargs"]
        params = run["hyperparams"]
        eval_suite = eval_suite or run["eval_suite"]
    else:
        params = hyperparams.load(env_id, residual=base is not None, path=hyperparams_file)
        env_kwargs = dict(env_kwargs or {})
        if base is not None:
            env_kwargs.update(base_controller=base, residual_mode=residual_mode)
    if eval_suite is None:
        suites = registry.spec(env_id).suites
        if "val" not in suites:
            raise SystemExit(f"{env_id} has no validation suite; pass --eval-suite")
        eval_suite = suites["val"]
    total = int(timesteps if timesteps is not None else params["n_timesteps"])
    n_envs = int(params["n_envs"])
    out.mkdir(parents=True, exist_ok=True)
    venv = VecMonitor(make_sb3_vec_env(env_id, n_envs, seed=seed * TRAIN_SEED_STRIDE, **env_kwargs), str(out / "monitor.csv"))
    eval_env, n_eval = make_eval_env(env_id, eval_suite, env_kwargs, eval_cases)
    if params.get("normalize", False):
        if resume and (out / "vecnormalize.pkl").exists():
            venv = VecNormalize.load(str(out / "vecnormalize.pkl"), venv)
        else:
            venv = VecNormalize(venv, gamma=params.get("gamma", 0.99))
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    if resume:
        model = PPO.load(str(out / "model.zip"), env=venv, device="cpu")
    else:
        model = PPO(
            params["policy"], venv, seed=seed, device="cpu", verbose=verbose,
            tensorboard_log=str(out / "tb"), **hyperparams.ppo_kwargs(params),
        )
    record = {
        "env_id": env_id,
        "base": base,
        "residual_mode": residual_mode,
        "seed": seed,
        "train_env_seed": seed * TRAIN_SEED_STRIDE,
        "env_kwargs": env_kwargs,
        "hyperparams": params,
        "timesteps": total + (json.loads((out / "run.json").read_text())["timesteps"] if resume else 0),
        "eval_suite": eval_suite,
        "eval_cases": n_eval,
        "versions": _versions(),
    }
    (out / "run.json").write_text(json.dumps(record, indent=2))
    per_env = max(1, eval_freq // n_envs)
    callbacks = CallbackList([
        EvalCallback(eval_env, n_eval_episodes=n_eval, eval_freq=per_env, deterministic=True,
                     best_model_save_path=str(out / "best"), log_path=str(out), verbose=0,
                     callback_on_new_best=_save_best_normalization(out)),
        CheckpointCallback(max(1, checkpoint_freq // n_envs), str(out / "checkpoints"), save_vecnormalize=True),
    ])
    start = time.perf_counter()
    model.learn(total_timesteps=total, callback=callbacks, progress_bar=progress_bar,
                reset_num_timesteps=not resume, tb_log_name="ppo")
    model.save(str(out / "model.zip"))
    if isinstance(venv, VecNormalize):
        venv.save(str(out / "vecnormalize.pkl"))
    record["wall_time_s"] = time.perf_counter() - start + (record.get("wall_time_s", 0.0))
    (out / "run.json").write_text(json.dumps(record, indent=2))
    venv.close()  # flushes and closes monitor.csv
    eval_env.close()
    return out


def _save_best_normalization(out: Path):
    """The ``callback_on_new_best`` of the EvalCallback: saves the training env's
    VecNormalize statistics (the ones the evaluation just used) beside the new best
    model. Built lazily, so SB3 is imported only when training."""
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    class SaveBestNormalization(BaseCallback):
        def _on_step(self) -> bool:
            if isinstance(self.training_env, VecNormalize):
                self.training_env.save(str(out / "best" / "vecnormalize.pkl"))
            return True

    return SaveBestNormalization()


def _versions() -> dict[str, str]:
    import stable_baselines3
    import torch

    return {
        "auv_gym": auv_gym.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gym.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m training.train", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--env", default="AUVDepth-v0")
    p.add_argument("--base", default=None, help="base controller for residual RL (e.g. ct-aftc-dzc)")
    p.add_argument("--residual-mode", default="force", choices=["force", "reference", "gains"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timesteps", type=int, default=None, help="default: n_timesteps of the YAML")
    p.add_argument("--hyperparams", type=Path, default=hyperparams.DEFAULT_FILE)
    p.add_argument("--eval-suite", default=None, help="default: the env's validation suite (registry)")
    p.add_argument("--eval-cases", type=int, default=None, help="use only the first N validation cases")
    p.add_argument("--eval-freq", type=int, default=20_000, help="timesteps between evaluations")
    p.add_argument("--checkpoint-freq", type=int, default=100_000)
    p.add_argument("--env-kwargs", type=json.loads, default={}, help="JSON object of gymnasium.make keywords")
    p.add_argument("--progress-bar", action="store_true")
    p.add_argument("--resume", type=Path, default=None, help="continue the run in this folder")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    if args.resume is None and args.out is None:
        p.error("--out is required unless --resume is given")
    run = train(
        args.resume or args.out, env_id=args.env, base=args.base, residual_mode=args.residual_mode, seed=args.seed,
        timesteps=args.timesteps, hyperparams_file=args.hyperparams, eval_suite=args.eval_suite,
        eval_cases=args.eval_cases, eval_freq=args.eval_freq, checkpoint_freq=args.checkpoint_freq,
        progress_bar=args.progress_bar, env_kwargs=args.env_kwargs, resume=args.resume is not None,
    )
    print(f"trained: {run}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
