"""Tests of boxpush.figures, the notebooks' namespace: it re-exports every figure module, the
statistics and the first version's verdict rules (tested here through it)."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from boxpush import figures as F


def fake_fig5(single_success=1.0, team_success=1.0, single_ratio=0.5, team_ratio=0.5, seeds=10):
    """A `fig5_summary`-shaped frame with chosen success shares and settle ratios."""
    rows = []
    for algo, share, ratio in (("single", single_success, single_ratio), ("team", team_success, team_ratio)):
        for s in range(seeds):
            rows.append({"algo": algo, "seed": s, "steps": 1000, "success": s < round(share * seeds),
                         "visits": 100, "settle_ratio": ratio * (1 + 0.05 * (s - seeds / 2) / seeds),
                         "most_visited": 5})
    return pd.DataFrame(rows)


def verdicts(table):
    """Verdict by the first three words of each claim."""
    return dict(zip(table["claim"].str.split().str[:3].str.join(" "), table["verdict"]))


# --------------------------------------------------------------------------- statistics


def test_bootstrap_ci_contains_the_mean_and_is_reproducible():
    """The 95% interval of the mean contains the sample mean, and the same data give the same interval."""
    x = np.random.default_rng(3).normal(10, 2, 12)
    lo, hi = F.bootstrap_ci(x)
    assert lo < x.mean() < hi
    assert (lo, hi) == F.bootstrap_ci(x)


def test_bootstrap_ci_of_constant_or_single_values():
    """Equal values give a zero-width interval at the value; one value gives NaN."""
    assert F.bootstrap_ci([5000.0] * 4) == (5000.0, 5000.0)
    assert all(np.isnan(F.bootstrap_ci([3.0])))


def test_bootstrap_diff_ci_contains_the_difference():
    """The interval of mean(a) - mean(b) contains the observed difference."""
    a, b = np.arange(10.0) + 5, np.arange(8.0)
    lo, hi = F.bootstrap_diff_ci(a, b)
    assert lo < a.mean() - b.mean() < hi


def test_mean_band_matches_per_column_intervals():
    """mean_band gives the column means, bands around them, and zero width where seeds agree."""
    m = np.random.default_rng(0).normal(size=(8, 5))
    m[:, 2] = 1.0
    mean, lo, hi = F.mean_band(m)
    assert mean == pytest.approx(m.mean(axis=0))
    assert np.all(lo <= mean) and np.all(mean <= hi)
    assert lo[2] == hi[2] == 1.0


def test_density_is_bounded_and_normalised():
    """The reflected density lives on [lo, hi] and integrates to about 1, even for constant data."""
    for values in ([4000, 4500, 5000, 5000, 5000, 1200], [5000] * 5):
        x, f = F.density(values, 0, 5000)
        assert x[0] == 0 and x[-1] == 5000
        assert np.trapezoid(f, x) == pytest.approx(1.0, abs=0.02)


def test_binned_rounds_averages_blocks_per_seed():
    """binned_rounds splits the rounds into equal blocks and averages each seed's rounds in each."""
    log = pd.DataFrame({"seed": [0] * 4 + [1] * 4, "round": [0, 1, 2, 3] * 2, "steps": [1, 3, 5, 7, 2, 2, 4, 4]})
    x, seeds, m = F.binned_rounds(log, "steps", bins=2)
    assert seeds.tolist() == [0, 1]
    assert m.tolist() == [[2, 6], [2, 4]]
    assert x.tolist() == [0.5, 2.5]


def test_relative_and_training_drop_per_seed():
    """Drops are (before - after) / before per seed, from test phases or from the ends of training."""
    before = pd.DataFrame({"seed": [0, 0, 1], "steps": [5000, 5000, 4000]})
    after = pd.DataFrame({"seed": [0, 1, 1], "steps": [1000, 2000, 2000]})
    assert F.relative_drop(before, after).tolist() == [0.8, 0.5]
    log = pd.DataFrame({"seed": [0] * 10, "round": range(10), "steps": [4000] + [3000] * 8 + [1000]})
    assert F.training_drop(log).tolist() == [0.75]


# --------------------------------------------------------------------------- verdict rules


def test_judges_follow_their_written_rules():
    """Interval above/below a threshold, partly on the estimate alone, effect = significance + size."""
    assert F.judge_above(0.8, 0.6, 0.9, 0.5) == "reproduced"
    assert F.judge_above(0.6, 0.4, 0.8, 0.5) == "partly"
    assert F.judge_above(0.4, 0.2, 0.6, 0.5) == "not reproduced"
    assert F.judge_below(0.1, 0.0, 0.15, 0.2) == "reproduced"
    assert F.judge_below(0.1, 0.0, 0.3, 0.2) == "partly"
    assert F.judge_below(0.3, 0.2, 0.4, 0.2) == "not reproduced"
    assert F.judge_effect(0.7, 0.5, 0.9, 0.5) == "reproduced"
    assert F.judge_effect(0.3, 0.1, 0.5, 0.5) == "partly"
    assert F.judge_effect(0.1, -0.1, 0.3, 0.5) == "not reproduced"
    assert F.combine(["reproduced", "not reproduced"]) == "partly"
    assert F.combine(["not reproduced"] * 2) == "not reproduced"


def test_verdict_reproduces_the_paper_when_the_numbers_do(fake_study):
    """Data shaped like the paper's claims give 'reproduced' on every row."""
    table = F.verdict_table(fake_study()["test"], fake_fig5())
    assert list(table.columns[:5]) == ["claim", "paper", "measured", "rule", "verdict"]
    assert len(table) == 5
    assert set(table["verdict"]) == {"reproduced"}


def test_verdict_flips_when_the_numbers_say_so(fake_study):
    """Single-Q not improving, Team Q improving, Team Q winning and Q not settling each flip their row."""
    base = verdicts(F.verdict_table(fake_study()["test"], fake_fig5()))
    flat_single = verdicts(F.verdict_table(fake_study(single_after=5000.0, team_after=5000.0, spread=0.0)["test"],
                                           fake_fig5()))
    assert flat_single["Single-agent Q improves"] == "not reproduced" != base["Single-agent Q improves"]
    assert flat_single["Single-agent Q does"] == "not reproduced"
    team_learns = verdicts(F.verdict_table(fake_study(team_after=500.0)["test"], fake_fig5()))
    assert team_learns["Team Q does"] == "not reproduced"
    assert team_learns["Single-agent Q does"] == "not reproduced"
    restless = verdicts(F.verdict_table(fake_study()["test"], fake_fig5(single_ratio=2.0, team_ratio=2.0)))
    assert restless["The Q values"] == "not reproduced"
    one_fails = verdicts(F.verdict_table(fake_study()["test"], fake_fig5(single_success=0.1)))
    assert one_fails["Both algorithms are"] == "partly"


def test_verdict_says_partly_for_a_smaller_improvement(fake_study):
    """Single-Q improving clearly but by less than the paper's size is 'partly'."""
    v = verdicts(F.verdict_table(fake_study(single_after=4000.0)["test"], fake_fig5()))
    assert v["Single-agent Q improves"] == "partly"


def test_sensitivity_table_compares_each_decision_with_the_baseline(fake_study):
    """Each label gets three verdicts; a label whose numbers differ from the baseline's says which changed."""
    base = fake_study()
    worse = fake_study(single_after=5000.0, team_after=5000.0, seed=1)
    parts = {}
    for name in ("train", "test"):
        b = base[name].assign(label="baseline")
        w = worse[name][worse[name]["algo"] == "single"].assign(label="tau never restarts")
        parts[name] = pd.concat([b, w], ignore_index=True)
    table = F.sensitivity_table(parts)
    assert table["label"].tolist() == ["baseline", "tau never restarts"]
    row = table.set_index("label").loc["tau never restarts"]
    assert row["algos"] == "single"
    assert row["after_verdict"] == "not reproduced" and row["single_verdict"] == "not reproduced"
    assert "single vs Team Q" in row["changes"] and "single improves" in row["changes"]
    assert table.set_index("label").loc["baseline", "changes"] == "no"
    assert isinstance(F.sensitivity_figure(parts), Figure)


# --------------------------------------------------------------------------- figures


def test_the_namespace_re_exports_every_figure_module():
    """Every public name of plotting and the three figure modules is reachable as figures.<name>."""
    import ast
    import importlib
    from pathlib import Path

    for mod in ("plotting", "learning", "world", "results"):
        m = importlib.import_module(f"boxpush.figures.{mod}")
        tree = ast.parse(Path(m.__file__).read_text())
        names = [n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef)) and n.name[0] != "_"]
        assert names and all(getattr(F, n) is getattr(m, n) for n in names), mod
