"""Tests of boxpush.judge.stats: the seed is the unit, intervals are seeded bootstraps."""

import numpy as np
import pandas as pd

from boxpush import figures as F
from boxpush.judge import stats


def test_figures_reexports_the_statistics():
    """The notebooks' names (figures.bootstrap_ci, ...) are the stats module's functions."""
    for name in ("bootstrap_ci", "bootstrap_diff_ci", "mean_band", "per_seed", "binned_rounds", "density",
                 "relative_drop", "training_drop"):
        assert getattr(F, name) is getattr(stats, name)


def test_seed_means_averages_rounds_within_a_map_then_maps():
    """A map tested 3 times weighs as much as a map tested once: rounds first, then maps."""
    df = pd.DataFrame({"seed": [0, 0, 0, 0, 1], "map": ["a", "a", "a", "b", "a"],
                       "x": [0.0, 0.0, 0.0, 1.0, 2.0]})
    out = stats.seed_means(df, ["x"])
    assert out.set_index("seed")["x"].to_dict() == {0: 0.5, 1: 2.0}


def test_seed_means_keeps_groups():
    """Columns `by` stay as keys: one row per (group, seed)."""
    df = pd.DataFrame({"algo": ["s", "s", "t"], "seed": [0, 1, 0], "x": [1.0, 3.0, 5.0]})
    out = stats.seed_means(df, ["x"], by=["algo"])
    assert list(zip(out["algo"], out["seed"], out["x"])) == [("s", 0, 1.0), ("s", 1, 3.0), ("t", 0, 5.0)]


def test_summarise_gives_mean_over_seeds_and_a_deterministic_interval():
    """The mean over per-seed means, and the same interval on the same data."""
    rng = np.random.default_rng(3)
    df = pd.DataFrame({"seed": np.repeat(np.arange(10), 4), "map": np.tile(["a", "b"], 20),
                       "x": rng.normal(size=40)})
    a, b = stats.summarise(df, ["x"]), stats.summarise(df, ["x"])
    assert a.equals(b)
    per = stats.seed_means(df, ["x"])["x"]
    assert np.isclose(a["x"][0], per.mean()) and a["x_low"][0] < a["x"][0] < a["x_high"][0]
    assert a["seeds"][0] == 10
