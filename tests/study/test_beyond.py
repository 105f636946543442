"""Tests of boxpush.study.beyond: notebook 09's learners at their defaults (table; learning curves by figures)."""

import numpy as np
import pandas as pd

from boxpush import figures as F
from boxpush.learners import table_bytes
from boxpush.study import beyond


def fake_test() -> pd.DataFrame:
    """Test rounds of two learners, three seeds, four rounds each, with known success rates."""
    rows = []
    for algo, rate in (("single", 0.25), ("hysteretic", 0.75)):
        for seed in range(3):
            for r in range(4):
                rows.append({"algo": algo, "seed": seed, "round": r, "success": r < 4 * rate,
                             "steps": 100 * (seed + 1)})
    return pd.DataFrame(rows)


def test_after_training_gives_means_over_seeds_intervals_and_memory():
    """Per learner, in registry order: seed means, their mean, a 95% interval around it, table MB."""
    summary = beyond.after_training(fake_test())
    assert list(summary["algo"]) == ["single", "hysteretic"]
    single = summary.iloc[0]
    assert single["seeds"] == 3 and single["success"] == 0.25 and single["steps"] == 200
    assert single["steps_low"] <= 200 <= single["steps_high"] and single["steps_low"] < single["steps_high"]
    assert single["success_low"] == single["success_high"] == 0.25  # every seed equal: a point interval
    assert summary.iloc[1]["table_mb"] == table_bytes("hysteretic", 3) / 2**20


def test_the_learning_curves_draw_every_learner():
    """One legend entry per learner of the training log."""
    test = fake_test()
    train = test.assign(round=np.tile(np.arange(4), 6))
    curves = F.learning_curve(train, algos=beyond.learners_in(train), bins=2)
    assert len(curves.axes[0].get_legend().get_texts()) == 2
