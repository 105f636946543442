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


def test_crossed_ci_draws_maps_then_seeds_from_its_seeded_generator_once_per_process():
    """The interval is the one fresh draws give (maps' weights, then each sample's seeds'), on every call."""
    rng = np.random.default_rng(7)
    x, y = rng.normal(size=(4, 6)), rng.normal(size=(3, 6))
    fresh = np.random.default_rng(0)
    v, w, u = (fresh.multinomial(n, np.full(n, 1 / n), size=500).astype(float) for n in (6, 4, 3))
    diffs = (w @ x * v).sum(1) / (w.sum(1) * v.sum(1)) - (u @ y * v).sum(1) / (u.sum(1) * v.sum(1))
    expected = (x.mean() - y.mean(), *np.quantile(diffs, [0.025, 0.975]))
    for _ in range(2):
        assert np.allclose(stats.crossed_ci(x, y, paired=False, n_resamples=500), expected, rtol=0, atol=1e-12)
    assert stats.crossed_ci(x, x + 1.0, n_resamples=500)[0] == -1.0
