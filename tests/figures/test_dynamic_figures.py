"""Tests of the dynamic world's figures (boxpush.figures.dynamic): each draws from its table."""

import pandas as pd

from boxpush.config import Config
from boxpush.figures import dynamic as FD
from boxpush.study import dynamic as D
from boxpush.study.maps import test_maps
from boxpush.training import Tables


def _levels():
    rows = []
    for learner in ("single", "R2"):
        for r in D.RATES:
            for after in (True, False):
                s = 0.6 - r * 10 if after else 0.1
                rows.append({"learner": learner, "trained": r, "tested": r, "after": after, "success": s,
                             "success_low": s - 0.05, "success_high": s + 0.05})
    return pd.DataFrame(rows)


def test_success_figure_draws_a_line_per_learner_and_condition():
    """Trained and zero-table success of each learner against λ: four lines, λ ticks as fractions."""
    fig = FD.success_figure(_levels())
    ax = fig.axes[0]
    assert len(ax.lines) >= 4 and [t.get_text() for t in ax.get_xticklabels()] == ["0", "1/2000", "1/500", "1/100"]


def test_transfer_figure_has_a_panel_per_direction_with_every_cell_annotated():
    """Two panels (both directions), each learners x rates with a text per cell."""
    directions = ("static tables at λ", "λ tables in the static world")
    rows = [{"learner": a, "rate": r, "direction": d, "estimate": 0.01, "ci_low": -0.05, "ci_high": 0.07}
            for a in ("single", "R2") for r in D.RATES[1:] for d in directions]
    fig = FD.transfer_figure(pd.DataFrame(rows))
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert len(panels) == 2 and all(len(ax.texts) == 6 for ax in panels)


def test_filmstrip_draws_frames_of_a_round_whose_obstacles_turn_over():
    """A short round at λ = 1/20 with zero tables: six frames and a title naming the rate."""
    config = Config(algorithm="single", obstacle_turnover=1 / 20)
    tables = Tables.zeros("single", config, 1)
    fig = FD.filmstrip_figure(tables, test_maps()["dynamic"][0], config, max_steps=60)
    assert sum(len(ax.images) for ax in fig.axes) == 6 and "1/20" in fig._suptitle.get_text()
