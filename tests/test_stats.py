"""The rliable-style aggregates against their definitions on hand-checkable inputs."""

from __future__ import annotations

import numpy as np
import pytest

from training.evaluation.stats import iqm, probability_of_improvement, stratified_bootstrap_ci


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm(np.array([[1.0, 2.0, 3.0, 100.0]])) == pytest.approx(2.5)
    scores = np.arange(1.0, 9.0).reshape(2, 4)  # 1..8: the middle half is 3..6
    assert iqm(scores) == pytest.approx(4.5)
    # Outliers move the mean, not the IQM.
    assert iqm(np.array([1.0, 2.0, 3.0, 4.0, 1e9, -1e9, 2.5, 2.5])) == pytest.approx(2.5)


def test_probability_of_improvement_counts_pairs_per_task_and_ties_half():
    x = np.array([[2.0, 0.0], [3.0, 0.0]])
    y = np.array([[1.0, 0.0]])
    # Task 0: both runs of x beat y (1); task 1: ties (0.5).
    assert probability_of_improvement(x, y) == pytest.approx(0.75)
    assert probability_of_improvement(y, x) == pytest.approx(0.25)
    with pytest.raises(ValueError, match="share their tasks"):
        probability_of_improvement(np.zeros((2, 3)), np.zeros((2, 2)))


def test_stratified_bootstrap_interval_contains_the_point_and_shrinks_with_runs():
    rng = np.random.default_rng(0)
    few = rng.normal(1.0, 1.0, size=(3, 20))
    many = rng.normal(1.0, 1.0, size=(30, 20))
    p, lo, hi = stratified_bootstrap_ci(iqm, few)
    assert lo <= p <= hi
    _, lo2, hi2 = stratified_bootstrap_ci(iqm, many)
    assert hi2 - lo2 < hi - lo
    # A constant matrix has a degenerate interval.
    assert stratified_bootstrap_ci(iqm, np.ones((5, 4))) == (1.0, 1.0, 1.0)
    p, lo, hi = stratified_bootstrap_ci(probability_of_improvement, few + 10, few)
    assert p == lo == hi == 1.0
