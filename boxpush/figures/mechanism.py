"""Figures of the mechanism study (notebook 10): where Team Q stops learning as the GLIE power
p and the team size n vary, and how often its joint actions were tried.

Pure functions of `study.mechanism.outcomes` and `study.mechanism.tries_histogram` outputs,
returning a `matplotlib.figure.Figure` built with the object API. Every interval is the 95%
percentile bootstrap over seeds x maps (`judge.stats.crossed_ci`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..study.mechanism import sweep_points
from .plotting import figure_grid

ROBOT_COLOURS = {2: "#1b9e77", 3: "#d95f02", 4: "#7570b3"}
"""A colour per team size n."""
JUDGED_MARKERS = {"learns": "o", "fails": "X", "neither": "s"}
"""A marker per registered judgement of a training (`study.mechanism.judge_learning`)."""


def boundary_figure(table: pd.DataFrame, paper: pd.DataFrame | None = None):
    """Trained success and the success gain over zero tables against the GLIE power p, one
    line per team size n (with its 95% interval), the registered judgement as the marker,
    the predicted boundary p* = 1/n as a dotted line per n; paper-scale points (`paper`, an
    `outcomes` table with n and p columns) as open circles."""
    t = sweep_points(table)
    fig, axes = figure_grid(1, 2, figsize=(11.0, 4.2), sharex=True)
    for ax, (col, low, high, title) in zip(axes[0], (("success after", "after low", "after high", "trained success"),
                                                     ("gain", "gain low", "gain high",
                                                      "success gain over zero tables"))):
        for n, g in t.groupby("n"):
            colour = ROBOT_COLOURS.get(n, "black")
            ax.fill_between(g["p"], g[low], g[high], color=colour, alpha=0.15, lw=0)
            ax.plot(g["p"], g[col], color=colour, lw=1.5, label=f"n = {n}")
            for _, r in g.iterrows():
                ax.plot([r["p"]], [r[col]], marker=JUDGED_MARKERS.get(r["judged"], "."), color=colour, ms=8, lw=0)
            ax.axvline(1 / n, color=colour, ls=":", lw=1)
        if paper is not None and len(paper):
            for _, r in paper.iterrows():
                ax.errorbar([r["p"]], [r[col]], yerr=[[r[col] - r[low]], [r[high] - r[col]]], fmt="o", mfc="white",
                            color=ROBOT_COLOURS.get(r["n"], "black"), capsize=3, ms=9)
        ax.set_xscale("log")
        ax.set_xticks(sorted(set(t["p"])), [_power(p) for p in sorted(set(t["p"]))])
        ax.minorticks_off()
        ax.set_title(title, fontsize="medium")
        ax.set_xlabel("GLIE power p in ε = c / n(s)^p")
    axes[0][0].set_ylabel("share of test rounds (random11)")
    axes[0][1].axhline(0.1, color="grey", lw=0.8, ls="--")
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=c, lw=1.5, label=f"n = {n} (dotted: p* = 1/{n})") for n, c in ROBOT_COLOURS.items()]
    handles += [Line2D([], [], color="black", marker=m, lw=0, label=j) for j, m in JUDGED_MARKERS.items()]
    if paper is not None and len(paper):
        handles.append(Line2D([], [], color="black", marker="o", mfc="white", lw=0, label="paper scale (10 x 10,000)"))
    axes[0][1].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    fig.suptitle("Where Team Q stops learning: GLIE power p against team size n (95% interval over seeds x maps)",
                 fontsize="medium")
    return fig


def _power(p: float) -> str:
    from ..study.mechanism import power_label

    return power_label(p)


def tries_figure(hist: pd.DataFrame, trainings=None):
    """The distribution of tries per (visited state, joint action) pair, one bar group per bin,
    one bar per training (`trainings`, default all, in order)."""
    from ..study.mechanism import tries_label

    names = list(dict.fromkeys(hist["training"])) if trainings is None else list(trainings)
    bins = hist.drop_duplicates(["from", "to"])[["from", "to"]].to_numpy()
    fig, axes = figure_grid(1, 1, figsize=(8.0, 3.8))
    ax = axes[0][0]
    width = 0.8 / max(len(names), 1)
    for i, name in enumerate(names):
        part = hist[hist["training"] == name]
        shares = [part.loc[(part["from"] == lo) & (part["to"] == hi), "share of pairs"].sum() for lo, hi in bins]
        ax.bar(np.arange(len(bins)) + (i - (len(names) - 1) / 2) * width, shares, width, label=name)
    ax.set_xticks(range(len(bins)), [tries_label(lo, hi) for lo, hi in bins])
    ax.set_xlabel("times the joint action was executed in the state (over training)")
    ax.set_ylabel("share of (visited state, joint action) pairs")
    ax.legend(fontsize="small")
    ax.set_title("How often Team Q tried each joint action of the states it visited", fontsize="medium")
    return fig
