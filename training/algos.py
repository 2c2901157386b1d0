"""The learning algorithms ``training.train --algo`` offers, by name, and how a run
folder's model is loaded back (``run.json`` names its algorithm; older runs are PPO)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

ALGOS = ("ppo", "sac", "tqc")
"""PPO (stable-baselines3, the default), SAC (stable-baselines3) and TQC (sb3-contrib)."""

OFF_POLICY = ("sac", "tqc")


def algo_class(name: str) -> Any:
    """The SB3 class of ``name``; a ValueError names the known algorithms."""
    if name == "ppo":
        from stable_baselines3 import PPO

        return PPO
    if name == "sac":
        from stable_baselines3 import SAC

        return SAC
    if name == "tqc":
        try:
            from sb3_contrib import TQC
        except ImportError as err:  # pragma: no cover - the train extra installs it
            raise ImportError("--algo tqc needs sb3-contrib: pip install 'auv-gym[train]'") from err
        return TQC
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
    run = json.loads((Path(run_dir) / "run.json").read_text())
    model_file, stats = model_files(run_dir, best)
    return algo_class(run_algo(run)).load(str(model_file), device="cpu"), run, stats
