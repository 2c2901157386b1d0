"""The tuning score of a learned agent (``training.tune``, the Ray tuner, the analysis
tools): the benchmark's own metrics on a validation suite, relative to the base
controller alone on the same cases,

    score = IAE / IAE_base + 2 max(0, TV / TV_base - 1) + terminations + success deficit

(IAE includes the yaw IAE on the ROV), so a trial wins by tracking better without more
total variation, which is the benchmark's target rather than the agent's reward."""

from __future__ import annotations

import numpy as np

TV_PENALTY = 2.0


def score(trial: dict[str, float], base: dict[str, float]) -> float:
    """The tuning score (lower is better); see the module docstring."""
    value = (trial["tracking"] / base["tracking"]
             + TV_PENALTY * max(0.0, trial["total_variation"] / base["total_variation"] - 1.0)
             + max(0.0, trial["terminated"] - base["terminated"])
             + max(0.0, base["success"] - trial["success"]))
    return value if np.isfinite(value) else 1e9
