"""Bootstrap intervals for per-case metrics (paired across policies)."""

from __future__ import annotations

import numpy as np

RESAMPLES = 4000


def bootstrap_ci(values: np.ndarray, level: float = 0.95, seed: int = 0) -> tuple[float, float, float]:
    """(mean, low, high): percentile bootstrap of the mean over cases, NaNs dropped."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan"), float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    means = v[rng.integers(0, v.size, size=(RESAMPLES, v.size))].mean(axis=1)
    alpha = (1 - level) / 2
    return float(v.mean()), float(np.quantile(means, alpha)), float(np.quantile(means, 1 - alpha))


def paired_difference(a: np.ndarray, b: np.ndarray, level: float = 0.95, seed: int = 0) -> tuple[float, float, float]:
    """Bootstrap interval of mean(a - b) over the cases where both are finite."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    keep = np.isfinite(a) & np.isfinite(b)
    return bootstrap_ci(a[keep] - b[keep], level, seed)


# rliable-style aggregates (Agarwal et al. 2021, "Deep RL at the edge of the
# statistical precipice"), written from their definitions: scores are a (runs x tasks)
# matrix, here training seeds x suite cases, and intervals come from the stratified
# bootstrap (runs resampled with replacement within every task).


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean: the mean of the middle 50 % of all run x task scores
    (scipy.stats.trim_mean(..., 0.25) on the flattened matrix)."""
    v = np.sort(np.asarray(scores, dtype=np.float64).ravel())
    n = v.size
    cut = int(np.floor(0.25 * n))
    return float(v[cut:n - cut].mean()) if n - 2 * cut > 0 else float("nan")


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y): the mean over tasks of the Mann-Whitney probability that a run of X
    scores above a run of Y on that task (ties count half). ``x`` and ``y`` are
    (runs x tasks) with the same tasks; higher scores are better."""
    x, y = np.atleast_2d(np.asarray(x, float)), np.atleast_2d(np.asarray(y, float))
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"x and y must share their tasks: {x.shape} vs {y.shape}")
    gt = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    eq = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(gt + 0.5 * eq))


def stratified_bootstrap_ci(statistic, *matrices: np.ndarray, level: float = 0.95, seed: int = 0,
                            resamples: int = 2000) -> tuple[float, float, float]:
    """(point, low, high) of ``statistic(*matrices)``, resampling each matrix's runs
    within every task independently (rliable's stratified bootstrap)."""
    rng = np.random.default_rng(seed)
    mats = [np.atleast_2d(np.asarray(m, float)) for m in matrices]
    point = float(statistic(*mats))
    values = np.empty(resamples)
    for r in range(resamples):
        sampled = []
        for m in mats:
            runs, tasks = m.shape
            idx = rng.integers(0, runs, size=(runs, tasks))
            sampled.append(np.take_along_axis(m, idx, axis=0))
        values[r] = statistic(*sampled)
    alpha = (1 - level) / 2
    return point, float(np.nanquantile(values, alpha)), float(np.nanquantile(values, 1 - alpha))
