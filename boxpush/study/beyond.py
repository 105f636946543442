"""Notebook 09, the learners after the paper at their defaults: the `experiments.beyond_jobs`
experiment's after-training table (random 11-obstacle scenes); its learning curves are
`figures.learning_curve` of `learners_in` the training log.

The table gives success rate and steps per test round after training, one value per seed
(its mean over test rounds) with the mean over seeds and its 95% percentile-bootstrap
interval (`judge.stats.bootstrap_ci`), and each learner's table memory per team
(`Learner.table_bytes`). The contest of the tuned learners on the verdict's map families is
`study.contest`.
"""

from __future__ import annotations

import pandas as pd

from ..judge.stats import bootstrap_ci
from ..learners import table_bytes
from ..learners.registry import get_learner, learner_names


def learners_in(test: pd.DataFrame) -> list[str]:
    """The learners of a results frame, in registry order (the paper's two first)."""
    present = set(test["algo"])
    return [a for a in learner_names() if a in present] + sorted(present - set(learner_names()))


def after_training(test: pd.DataFrame, n_robots: int = 3) -> pd.DataFrame:
    """Per learner: seeds, success rate and steps after training (mean over seeds, 95% bootstrap
    interval over seeds), and the table memory of one team in MB."""
    rows = []
    for algo in learners_in(test):
        d = test[test["algo"] == algo]
        per_seed = d.groupby("seed").agg(success=("success", "mean"), steps=("steps", "mean"))
        row = {"learner": get_learner(algo).label, "algo": algo, "seeds": len(per_seed)}
        for value in ("success", "steps"):
            v = per_seed[value].to_numpy(dtype=float)
            lo, hi = bootstrap_ci(v)
            row |= {value: float(v.mean()), f"{value}_low": lo, f"{value}_high": hi}
        row["table_mb"] = table_bytes(algo, n_robots) / 2**20
        rows.append(row)
    return pd.DataFrame(rows).set_index("learner")

