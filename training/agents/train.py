"""Train an SB3 agent (PPO by default, SAC, TQC or RecurrentPPO with ``--algo``) on an
auv-gym env, from scratch or residual on a classical controller.

    python -m training.train --env AUVDepth-v0 --base ct-aftc-dzc --seed 0 --out runs/residual-s0
    python -m training.train --env AUVDepth-v1 --base ct-aftc-tuned --residual-mode gains --out runs/g-s0
    python -m training.train --env ROVPositioning-v1 --base afsmc-tuned --algo sac --out runs/rov-sac-s0
    python -m training.train --env AUVDepth-v0 --seed 0 --timesteps 200000 --out runs/scratch-s0
    python -m training.train --env AUVDepth-v2 --base ct-realistic-tuned --history 4 --out runs/h4-s0
    python -m training.train --env AUVDepth-v2 --base ct-realistic-tuned --algo recurrentppo --out runs/lstm-s0
    python -m training.train --resume runs/residual-s0 --timesteps 100000

Hyperparameters come from ``training/hyperparams/{algo}.yml`` (rl-zoo3's schema, keyed by env
id, with ``<id>-residual`` overrides). Residual agents start at the base controller:
a ~zero initial mean action, and for SAC/TQC a warm-up of ``learning_starts`` steps
acting around the base (``warmup_noise``) instead of uniformly at random.

What one observation cannot show (a delay, a drifting bias, a failed thruster) the
policy sees over time in one of two ways: an observation history (``--history N``, the
env's ``observation.history``: the N earlier observations, previous actions included,
follow the current one; recorded in the run's env keywords, so evaluation and export
use it too) or a recurrent policy (``--algo recurrentppo``, an LSTM whose state starts
afresh with each episode).

The run folder holds ``run.json`` (resolved hyperparameters, env kwargs, seeds,
versions, ``format_version``), ``model.zip`` with ``vecnormalize.pkl`` beside it,
``best/`` (the model with the best validation-suite J among those that succeed as often
as the base, with its statistics: :mod:`training.agents.selection`), ``selection.json``
(the benchmark's scores at every evaluation), ``checkpoints/``, ``evaluations.npz`` (the
agent's own return at every evaluation), ``monitor.csv``, TensorBoard logs
in ``tb/``, and the resume points ``resume/`` named by ``resume.json``
(:mod:`training.agents.resume`: a kill at any moment loses at most one checkpoint
interval).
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
from training.agents import hyperparameters
from training.agents.algorithms import (
    ALGOS,
    OFF_POLICY,
    algo_class,
    run_algo,
    with_base_warmup,
    zero_mean_init,
)
from training.agents.selection import base_success, benchmark_selection
from training.agents.resume import (
    clean_partials,
    continue_evaluations,
    load_point,
    read_run,
    resume_points,
    restore_point,
    save_for_resume,
    save_progress,
    save_state,
    write_run,
)

# Training episodes are drawn from Rust streams seeded here; suite cases use seeds >= 1e6.
TRAIN_SEED_STRIDE = 1000
DEFAULT_EVAL_FREQ, DEFAULT_CHECKPOINT_FREQ = 20_000, 100_000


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
    algo: str = "ppo",
    hyperparams_file: Path | None = None,
    overrides: dict[str, Any] | None = None,
    eval_suite: str | None = None,
    eval_cases: int | None = None,
    eval_freq: int | None = None,
    checkpoint_freq: int | None = None,
    progress_bar: bool = False,
    env_kwargs: dict[str, Any] | None = None,
    resume: bool = False,
    verbose: int = 0,
    callback: Any = None,
    time_budget_s: float | None = None,
    untuned: bool = False,
    history: int | None = None,
) -> Path:
    """Train one agent into ``out``; returns the run folder. ``overrides`` replace
    hyperparameters of the YAML entry (e.g. a tuning trial's); ``callback`` is an
    extra SB3 callback (e.g. a tuning trial's pruner). ``time_budget_s`` stops the
    run after that much training wall time (for comparisons at equal wall-clock time);
    ``untuned`` ignores the YAML's tuned ``<id>-residual-<mode>`` entry; ``history``
    sets the env's ``observation.history`` (over the YAML's and ``env_kwargs``')."""
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from auv_gym.sb3 import make_sb3_vec_env

    torch.set_num_threads(1)
    out = Path(out)
    previous: dict[str, Any] = {}
    if resume:
        run = previous = read_run(out)
        env_id, base, residual_mode, seed = run["env_id"], run["base"], run["residual_mode"], run["seed"]
        algo = run_algo(run)
        env_kwargs = auv_gym.migrate_config(env_id, run["env_kwargs"])  # recorded before a key was renamed
        params = run["hyperparams"]
        eval_suite = eval_suite or run["eval_suite"]
        # A resumed run keeps its schedule unless told otherwise (format-0 runs did not record it).
        eval_freq = eval_freq or run.get("eval_freq")
        checkpoint_freq = checkpoint_freq or run.get("checkpoint_freq")
        eval_cases = eval_cases or run.get("eval_cases")
    else:
        if algo not in ALGOS:
            raise SystemExit(f"unknown algorithm {algo!r}; choose one of {list(ALGOS)}")
        path = hyperparams_file or hyperparameters.default_file(algo)
        params = {**hyperparameters.load(env_id, residual=base is not None, path=path,
                                     mode=None if untuned else residual_mode),
                  **(overrides or {})}
        env_kwargs = _merge(params.get("env_kwargs") or {}, env_kwargs or {})
        if history is not None:
            env_kwargs = _merge(env_kwargs, {"observation": {"history": int(history)}})
        if base is not None:
            env_kwargs.update(base_controller=base, **registry.spec(env_id).residual(residual_mode).kwargs)
    if eval_suite is None:
        suites = registry.spec(env_id).suites
        if "val" not in suites:
            raise SystemExit(f"{env_id} has no validation suite; pass --eval-suite")
        eval_suite = suites["val"]
    eval_freq = int(eval_freq or DEFAULT_EVAL_FREQ)
    checkpoint_freq = int(checkpoint_freq or DEFAULT_CHECKPOINT_FREQ)
    n_envs = int(params["n_envs"])
    out.mkdir(parents=True, exist_ok=True)
    # Lean info: nothing in training reads the per-step diagnostics (VecMonitor and SB3
    # need only what lean keeps); the evaluation env below keeps full info.
    training_env = make_sb3_vec_env(env_id, n_envs, seed=seed * TRAIN_SEED_STRIDE, info="lean", **env_kwargs)
    monitored = VecMonitor(training_env, None if resume else str(out / "monitor.csv"))
    if resume:
        monitored.results_writer = _appending_monitor(out / "monitor.csv", env_id)
    eval_env, n_eval = make_eval_env(env_id, eval_suite, env_kwargs, eval_cases)
    suite = load_suite(eval_suite)
    if "selection" in previous:
        required_success = previous["selection"]["required_success"]
    else:
        required_success = base_success(base, suite, n_eval)

    def normalized(point: Path | None):
        """The training env, with the statistics of resume point ``point`` if it has them."""
        if not params.get("normalize", False):
            return monitored
        if point is not None and (point / "vecnormalize.pkl").exists():
            return VecNormalize.load(str(point / "vecnormalize.pkl"), monitored)
        return VecNormalize(monitored, gamma=params.get("gamma", 0.99))

    if params.get("normalize", False):
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    cls = algo_class(algo)
    if algo in OFF_POLICY and base is not None:
        cls = with_base_warmup(cls, float(params.get("warmup_noise", 0.1)), seed)
    if resume:
        clean_partials(out)
    continuing = resume and bool(resume_points(out))
    if resume and not continuing:
        # Stopped before its first checkpoint: nothing to continue, so it starts again
        # with its recorded settings (and none of the aborted attempt's evaluations).
        restore_point(None, out, 0)
    if continuing:
        model, point = load_point(cls, out, normalized)
        venv = model.get_env()
        if algo in OFF_POLICY and (point / "replay_buffer.pkl").exists():
            model.load_replay_buffer(str(point / "replay_buffer.pkl"))
        restore_point(point, out, int(model.num_timesteps))
    else:
        venv = normalized(None)
        model = cls(
            params["policy"], venv, seed=seed, device="cpu", verbose=verbose,
            tensorboard_log=str(out / "tb"), **hyperparameters.algo_kwargs(params),
        )
        if algo in OFF_POLICY and base is not None:
            zero_mean_init(model, params.get("residual_log_std"))
    if resume:
        # More steps when asked, else the rest of the interrupted run's target.
        target = model.num_timesteps + timesteps if timesteps is not None else int(previous["timesteps"])
    else:
        target = int(timesteps if timesteps is not None else params["n_timesteps"])
    remaining = max(0, target - model.num_timesteps)
    record = {
        "env_id": env_id,
        "algo": algo,
        "base": base,
        "residual_mode": residual_mode,
        "seed": seed,
        "train_env_seed": seed * TRAIN_SEED_STRIDE,
        "env_kwargs": env_kwargs,
        "hyperparams": params,
        "timesteps": target,
        "eval_suite": eval_suite,
        "eval_cases": n_eval,
        "eval_freq": eval_freq,
        "checkpoint_freq": checkpoint_freq,
        "selection": {"score": "the validation suite's mean J (the benchmark's weights)",
                      "required_success": required_success},
        "versions": _versions(),
    }
    write_run(out, record)
    per_env = max(1, eval_freq // n_envs)
    # The agent's own return, for its learning curve; best/ is chosen by the benchmark's score.
    evaluation = EvalCallback(eval_env, n_eval_episodes=n_eval, eval_freq=per_env, deterministic=True,
                              log_path=str(out), verbose=0)
    selection = benchmark_selection(out, suite, n_eval, env_kwargs, per_env, required_success)
    checkpoints = CheckpointCallback(max(1, checkpoint_freq // n_envs), str(out / "checkpoints"), save_vecnormalize=True)
    saver = save_for_resume(out, max(1, checkpoint_freq // n_envs))
    if resume:
        continue_evaluations(evaluation, out / "evaluations.npz")
        # The schedules are absolute: a resumed run evaluates and saves at the same
        # steps as one that was never stopped.
        for scheduled in (evaluation, selection, checkpoints, saver, *([callback] if callback is not None else [])):
            scheduled.n_calls = int(model.num_timesteps) // n_envs
    callbacks = CallbackList([
        evaluation,
        selection,
        checkpoints,
        saver,
        *([callback] if callback is not None else []),
        *([_TimeBudget(time_budget_s)] if time_budget_s is not None else []),
    ])
    start = time.perf_counter()
    try:
        model.learn(total_timesteps=remaining, callback=callbacks, progress_bar=progress_bar,
                    reset_num_timesteps=not resume, tb_log_name=algo)
        save_progress(model, out)  # the final state is the point a later --resume continues
        save_state(model, out)
        record["wall_time_s"] = time.perf_counter() - start + float(previous.get("wall_time_s", 0.0))
        record["completed_timesteps"] = int(model.num_timesteps)
        if time_budget_s is not None:
            record["time_budget_s"] = time_budget_s
        write_run(out, record)
    finally:  # also when a callback stops the run (a pruned tuning trial)
        venv.close()  # flushes and closes monitor.csv
        eval_env.close()
    return out


def _appending_monitor(path: Path, env_id: str):
    """A resumed run's episode log: ``monitor.csv`` continued (a line a kill cut short
    removed first), or started if there is none."""
    from stable_baselines3.common.monitor import ResultsWriter

    if not path.exists():
        return ResultsWriter(str(path), header={"t_start": time.time(), "env_id": env_id})
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        path.write_bytes(data[: data.rfind(b"\n") + 1])
    return ResultsWriter(str(path), override_existing=False)


def _merge(base: dict[str, Any], top: dict[str, Any]) -> dict[str, Any]:
    """``top`` over ``base``, nested dicts merged key by key."""
    out = dict(base)
    for key, value in top.items():
        out[key] = _merge(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def _TimeBudget(seconds: float):
    """Stops training once ``seconds`` of wall time have passed since it started."""
    from stable_baselines3.common.callbacks import BaseCallback

    class TimeBudget(BaseCallback):
        def _on_training_start(self) -> None:
            self.start = time.perf_counter()

        def _on_step(self) -> bool:
            return time.perf_counter() - self.start < seconds

    return TimeBudget()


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
    p.add_argument("--residual-mode", default=None,
                   help="the env's residual modes (registry): AUV force|reference|gains, ROV force|thrusters|gains; "
                        "default: the env's first")
    p.add_argument("--algo", default="ppo", choices=ALGOS)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timesteps", type=int, default=None, help="default: n_timesteps of the YAML")
    p.add_argument("--hyperparams", type=Path, default=None, help="default: training/hyperparams/{algo}.yml")
    p.add_argument("--params", nargs="*", default=[], metavar="KEY=VALUE",
                   help="override hyperparameters of the YAML entry, values in YAML (e.g. learning_starts=1000)")
    p.add_argument("--eval-suite", default=None, help="default: the env's validation suite (registry)")
    p.add_argument("--eval-cases", type=int, default=None, help="use only the first N validation cases")
    p.add_argument("--eval-freq", type=int, default=None,
                   help=f"timesteps between evaluations (default {DEFAULT_EVAL_FREQ}, or the resumed run's)")
    p.add_argument("--checkpoint-freq", type=int, default=None,
                   help=f"timesteps between checkpoints and resume points (default {DEFAULT_CHECKPOINT_FREQ}, "
                        "or the resumed run's)")
    p.add_argument("--untuned", action="store_true", help="ignore the tuned <env>-residual-<mode> entry of the YAML")
    p.add_argument("--time-budget", type=float, default=None, metavar="SECONDS",
                   help="stop after this much training wall time (equal wall-clock comparisons)")
    p.add_argument("--env-kwargs", type=json.loads, default={}, help="JSON object of gymnasium.make keywords")
    p.add_argument("--history", type=int, default=None, metavar="N",
                   help="observe the N earlier observations too (the env's observation.history, 0..32)")
    p.add_argument("--progress-bar", action="store_true")
    p.add_argument("--resume", type=Path, default=None, help="continue the run in this folder")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    if args.resume is None and args.out is None:
        p.error("--out is required unless --resume is given")
    mode = args.residual_mode or next(iter(registry.spec(args.env).residual_variants), "force")
    run = train(
        args.resume or args.out, env_id=args.env, base=args.base, residual_mode=mode, seed=args.seed,
        timesteps=args.timesteps, algo=args.algo, hyperparams_file=args.hyperparams,
        overrides=hyperparameters.parse_overrides(args.params), time_budget_s=args.time_budget,
        untuned=args.untuned, history=args.history, eval_suite=args.eval_suite,
        eval_cases=args.eval_cases, eval_freq=args.eval_freq, checkpoint_freq=args.checkpoint_freq,
        progress_bar=args.progress_bar, env_kwargs=args.env_kwargs, resume=args.resume is not None,
    )
    print(f"trained: {run}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
