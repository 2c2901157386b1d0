"""What ``training.train --resume`` continues from: a run folder's model, VecNormalize
statistics and replay buffer, its ``completed_timesteps`` in ``run.json``, and the
evaluation history. ``train`` saves it at every checkpoint; a sweep trial saves it
before each report to Ray Tune."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np


def save_state(model: Any, out: Path) -> None:
    """The model, its VecNormalize statistics, and for off-policy algorithms the replay buffer."""
    from stable_baselines3.common.vec_env import VecNormalize

    model.save(str(out / "model.zip"))
    venv = model.get_env()
    if isinstance(venv, VecNormalize):
        venv.save(str(out / "vecnormalize.pkl"))
    if hasattr(model, "replay_buffer") and model.replay_buffer is not None:
        model.save_replay_buffer(str(out / "replay_buffer.pkl"))


def save_progress(model: Any, out: Path) -> None:
    """:func:`save_state` and the timesteps done so far in ``run.json``."""
    save_state(model, out)
    record = json.loads((out / "run.json").read_text())
    record["completed_timesteps"] = int(model.num_timesteps)
    (out / "run.json").write_text(json.dumps(record, indent=2))


def continue_evaluations(evaluation: Any, path: Path) -> None:
    """Give a resumed run's EvalCallback the evaluations so far, so ``best/`` is
    replaced only by a better model and ``evaluations.npz`` keeps its history."""
    if not path.exists():
        return
    with np.load(path) as data:
        timesteps, results, lengths = data["timesteps"], data["results"], data["ep_lengths"]
    evaluation.evaluations_timesteps = [int(t) for t in timesteps]
    evaluation.evaluations_results = [list(r) for r in results]
    evaluation.evaluations_length = [list(r) for r in lengths]
    if len(results):
        evaluation.best_mean_reward = float(np.max(np.mean(results, axis=1)))


def save_for_resume(out: Path, every: int):
    """An SB3 callback: every ``every`` calls, :func:`save_progress`, so an interrupted
    run loses at most one checkpoint interval."""
    from stable_baselines3.common.callbacks import BaseCallback

    class SaveForResume(BaseCallback):
        def _on_step(self) -> bool:
            if self.n_calls % every == 0:
                save_progress(self.model, out)
            return True

    return SaveForResume()
