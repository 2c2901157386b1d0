"""The tuning score of a learned agent (``training.tune``, the Ray tuner, the analysis
tools): the benchmark's own metrics on a validation suite, relative to the base
controller alone on the same cases,

    score = IAE / IAE_base + 2 max(0, TV / TV_base - 1) + terminations + success deficit

(IAE includes the yaw IAE on the ROV), so a trial wins by tracking better without more
total variation, which is the benchmark's target rather than the agent's reward."""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_gym.suite import Suite
from training.evaluation.policies import Policy
from training.evaluation.rollout import case_metrics, run_case

TV_PENALTY = 2.0


class ModelPolicy(Policy):
    """A model being trained, acting deterministically on normalized observations."""

    def __init__(self, model: Any, env_kwargs: dict[str, Any]) -> None:
        super().__init__(label="trial", env_kwargs=env_kwargs)
        self.model = model
        venv = model.get_env()
        self.normalize = getattr(venv, "normalize_obs", None)

    def act(self, obs: np.ndarray) -> np.ndarray:
        if self.normalize is not None:
            obs = self.normalize(obs)
        return self.model.predict(obs, deterministic=True)[0]


def suite_means(policy: Policy, suite: Suite, cases: int | None) -> dict[str, float]:
    """The mean metrics the score reads, over the suite's first ``cases`` cases
    (``tracking``: IAE plus yaw IAE, plus the weighted attitude IAE under tracking-v2)."""
    rows = [case_metrics(run_case(policy, case, suite.env_id)) for case in suite.cases[:cases]]
    keys = ("iae", "iae_yaw", "total_variation", "success", "terminated", "objective", "attitude_cost")
    out = {k: float(np.mean([r[k] for r in rows])) for k in keys}
    out["tracking"] = out["iae"] + out["iae_yaw"] + out.pop("attitude_cost")
    return out


def score(trial: dict[str, float], base: dict[str, float]) -> float:
    """The tuning score (lower is better); see the module docstring."""
    value = (trial["tracking"] / base["tracking"]
             + TV_PENALTY * max(0.0, trial["total_variation"] / base["total_variation"] - 1.0)
             + max(0.0, trial["terminated"] - base["terminated"])
             + max(0.0, base["success"] - trial["success"]))
    return value if np.isfinite(value) else 1e9
