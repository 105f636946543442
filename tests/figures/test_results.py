"""Tests of boxpush.figures.results: Fig. 5, Figs. 6-7, the sensitivity and n-robot figures."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from boxpush import Config, Map, train
from boxpush import figures as F

CFG = Config()
SIMPLE = Map(box_xy=(200.0, 250.0), box_angle=-0.5236, goal_xy=(624.0, 514.0),
             obstacles=((460.0, 260.0, 30.0), (380.0, 560.0, 35.0)), name="simple")


@pytest.fixture(scope="module")
def fig5_runs():
    """Short untrained rounds of both algorithms on a simple scene, tracing state 5."""
    cfg = Config(map=SIMPLE, max_steps=80)
    return {algo: train(algo, [0, 1], 1, cfg, trace_state=5) for algo in F.ALGOS}


def test_fig5_figure_and_summary(fig5_runs):
    """fig5 draws both algorithms (with an extra row when asked); the summary has one row per algo and seed."""
    summary = F.fig5_summary(fig5_runs)
    assert len(summary) == 4 and set(summary["algo"]) == set(F.ALGOS)
    assert (summary["visits"] >= 1).all()  # the box starts in state 5 here
    extra = {a: (5, r) for a, r in fig5_runs.items()}
    for more in (None, extra):
        assert isinstance(F.fig5(fig5_runs, SIMPLE, CFG, 0, 5, more), Figure)


def test_settle_ratio_measures_shrinking_updates():
    """Updates that halve each visit give a ratio well below 1; constant updates give 1."""
    def trace(sizes):
        q = np.cumsum(sizes).reshape(-1, 1, 1)
        return pd.DataFrame({"seed": 0, "step": range(1, len(sizes) + 1), "state": 5, "q": list(q)})

    shrinking, _ = F.settle_ratio(trace(0.5 ** np.arange(12)), 5, 0)
    steady, visits = F.settle_ratio(trace(np.ones(12)), 5, 0)
    assert shrinking < 0.1 and steady == pytest.approx(1.0) and visits == 12
    assert np.isnan(F.settle_ratio(trace(np.ones(4)), 5, 0)[0])


def test_study_figures_on_synthetic_logs(fake_study):
    """Figs. 6-7, the learning curve and the comparison return Figures, also for all-failed rounds."""
    study = fake_study()
    failed = fake_study(5000, 5000, 5000, 5000, spread=0.0)
    for s in (study, failed):
        for algo in F.ALGOS:
            assert isinstance(F.steps_before_after(s["test"], algo), Figure)
        assert isinstance(F.learning_curve(s["train"]), Figure)
        assert isinstance(F.compare_conditions(s["test"]), Figure)


def test_robots_summary_and_figure_from_a_training_log():
    """robots_summary gives one row per algo, n and seed; robots_scaling draws it."""
    import pandas as pd

    from boxpush import figures as F

    rows = [{"algo": a, "n_robots": n, "seed": s, "round": r, "steps": 100, "success": r >= 60}
            for a in ("single", "team") for n in (2, 3) for s in (0, 1) for r in range(100)]
    summary = F.robots_summary(pd.DataFrame(rows))
    assert len(summary) == 8 and (summary.rounds_to_success == 84).all()
    speed = pd.DataFrame({"algo": ["single", "team"] * 2, "n_robots": [2, 2, 3, 3],
                          "world_steps_per_s": [1e5, 9e4, 8e4, 7e4]})
    assert F.robots_scaling(summary, speed, rounds=100) is not None


def test_study_figures_state_their_interval_and_zoom(fake_study):
    """fig6/7-style figures name the 95% bootstrap over N seeds, never say 100% for 99.x%, and zoom."""
    study = fake_study(single_after=4990.0, team_after=4995.0, spread=5.0, rounds=40)
    test = study["test"]
    after = test.index[(test["algo"] == "single") & test["after"]]
    test.loc[after, "success"] = False
    test.loc[after[0], "success"] = True  # 1 of 240 rounds succeeds: 99.6% failed
    fig = F.steps_before_after(test, "single")
    text = F.alt_text(fig, "fig6")
    assert "95% percentile bootstrap of the mean over 6 seeds" in text
    assert "zoomed" in fig.axes[1].get_ylabel()
    failed = 1 - test.loc[after, "success"].mean()
    assert 0.99 < failed < 1 and "100% failed" not in fig.axes[1].get_title()
    assert "zoomed" in F.compare_conditions(test).axes[0].get_ylabel()


def test_capped_steps_are_drawn_as_an_ecdf_with_the_step_limit_marked(fake_study):
    """When every round hits the 5,000-step cap, the distribution panel is an ECDF (step lines, no smooth density)
    at 0 below the cap and 1 at it, the cap is a marked line in every panel, and the suptitle names the map and
    the seeds; no label falls off the figure."""
    failed = fake_study(5000, 5000, 5000, 5000, spread=0.0)
    fig = F.steps_before_after(failed["test"], "single")
    a = fig.axes[2]
    cap = [line for line in a.lines if line.get_gid() == "step-cap"]
    assert len(cap) == 1 and set(cap[0].get_xdata()) == {5000}
    curves = [line for line in a.lines if line.get_gid() != "step-cap"]
    assert curves and all(line.get_drawstyle() == "steps-post" for line in curves)
    for line in curves:
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        assert set(y[x < 5000]) <= {0.0} and y[-1] == 1.0
    assert all(any(line.get_gid() == "step-cap" for line in ax.lines) for ax in fig.axes[:2])
    assert any("100% of 48 rounds at the limit" in t.get_text() for t in a.get_legend().get_texts())
    title = fig.get_suptitle()
    assert "fig6 map" in title and "seeds 0-5" in title and "95% percentile bootstrap" in title
    assert F.texts_outside(fig) == []


def test_result_figures_name_their_seeds_and_scenes(fake_study):
    """Learning curves, the condition comparison and the sensitivity figure name their seeds and scenes."""
    study = fake_study()
    curve = F.learning_curve(study["train"])._suptitle.get_text()
    assert "seeds 0-5" in curve and "random scenes with 0-11 obstacles" in curve
    assert "seeds 0-5" in F.compare_conditions(study["test"])._suptitle.get_text()
    sens = {k: v.assign(label="baseline") for k, v in study.items()}
    text = F.sensitivity_figure(sens)._suptitle.get_text()
    assert "seeds 0-5" in text and "fig6 map" in text and "random scenes" in text
