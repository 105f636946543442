"""Figures of the contest (notebook 09): Lenient Q's training traced under the diagnosis's
probes (`study.lenient.run_lenient_diagnosis`).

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


def contest_figure(table: pd.DataFrame, family: str = "heldout", max_steps: int = 5000, n_maps: int | None = None):
    """The contest on one family (`study.contest.contest_table`): per learner, success and steps
    per test round with their 95% intervals over seeds x maps, learning on in the test rounds
    (filled), off (open) and frozen-greedy (open squares, where the table has it), and the
    memory one team keeps (log scale)."""
    import numpy as np

    from .plotting import ALGO_COLOURS, ALGO_LABELS, mark_cap

    t = table[table["family"] == family]
    learners = list(dict.fromkeys(t["learner"]))
    fig, axes = figure_grid(1, 3, figsize=(13.0, 3.6))
    marks = [("learning on", -0.12, None, "o"), ("learning off", 0.12, "white", "o")]
    if (t["test"] == "frozen-greedy").any():  # a third row per learner: frozen tables, greedy actions
        marks = [("learning on", -0.2, None, "o"), ("learning off", 0.0, "white", "o"),
                 ("frozen-greedy", 0.2, "white", "s")]
    for i, learner in enumerate(learners):
        colour = ALGO_COLOURS[learner]
        for mode, dy, face, marker in marks:
            face = face or colour  # None: filled in the learner's colour
            row = t[(t["learner"] == learner) & (t["test"] == mode)]
            if not len(row):
                continue
            r = row.iloc[0]
            for ax, value in ((axes[0][0], "success"), (axes[0][1], "steps")):
                err = np.nan_to_num([[r[value] - r[f"{value}_low"]], [r[f"{value}_high"] - r[value]]])
                named = i == 0 and value == "success"  # one legend entry per test mode
                ax.errorbar([r[value]], [i + dy], xerr=err, fmt=marker, color=colour, mfc=face, capsize=3, ms=6,
                            label=mode if named else None)
        axes[0][2].barh(i, t.loc[t["learner"] == learner, "MB per team"].iloc[0], color=colour)
    for ax in axes[0]:
        ax.set_yticks(range(len(learners)), [ALGO_LABELS[a] for a in learners])
        ax.invert_yaxis()
    axes[0][0].set(xlabel="success per test round", xlim=(-0.02, 1.02))
    mark_cap(axes[0][1], max_steps, axis="x")
    handles, labels = axes[0][0].get_legend_handles_labels()
    cap_handles, cap_labels = axes[0][1].get_legend_handles_labels()
    fig.legend(handles + cap_handles, labels + cap_labels, loc="outside lower center", ncols=3, fontsize="small")
    axes[0][1].set(xlabel="steps per test round", xlim=(0, max_steps * 1.03))
    axes[0][2].set(xlabel="MB per team (log)", xscale="log")
    seeds = int(t["seeds"].max()) if len(t) else 0
    maps = n_maps if n_maps is not None else (int(t["maps"].max()) if len(t) else 0)
    fig.suptitle(f"the tuned learners on the {family} family ({maps} maps), {seeds} seeds each; "
                 f"intervals: 95% bootstrap over seeds x maps", fontsize="medium")
    return fig
