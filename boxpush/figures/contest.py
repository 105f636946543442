"""Figures of the contest (notebook 09): Lenient Q's training traced under the diagnosis's
probes (`study.contest.run_lenient_diagnosis`).

Pure functions of the study's outputs, returning a `matplotlib.figure.Figure` built with the
object API.
"""

from __future__ import annotations

import pandas as pd

from .plotting import figure_grid

PANELS = (("success", "training success (per 100 rounds)"), ("share greedy", "share of rows greedy (T̄ < MinTemp)"),
          ("mean T", "mean temperature T̄(s)"), ("Q spread", "mean Q spread of a row (max − min)"))
"""The traced quantities, one panel each."""


def lenient_figure(trace: pd.DataFrame):
    """Lenient Q's traced training, one line per probe (``training``), one panel per quantity
    of `PANELS`, against training rounds (all seeds pooled per 100-round chunk)."""
    fig, axes = figure_grid(2, 2, figsize=(11.0, 7.0), sharex=True)
    for ax, (column, title) in zip(axes.ravel(), PANELS):
        for label, g in trace.groupby("training", sort=False):
            ax.plot(g["rounds"], g[column], lw=1.4, label=label)
        ax.set_title(title, fontsize="medium")
    for ax in axes[1]:
        ax.set_xlabel("training rounds")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize="small")
    fig.suptitle("Lenient Q's training under the diagnosis's probes (one change each to its defaults)",
                 fontsize="medium")
    return fig


def tuning_figure(table: pd.DataFrame):
    """The tuning curve of each learner (`study.contest.tuning_table`): its best validation
    success so far against the trials drawn (trial 0: its defaults), each trial's own score as
    a dot."""
    from .plotting import ALGO_COLOURS, ALGO_LABELS

    fig, axes = figure_grid(1, 1, figsize=(8.0, 4.2))
    ax = axes[0][0]
    for learner, g in table.groupby("learner", sort=False):
        colour = ALGO_COLOURS[learner]
        ax.step(g["trial"], g["best so far"], where="post", color=colour, lw=1.6, label=ALGO_LABELS[learner])
        ax.plot(g["trial"], g["success"], "o", color=colour, ms=3, alpha=0.6)
    ax.set_xlabel("tuning trials drawn (0: the learner's defaults)")
    ax.set_ylabel("validation success")
    ax.legend(fontsize="small", loc="best")
    ax.set_title("Tuning curves: best validation success so far (dots: each trial)", fontsize="medium")
    return fig
