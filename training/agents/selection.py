"""Model selection by the benchmark's own score, not the agent's return.

Every evaluation scores the model being trained on the validation cases as the
comparison does (:func:`training.evaluation.rollout.suite_means`: J with the benchmark's
weights, whatever reward the agent trains on, success, IAE, TV) and appends a row to
the run's ``selection.json``. ``best/`` holds the model of the best row by
:func:`selection_key`: no lower success than the base controller alone on the same
cases (recorded in ``run.json`` as ``selection.required_success``; none without a
base), then the lowest J. Before any row meets the success, the smallest shortfall
wins. The variants table and the test comparison then read the same model
(``best/best_model.zip``), and ``best/selection.json`` says which evaluation it came
from. A resume point keeps the rows up to its step, like ``evaluations.npz``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from training import atomic
from training.agents.resume import SELECTION, read_rows, write_rows

SCORED = ("objective", "success", "iae", "iae_yaw", "total_variation", "terminated")
"""The suite means a row keeps."""


def selection_key(row: dict[str, float], required_success: float | None) -> tuple[float, float]:
    """(success shortfall against ``required_success``, J): lower is better."""
    shortfall = 0.0 if required_success is None else max(0.0, required_success - row["success"])
    return round(shortfall, 12), row["objective"]


def base_success(base: str | None, suite: Any, cases: int | None) -> float | None:
    """The base controller's mean success on the suite's first ``cases`` cases (None without a base)."""
    if base is None:
        return None
    from training.evaluation.policies import ClassicalPolicy
    from training.evaluation.rollout import suite_means

    return suite_means(ClassicalPolicy(base), suite, cases)["success"]


def benchmark_selection(out: Path, suite: Any, cases: int | None, env_kwargs: dict[str, Any], every: int,
                        required_success: float | None):
    """The SB3 callback: every ``every`` calls, one row, and ``best/`` replaced when the
    row is better by :func:`selection_key`. A resumed run continues the rows on disk."""
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    from training.evaluation.policies import ModelPolicy
    from training.evaluation.rollout import suite_means

    out = Path(out)

    class BenchmarkSelection(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.rows = read_rows(out / SELECTION)
            best = read_rows(out / "best" / SELECTION)
            self.best = best[0] if best else None

        def _on_step(self) -> bool:
            if self.n_calls % every:
                return True
            means = suite_means(ModelPolicy(self.model, env_kwargs), suite, cases)
            row = {"timesteps": int(self.num_timesteps), **{k: float(means[k]) for k in SCORED}}
            self.rows.append(row)
            write_rows(out / SELECTION, self.rows)
            if self.best is None or selection_key(row, required_success) < selection_key(self.best, required_success):
                self._save_best(row)
            return True

        def _save_best(self, row: dict[str, Any]) -> None:
            best = out / "best"
            best.mkdir(exist_ok=True)
            with atomic.atomic_path(best / "best_model.zip") as tmp:
                self.model.save(str(tmp))
            venv = self.model.get_env()
            if isinstance(venv, VecNormalize):
                with atomic.atomic_path(best / "vecnormalize.pkl") as tmp:
                    venv.save(str(tmp))
            write_rows(best / SELECTION, [row])
            self.best = row

    return BenchmarkSelection()
