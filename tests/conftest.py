"""Shared test data: synthetic study logs (a fixture, so that every figure and verdict test
draws from the same generator)."""

import numpy as np
import pandas as pd
import pytest


def _fake_study(single_before=5000.0, single_after=1000.0, team_before=5000.0, team_after=4900.0,
               seeds=6, rounds=8, spread=150.0, seed=0):
    """A study's test and training logs with chosen mean steps per condition."""
    rng = np.random.default_rng(seed)
    test, train_rows = [], []
    means = {("single", False): single_before, ("single", True): single_after,
             ("team", False): team_before, ("team", True): team_after}
    for (algo, after), m in means.items():
        for s in range(seeds):
            centre = m + rng.normal(0, spread)
            for r in range(rounds):
                steps = int(np.clip(centre + rng.normal(0, spread), 1, 5000))
                test.append({"algo": algo, "label": "", "after": after, "team": s, "seed": s, "round": r,
                             "steps": steps, "success": steps < 5000, "return": 0.0, "final_distance": 0.0})
    for algo, (start, end) in {"single": (single_before, single_after), "team": (team_before, team_after)}.items():
        for s in range(seeds):
            for r in range(40):
                steps = int(np.clip(start + (end - start) * r / 39 + rng.normal(0, spread), 1, 5000))
                train_rows.append({"algo": algo, "label": "", "seed": s, "round": r, "steps": steps,
                                   "success": steps < 5000, "return": 0.0, "final_distance": 0.0})
    return {"train": pd.DataFrame(train_rows), "test": pd.DataFrame(test)}


@pytest.fixture
def fake_study():
    """A function making a study's test and training logs with chosen mean steps per condition."""
    return _fake_study
