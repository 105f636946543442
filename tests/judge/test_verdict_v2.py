"""Tests of boxpush.judge.verdict_v2: the seeds × maps bootstrap and the version-2 outcome rules."""

import math

import numpy as np
import pandas as pd
import pytest

from boxpush.judge import effects as E
from boxpush.judge import stats as S
from boxpush.judge import verdict_v2 as V


def test_cell_means_is_the_seeds_by_maps_matrix_of_round_means():
    """cell_means averages the rounds of each (seed, map), NaN where a seed has no round on a map."""
    test = pd.DataFrame({"seed": [0, 0, 0, 1], "map": ["a", "a", "b", "a"], "steps_frac": [0.2, 0.4, 1.0, 0.5]})
    got = S.cell_means(test, "steps_frac")
    assert got.shape == (2, 2) and got[0, 0] == pytest.approx(0.3) and got[0, 1] == 1.0 and got[1, 0] == 0.5
    assert math.isnan(got[1, 1])


def test_crossed_interval_is_wider_than_seeds_only_when_maps_vary():
    """Resampling maps as well as seeds widens the interval when maps differ, and is deterministic."""
    rng = np.random.default_rng(1)
    cells = 0.5 + rng.normal(0, 0.02, (10, 1)) + rng.normal(0, 0.2, (1, 24))  # maps vary much more than seeds
    est, lo, hi = S.crossed_ci(cells)
    assert lo < est < hi and est == pytest.approx(cells.mean())
    from boxpush.judge.stats import bootstrap_ci

    s_lo, s_hi = bootstrap_ci(cells.mean(axis=1))  # version 1: seeds only, maps fixed
    assert hi - lo > 3 * (s_hi - s_lo)
    assert S.crossed_ci(cells) == (est, lo, hi)


def test_crossed_interval_covers_the_truth_about_as_often_as_claimed():
    """Over simulated crossed designs, the 95% interval of the mean covers the true mean in about 95% of cases."""
    rng = np.random.default_rng(7)
    covered = 0
    trials = 200
    for t in range(trials):
        cells = 0.3 + rng.normal(0, 0.05, (10, 1)) + rng.normal(0, 0.1, (1, 40)) + rng.normal(0, 0.05, (10, 40))
        _, lo, hi = S.crossed_ci(cells, n_resamples=2000, seed=t)
        covered += lo <= 0.3 <= hi
    assert 0.88 <= covered / trials <= 1.0  # the pigeonhole bootstrap is conservative, never much below 95%


def test_paired_and_unpaired_differences():
    """Paired: the mean cell difference; unpaired: difference of means, seeds apart, maps shared; NaN cells skipped."""
    a = np.array([[0.9, 0.8], [0.7, np.nan], [0.8, 0.9]])
    b = a - 0.5
    est, lo, hi = S.crossed_ci(a, b)
    assert est == pytest.approx(0.5) and lo == pytest.approx(0.5) and hi == pytest.approx(0.5)
    other = np.array([[0.1, 0.2], [0.3, 0.2]])
    est, lo, hi = S.crossed_ci(a, other, paired=False)
    assert est == pytest.approx(np.nanmean(a) - other.mean()) and lo < est < hi
    with pytest.raises(ValueError, match="differ in shape"):
        S.crossed_ci(a, other)
    assert all(math.isnan(v) for v in S.crossed_ci([[1.0, 2.0]]))  # one seed: no interval


@pytest.mark.parametrize("low, high, outcome", [
    (0.45, 0.6, "reproduced"), (0.1, 0.3, "smaller than claimed"), (0.3, 0.5, "size unresolved"),
    (-0.1, 0.3, "not reproduced"), (-0.1, 0.5, "inconclusive"), (math.nan, 0.5, "inconclusive"),
    (0.4, 0.41, "reproduced"), (0.0, 0.2, "not reproduced")])
def test_improvement_outcomes_split_partly_by_whether_the_size_is_excluded(low, high, outcome):
    """judge_improvement, margin 0.4: the five outcomes at their boundaries."""
    assert E.judge_improvement(low, high, 0.4) == outcome


@pytest.mark.parametrize("success, steps, improvement, outcome", [
    ((0.0, 0.02), (0.97, 1.0), (-0.03, 0.02), "reproduced"),       # at the cap, no progress on distance
    ((0.0, 0.02), (0.97, 1.0), (0.02, 0.05), "smaller than claimed"),
    ((0.2, 0.4), (0.6, 0.8), (0.2, 0.3), "not reproduced"),        # Team Q learns
    ((0.0, 0.03), (0.97, 1.0), (0.12, 0.2), "not reproduced"),     # fails, yet improves on distance
    ((0.0, 0.08), (0.9, 1.0), (-0.02, 0.03), "inconclusive"),      # levels not established
    ((0.0, 0.02), (0.97, 1.0), (0.05, 0.15), "inconclusive"),
])
def test_the_level_rule_can_reproduce_a_claim_at_the_cap(success, steps, improvement, outcome):
    """judge_level: both conditions at the cap with no progress is "reproduced", not a floor to abstain at."""
    assert V.judge_level(success, steps, improvement) == outcome
