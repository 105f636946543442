"""Figures of the mechanism study (notebook 10), one per question: where Team Q stops learning
as the GLIE power p and the team size n vary (1), how often its joint actions were tried
(2), the reward and peer-noise ablations and how often the box stands still (3, 4), and how
often one held-out map shows the paper's Fig. 6-7 pattern (5).

Pure functions of `study.mechanism.outcomes`, `tries_histogram` and `pattern_share` outputs
(and notebook 10's stillness summary), returning a `matplotlib.figure.Figure` built with the
object API. Every interval is the 95% percentile bootstrap over seeds x maps
(`judge.stats.crossed_ci`).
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


JUDGED_COLOURS = {"learns": "#1b9e77", "fails": "#d95f02", "neither": "#7f7f7f"}
"""A colour per registered judgement (`study.mechanism.judge_learning`)."""


def ablation_figure(table: pd.DataFrame, trainings, title: str):
    """Zero-table against trained success of each of `trainings` (rows of `study.mechanism.outcomes`,
    in order, those present): an arrow from the zero tables' success to the trained success with
    its 95% interval, coloured by the registered judgement, the gain [interval] written beside."""
    t = table.set_index("training")
    names = [n for n in trainings if n in t.index]
    fig, axes = figure_grid(1, 1, figsize=(8.0, 0.55 * len(names) + 1.4))
    ax = axes[0][0]
    for y, name in enumerate(names):
        r = t.loc[name]
        colour = JUDGED_COLOURS.get(r["judged"], "black")
        ax.annotate("", xy=(r["success after"], y), xytext=(r["success before"], y),
                    arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.5})
        ax.plot([r["success before"]], [y], "o", mfc="white", color=colour, ms=7)
        ax.errorbar([r["success after"]], [y], xerr=[[r["success after"] - r["after low"]],
                                                     [r["after high"] - r["success after"]]],
                    fmt="o", color=colour, capsize=3, ms=7)
        ax.text(1.02, y, f"{r['gain']:+.3f} [{r['gain low']:+.3f}, {r['gain high']:+.3f}]: {r['judged']}",
                va="center", fontsize="small", transform=ax.get_yaxis_transform())
    ax.set_yticks(range(len(names)), names)
    ax.invert_yaxis()
    ax.set_xlim(0, 1)
    ax.set_xlabel("success on random11 (open circle: zero tables; filled: trained, 95% over seeds x maps)")
    ax.set_title(title, fontsize="medium")
    return fig


def stillness_figure(summary: pd.DataFrame):
    """Per traced training (the stillness summary of notebook 10: ``training``, ``share of steps
    at rest``, ``share at rest touching``), the share of test-round steps with the box at rest,
    split into touching an obstacle and not."""
    fig, axes = figure_grid(1, 1, figsize=(8.0, 0.5 * len(summary) + 1.4))
    ax = axes[0][0]
    y = np.arange(len(summary))
    touching = summary["share at rest touching"].to_numpy(dtype=float)
    free = summary["share of steps at rest"].to_numpy(dtype=float) - touching
    ax.barh(y, touching, color="#d95f02", label="at rest, touching an obstacle")
    ax.barh(y, free, left=touching, color="#fdb863", label="at rest, free")
    ax.set_yticks(y, summary["training"])
    ax.invert_yaxis()
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of the traced test rounds' steps")
    ax.legend(fontsize="small", loc="lower right")
    ax.set_title("How often the trained team leaves the box at rest (traced rounds, random11)", fontsize="medium")
    return fig


def pattern_figure(shares: pd.DataFrame):
    """The share of held-out (seed, map) cells showing the whole Fig. 6-7 pattern
    (`study.mechanism.pattern_share`) per reading and test mode, with its 95% interval
    over seeds x maps; beside it the share showing single-agent Q's half and Team Q's half."""
    fig, axes = figure_grid(1, 1, figsize=(8.0, 3.8))
    ax = axes[0][0]
    rows = shares.reset_index(drop=True)
    x = np.arange(len(rows))
    est = rows["share with the pattern"].to_numpy(dtype=float)
    err = [est - rows["low"].to_numpy(dtype=float), rows["high"].to_numpy(dtype=float) - est]
    ax.bar(x, est, 0.5, yerr=err, capsize=3, color="#7570b3", label="the whole pattern [95%]")
    ax.plot(x - 0.1, rows["share, single only"], "v", color="#1b9e77", label="single-agent Q's half")
    ax.plot(x + 0.1, rows["share, team only"], "^", color="#d95f02", label="Team Q's half")
    modes = {"on": "learning on", "off": "learning off"}  # and "frozen-greedy" as it is
    ax.set_xticks(x, [f"{r['reading']}\n{modes.get(r['learning in tests'], r['learning in tests'])}"
                      for _, r in rows.iterrows()])
    ax.set_ylim(0, 1)
    ax.set_ylabel("share of (seed, map) cells")
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("How often one run on one held-out map shows the paper's Fig. 6-7 pattern", fontsize="medium")
    return fig
