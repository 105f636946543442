"""Figures and tables of the verdict's version 2 (notebook 07): the co-primary comparisons on
the held-out family and the specification curve of the exploratory dashboard.

Pure functions of `verdict_v2.coprimary` and `verdict_v2.dashboard` outputs, returning a
DataFrame or a `matplotlib.figure.Figure` built with the object API. Every interval is the
95% percentile bootstrap over seeds x maps (`judge.stats.crossed_ci`); the seeds-only interval
of version 1 is the table's labelled second column.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..judge.tables import modes_held
from ..judge.verdict_v2 import CLAIMS, OUTCOMES
from ..study.multiverse import DECISIONS
from .plotting import figure_grid

OUTCOME_COLOURS = {"reproduced": "#1b9e77", "smaller than claimed": "#a6d96a", "size unresolved": "#fee08b",
                   "not reproduced": "#d95f02", "inconclusive": "#bdbdbd"}
"""A colour per version-2 outcome, from the claim's full support (green) to none (orange, grey)."""

LEARN_WORDS = {True: "learning on", False: "learning off"}


def _interval(est: float, low: float, high: float) -> str:
    if not np.isfinite(est):
        return "-"
    return f"{est:+.3f} [{low:+.3f}, {high:+.3f}]"


def coprimary_table(table: pd.DataFrame, test: str | None = None, co_primary: bool | None = None) -> pd.DataFrame:
    """The co-primary table as the book and the README show it: one row per comparison, the
    effect with its seeds x maps interval, the seeds-only interval beside it (labelled), the
    margin, the metric judged, C2's trained levels, the test mode (`test`: one of
    `judge.tables.TEST_MODES`, all by default), and the outcome."""
    t = table
    if test is not None:
        t = t[t["test"] == test]
    if co_primary is not None:
        t = t[t["co_primary"] == co_primary]
    rows = []
    for _, r in t.iterrows():
        level = ""
        if r["claim"] == "team flat":
            level = (f"success {r['success_after']:.3f} [{r['success_low']:.3f}, {r['success_high']:.3f}]; "
                     f"steps {r['steps_after']:.3f} [{r['steps_low']:.3f}, {r['steps_high']:.3f}]")
        rows.append({"claim": f"{r['label']} {r['claim']}", "reading": r["reading"] or "-",
                     "against": {"team improves": "the reading's own training"}.get(r["claim"], "zero tables")
                     if r["claim"] != "single better" else "Team Q trained",
                     "remedy": r["remedy"] or "-", "test rounds": r["test"],
                     "metric": r["metric"],
                     "effect [seeds x maps]": _interval(r["estimate"], r["ci_low"], r["ci_high"]),
                     "seeds only": _interval(r["estimate"], r["seeds_low"], r["seeds_high"]),
                     "margin": r["margin"], "trained levels (C2)": level, "verdict": r["verdict"]})
    return pd.DataFrame(rows)


def _row_name(r) -> str:
    """A comparison's name in the forest plot: "C4 team improves | R2 | 3x training"."""
    return f"{r.label} {r.claim}" + (f" | {r.reading}" if r.reading else "") + (f" | {r.remedy}" if r.remedy else "")


def coprimary_figure(table: pd.DataFrame, metric: str = "steps"):
    """The co-primary comparisons as a forest plot: one row per comparison, a panel per test
    mode the table holds (`judge.tables.modes_held`: learning on, off, frozen-greedy, never
    pooled), the effect and its seeds x maps interval, coloured by outcome, with the claim's
    margin marked; C2's effect is its improvement on the judged metric (the paper
    claims it stays below the margin; the other claims, that it reaches theirs)."""
    t = table[(table["metric"] == metric) | (table["claim"] == "team flat")].reset_index(drop=True)
    names = list(dict.fromkeys(_row_name(r) for r in t.itertuples()))
    modes = modes_held(t)
    fig, axes = figure_grid(1, len(modes), figsize=(5.75 * len(modes), 0.42 * len(names) + 2.2), sharey=True)
    for ax, mode in zip(axes[0], modes):
        part = t[t["test"] == mode]
        for r in part.itertuples():
            y = names.index(_row_name(r))
            colour = OUTCOME_COLOURS.get(r.verdict, "black")
            ax.errorbar([r.estimate], [y], xerr=[[r.estimate - r.ci_low], [r.ci_high - r.estimate]], fmt="o",
                        color=colour, ecolor=colour, capsize=3, lw=2)
            ax.plot([r.margin], [y], marker="|", color="black", ms=12)
            if r.metric != metric:
                ax.annotate(r.metric, (r.ci_high, y), xytext=(4, 0), textcoords="offset points", va="center",
                            fontsize="x-small")
        ax.axvline(0, color="grey", lw=0.8)
        ax.set_title(f"test rounds: {mode}", fontsize="medium")
    fig.supxlabel(f"effect: positive = better (trained than zero tables; single-agent Q than Team Q; remedy than "
                  f"the reading's training), {metric} / cap unless marked; C2 claims an effect below its margin",
                  fontsize="small")
    axes[0][0].set_yticks(range(len(names)), names, fontsize="small")
    axes[0][0].invert_yaxis()
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=OUTCOME_COLOURS[o], marker="o", lw=2, label=o) for o in OUTCOMES]
    handles.append(Line2D([], [], color="black", marker="|", ms=12, lw=0, label="the claim's margin"))
    axes[0][-1].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    fig.suptitle("Co-primary comparisons on the held-out family (95% interval over seeds x maps)",
                 fontsize="medium")
    return fig


SPEC_DIMENSIONS = ("family", "protocol", "learn", "decision")
"""The decisions a specification curve marks beneath each world: the world's dimensions."""


def specification_curve(board: pd.DataFrame, claim: str):
    """The specification curve of one claim over the distinct worlds of the exploratory
    dashboard (`verdict_v2.dashboard`): each world's effect with its interval, sorted, coloured
    by outcome, the claim's margin dashed; beneath, one row per value of each world dimension,
    a dot where the world has it (Simonsohn, Simmons & Nelson 2020)."""
    part = board[board["claim"] == claim].sort_values("estimate", kind="stable").reset_index(drop=True)
    values = [(dim, v) for dim in SPEC_DIMENSIONS for v in _levels(part, dim)]
    fig, axes = figure_grid(2, 1, figsize=(max(7.0, 0.12 * len(part) + 4.0), 3.4 + 0.17 * len(values)),
                            sharex=True, gridspec_kw={"height_ratios": [3.0, 0.17 * len(values) + 0.2]})
    top, bottom = axes[0][0], axes[1][0]
    x = np.arange(len(part))
    for o in OUTCOMES:
        m = (part["verdict"] == o).to_numpy()
        if m.any():
            top.errorbar(x[m], part["estimate"][m], yerr=[part["estimate"][m] - part["ci_low"][m],
                                                         part["ci_high"][m] - part["estimate"][m]],
                         fmt="o", ms=3, lw=1, color=OUTCOME_COLOURS[o], label=o)
    if len(part):
        top.axhline(float(part["margin"].iloc[0]), color="black", ls="--", lw=0.8, label="the claim's margin")
    top.axhline(0, color="grey", lw=0.8)
    metrics = ", ".join(sorted(set(part["metric"])))
    top.set_ylabel(f"effect ({metrics})")
    label, text = CLAIMS[claim]
    top.set_title(f"{label}: {text}\n{len(part)} distinct worlds ({int(part['worlds'].sum())} in the grid); "
                  "95% interval over seeds x maps", fontsize="medium")
    top.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    for i, (dim, v) in enumerate(values):
        has = (part[dim].astype(str) == str(v)).to_numpy()
        bottom.plot(x[has], np.full(has.sum(), i), "s", ms=3, color="black")
    bottom.set_yticks(range(len(values)), [f"{dim}: {_word(dim, v)}" for dim, v in values], fontsize="x-small")
    bottom.set_ylim(len(values) - 0.5, -0.5)
    bottom.set_xlabel("distinct worlds, sorted by effect")
    return fig


def _levels(part: pd.DataFrame, dim: str) -> list:
    present = list(dict.fromkeys(part[dim]))
    if dim == "decision":
        return [d for d in DECISIONS if d in present]
    return sorted(present, key=str)


def _word(dim: str, v) -> str:
    return LEARN_WORDS[bool(v)] if dim == "learn" else str(v)
