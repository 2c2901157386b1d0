"""The learning algorithms ``training.train --algo`` offers, by name, and how a run
folder's model is loaded back (``run.json`` names its algorithm; older runs are PPO)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

ALGOS = ("ppo", "sac", "tqc", "recurrentppo")
"""PPO (stable-baselines3, the default), SAC (stable-baselines3), TQC and RecurrentPPO
(PPO with an LSTM policy, ``MlpLstmPolicy``; sb3-contrib)."""

OFF_POLICY = ("sac", "tqc")
RECURRENT = ("recurrentppo",)
"""Algorithms whose policy carries a state across the steps of an episode."""


def algo_class(name: str) -> Any:
    """The SB3 class of ``name``; a ValueError names the known algorithms."""
    if name == "ppo":
        from stable_baselines3 import PPO

        return PPO
    if name == "sac":
        from stable_baselines3 import SAC

        return SAC
    if name in ("tqc", "recurrentppo"):
        try:
            from sb3_contrib import TQC, RecurrentPPO
        except ImportError as err:  # pragma: no cover - the train extra installs it
            raise ImportError(f"--algo {name} needs sb3-contrib: pip install 'auv-gym[train]'") from err
        return TQC if name == "tqc" else RecurrentPPO
    raise ValueError(f"unknown algorithm {name!r}; choose one of {list(ALGOS)}")


def run_algo(run: dict[str, Any]) -> str:
    """The algorithm of a ``run.json`` record (runs from before ``--algo`` are PPO)."""
    return str(run.get("algo", "ppo"))


def model_files(run_dir: Path, best: bool = True) -> tuple[Path, Path | None]:
    """(model zip, VecNormalize statistics or None) of a run folder: the
    validation-selected ``best/`` model where it exists and ``best`` is set."""
    run_dir = Path(run_dir)
    if best and (run_dir / "best" / "best_model.zip").exists():
        folder, model = run_dir / "best", run_dir / "best" / "best_model.zip"
    else:
        folder, model = run_dir, run_dir / "model.zip"
    stats = folder / "vecnormalize.pkl"
    return model, stats if stats.exists() else None


def load_model(run_dir: Path, best: bool = True) -> tuple[Any, dict[str, Any], Path | None]:
    """(SB3 model on the CPU, run record, statistics file or None) of a run folder."""
    from training.agents.resume import read_run

    run = read_run(Path(run_dir))
    model_file, stats = model_files(run_dir, best)
    return algo_class(run_algo(run)).load(str(model_file), device="cpu"), run, stats


class DeterministicActor:
    """``model.predict(obs, deterministic=True)`` for one env at a time, carrying a
    recurrent policy's LSTM state from step to step; :meth:`reset` at each episode's
    start. For a feed-forward policy it is the plain prediction."""

    def __init__(self, model: Any) -> None:
        self.model = model
        self.recurrent = is_recurrent(model)
        self.reset()

    def reset(self) -> None:
        self.state: Any = None
        self.episode_start = np.ones((1,), dtype=bool)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        if not self.recurrent:
            return self.model.predict(obs, deterministic=True)[0]
        action, self.state = self.model.predict(obs, state=self.state, episode_start=self.episode_start,
                                                deterministic=True)
        self.episode_start = np.zeros((1,), dtype=bool)
        return action


def is_recurrent(model: Any) -> bool:
    """Whether ``model`` is a RecurrentPPO (its ``predict`` takes and returns a state)."""
    try:
        from sb3_contrib import RecurrentPPO
    except ImportError:  # pragma: no cover - the train extra installs it
        return False
    return isinstance(model, RecurrentPPO)


def with_base_warmup(cls: Any, noise: float, seed: int) -> Any:
    """``cls`` (SAC or TQC) whose warm-up (the first ``learning_starts`` steps) acts
    around the base controller, a ~ N(0, noise^2) clipped to [-1, 1], instead of
    uniformly over the action space: the critic first learns the base's own
    transitions, and no uniform-noise episode of a residual agent is wasted."""
    rng = np.random.default_rng(seed)

    class BaseWarmup(cls):  # type: ignore[misc, valid-type]
        def _sample_action(self, learning_starts, action_noise=None, n_envs=1):
            if self.num_timesteps >= learning_starts:
                return super()._sample_action(learning_starts, action_noise, n_envs)
            shape = (n_envs, *self.action_space.shape)
            action = np.clip(rng.normal(0.0, noise, shape), -1.0, 1.0).astype(np.float32)
            return action, action

    BaseWarmup.__name__ = BaseWarmup.__qualname__ = cls.__name__
    return BaseWarmup


def zero_mean_init(model: Any, log_std: float | None = None) -> None:
    """Start an off-policy (SAC/TQC) residual agent at the base controller: the
    actor's mean layer scaled to 1 % with zero bias, so the initial mean action is ~0
    (PPO's own initialization already does this), and the state-dependent log std
    starting at ``log_std`` (its layer's bias)."""
    import torch

    with torch.no_grad():
        model.actor.mu.weight.mul_(0.01)
        model.actor.mu.bias.zero_()
        if log_std is not None:
            model.actor.log_std.weight.mul_(0.01)
            model.actor.log_std.bias.fill_(log_std)
