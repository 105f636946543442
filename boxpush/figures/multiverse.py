"""Tables and figures of the multiverse verdict (notebook 07; the map-family sections of 05-06).

Every function is pure: it takes the test log of `multiverse.run_multiverse` (or the verdicts
of `multiverse.verdicts`) and returns a DataFrame or a `matplotlib.figure.Figure` built with
the object API. The family and obstacle summaries' intervals are 95% percentile bootstraps
over seeds x maps (`verdict_v2.summarise_crossed`: rounds are averaged within each (seed,
map) cell, seeds and maps resampled); the verdict grid reads version 1's verdicts, whose
intervals resample seeds only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from ..config import Config
from ..judge.effects import normalise
from ..judge.stats import CONFIDENCE
from ..judge.verdict import CLAIMS, OUTCOMES, Rules
from ..judge.verdict_v2 import summarise_crossed
from ..study.maps import FAMILY_NAMES, test_maps
from ..study.multiverse import DECISIONS
from .plotting import ALGO_COLOURS, ALGO_LABELS, figure_grid, interval_note, seeds_note, table

METRIC_LABELS = {"steps_frac": "steps / step cap", "success_frac": "success rate",
                 "distance_frac": "final / start distance to the goal", "contact_frac": "share of steps in contact"}
"""The per-round metrics of `judge.effects.normalise`, as the axes name them (0..1 each)."""

OUTCOME_COLOURS = {"reproduced": "#1b9e77", "partly": "#a6d96a", "not reproduced": "#d95f02",
                   "inconclusive": "#bdbdbd"}


def world(log: pd.DataFrame, rules: Rules | None = None, *, decision: str = "baseline", protocol: str | None = None,
          learn: bool | None = None, family: str | None = None) -> pd.DataFrame:
    """The rows of one decision under one protocol and learning mode (default: the
    pre-registered headline's, `verdict.Rules`), of one family or of all."""
    rules = rules or Rules()
    protocol = rules.headline_protocol if protocol is None else protocol
    learn = rules.headline_learn if learn is None else learn
    keep = (log["decision"] == decision) & (log["protocol"] == protocol) & (log["learn"] == learn)
    if family is not None:
        keep &= log["family"] == family
    return log[keep]


def family_summary(log: pd.DataFrame, rules: Rules | None = None, max_steps: int | None = None, **world_kw
                   ) -> pd.DataFrame:
    """Per family x algorithm x before/after: the mean over (seed, map) cells of each metric
    with its seeds x maps interval (`verdict_v2.summarise_crossed`), in one world (`world`)."""
    part = normalise(world(log, rules, **world_kw), max_steps or Config().max_steps)
    cols = list(METRIC_LABELS)
    out = summarise_crossed(part, cols, by=["family", "algo", "after"])
    order = {f: i for i, f in enumerate(FAMILY_NAMES)}
    return out.sort_values(["family", "algo", "after"], key=lambda s: s.map(order) if s.name == "family" else s,
                           ignore_index=True)


def family_table(summary: pd.DataFrame, algo: str) -> pd.DataFrame:
    """One learner's rows of `family_summary`, before and after, with the intervals of steps
    and distance (the table beside notebooks 05-06's family figure), rounded to 3 places."""
    rows = summary[summary["algo"] == algo].assign(phase=lambda d: d["after"].map({False: "before", True: "after"}))
    cols = ["family", "phase", "seeds", "steps_frac", "steps_frac_low", "steps_frac_high", "success_frac",
            "distance_frac", "distance_frac_low", "distance_frac_high"]
    return rows[cols].reset_index(drop=True).round(3)


def claim_margins(rules: Rules | None = None) -> dict[str, float]:
    """The margin each claim is judged against (`verdict.judge_world`), by claim."""
    rules = rules or Rules()
    return {"single improves": rules.improve_margin, "team flat": rules.flat_margin,
            "single better": rules.better_margin, "team improves": rules.flat_margin}


def headline_table(head: pd.DataFrame, rules: Rules | None = None, metrics: Sequence[str] | None = None):
    """The headline verdicts (`judge.worlds.headline`) at a glance: one row per claim (its name
    and the margin it is judged against), one column per metric, each cell the verdict over
    the effect and its 95% interval (0..1 scale, positive = better; "at the floor" when both
    conditions hit the step cap), coloured by outcome (`OUTCOME_COLOURS`); the caption gives
    the seeds. Returned as `plotting.table` HTML."""
    metrics = list(dict.fromkeys(head["metric"])) if metrics is None else list(metrics)
    margins = claim_margins(rules)
    rows = []
    for claim, g in head.groupby("claim", sort=False):
        g = g.set_index("metric")
        row = {"claim": f"{claim}\n(margin {margins[claim]:g})" if claim in margins else claim}
        for m in metrics:
            if m not in g.index:
                row[m] = "–"
                continue
            r = g.loc[m]
            row[m] = (f"{r['verdict']}\n{r['estimate']:.3f}\N{NO-BREAK SPACE}[{r['ci_low']:.3f},"
                      f"\N{NO-BREAK SPACE}{r['ci_high']:.3f}]" + (f"\nat the {r['bound']}" if r["bound"] else ""))
        rows.append(row)
    seeds = sorted({int(n) for n in head["seeds"]}) if len(head) else [0]
    n = f"{seeds[0]}" if len(seeds) == 1 else f"{seeds[0]}-{seeds[-1]}"
    return table(pd.DataFrame(rows, columns=["claim", *metrics]), colours=OUTCOME_COLOURS, columns=metrics,
                 caption=f"each cell: the verdict, then the effect and its 95% interval over {n} seeds (0..1 "
                         "scale, positive = better: after vs before training; single-agent Q vs Team Q for "
                         "'single better')")


def _errorbars(ax, x, g, col, **kw):
    y = g[col].to_numpy(dtype=float)
    err = np.vstack([y - g[f"{col}_low"].to_numpy(dtype=float), g[f"{col}_high"].to_numpy(dtype=float) - y])
    ax.errorbar(x, y, yerr=np.clip(err, 0, None), capsize=3, linestyle="none", **kw)


def _about(summary: pd.DataFrame, families: Sequence[str], seeds=None) -> str:
    """The line under a multiverse figure's title: its seeds (named if given, else counted), scenes and interval."""
    counts = sorted({int(n) for n in summary.get("seeds", pd.Series(dtype=int))})
    n = counts[-1] if counts else 0
    who = seeds_note(seeds) if seeds is not None else (
        f"{counts[0]}-{counts[-1]} seeds" if len(counts) > 1 else f"{n} seed{'s' if n != 1 else ''}")
    return f"{who}; {scenes_note(families)}\n{interval_note(n, 'mean over seeds x maps')}"


def family_figure(summary: pd.DataFrame, algos: Sequence[str] = ("single", "team"),
                  metrics: Sequence[str] = ("steps_frac", "success_frac", "distance_frac"), title: str | None = None,
                  seeds=None):
    """Before (open) and after (filled) training, per map family, one panel per metric; the
    suptitle names the seeds (`seeds`, else their count), the scenes and the interval."""
    fams = [f for f in FAMILY_NAMES if f in set(summary["family"])]
    fig, axes = figure_grid(1, len(metrics), figsize=(4.2 * len(metrics), 3.6))
    width = 0.8 / max(len(algos), 1)
    for ax, col in zip(axes[0], metrics):
        for k, algo in enumerate(algos):
            for after in (False, True):
                g = summary[(summary["algo"] == algo) & (summary["after"] == after)].set_index("family")
                g = g.reindex([f for f in fams if f in g.index])
                x = np.array([fams.index(f) for f in g.index]) + (k - (len(algos) - 1) / 2) * width + (
                    0.12 if after else -0.12) * width
                colour = ALGO_COLOURS[algo]
                _errorbars(ax, x, g, col, marker="o", color=colour, markerfacecolor=colour if after else "white",
                           label=f"{ALGO_LABELS[algo]}, {'after' if after else 'before'}")
        ax.set_xticks(range(len(fams)), fams)
        ax.set_ylim(-0.03, 1.03)
        ax.set_ylabel(METRIC_LABELS[col])
        ax.set_title(METRIC_LABELS[col])
        ax.set_xlabel("map family")
    axes[0][0].legend(fontsize="small")
    fig.suptitle((title or "Test rounds per map family: before and after training "
                  "(mean over seeds x maps, 95% interval)")
                 + "\n" + _about(summary, fams, seeds), fontsize="medium")
    return fig


def obstacle_counts() -> list[int]:
    """The number of obstacles of each map of the ``obstacles`` family, by map index."""
    return [len(m.obstacles) for m in test_maps()["obstacles"]]


def obstacle_summary(log: pd.DataFrame, rules: Rules | None = None, max_steps: int | None = None, **world_kw
                     ) -> pd.DataFrame:
    """Per obstacle count x algorithm x before/after on the ``obstacles`` family: success and
    steps with their intervals (the paper's thesis is about "many obstacles")."""
    part = normalise(world(log, rules, family="obstacles", **world_kw), max_steps or Config().max_steps)
    counts = obstacle_counts()
    part = part.assign(obstacles=part["map"].map(lambda i: counts[int(i)]))
    return summarise_crossed(part, ["success_frac", "steps_frac"], by=["obstacles", "algo", "after"])


def obstacle_figure(summary: pd.DataFrame, algos: Sequence[str] = ("single", "team"), seeds=None):
    """Success and steps against the number of obstacles, before (dashed) and after (solid);
    the suptitle names the seeds (`seeds`, else their count), the scenes and the interval."""
    fig, axes = figure_grid(1, 2, figsize=(9.0, 3.6))
    for ax, col in zip(axes[0], ("success_frac", "steps_frac")):
        for algo in algos:
            for after in (False, True):
                g = summary[(summary["algo"] == algo) & (summary["after"] == after)].sort_values("obstacles")
                x = g["obstacles"].to_numpy(dtype=float)
                ax.plot(x, g[col], color=ALGO_COLOURS[algo], linestyle="-" if after else "--", marker="o",
                        markerfacecolor=ALGO_COLOURS[algo] if after else "white",
                        label=f"{ALGO_LABELS[algo]}, {'after' if after else 'before'}")
                ax.fill_between(x, g[f"{col}_low"], g[f"{col}_high"], color=ALGO_COLOURS[algo], alpha=0.12)
        ax.set_ylim(-0.03, 1.03)
        ax.set_xlabel("obstacles on the map")
        ax.set_ylabel(METRIC_LABELS[col])
        ax.set_title(METRIC_LABELS[col])
    axes[0][0].legend(fontsize="small")
    fig.suptitle("Random maps with 0-15 obstacles: before and after training (mean over seeds x maps, 95% interval)\n"
                 + _about(summary, ["obstacles"], seeds), fontsize="medium")
    return fig


def verdict_counts(judged: pd.DataFrame, metric: str = "steps", by: Sequence[str] = ("claim",)) -> pd.DataFrame:
    """How many worlds give each outcome, per claim (and per the columns `by`), on `metric`."""
    part = judged[judged["metric"] == metric]
    out = part.groupby(list(by), sort=False)["verdict"].value_counts().unstack(fill_value=0)
    return out.reindex(columns=list(OUTCOMES), fill_value=0).assign(worlds=lambda d: d.sum(axis=1)).reset_index()


def scenes_note(families: Sequence[str] | None = None) -> str:
    """The scenes a multiverse figure shows: each map family with its number of maps."""
    maps = test_maps()
    fams = [f for f in FAMILY_NAMES if families is None or f in set(families)]
    return "scenes: " + ", ".join(f"{f} ({len(maps[f])} map{'s' if len(maps[f]) != 1 else ''})" for f in fams)


def verdict_grid(judged: pd.DataFrame, metric: str = "steps", rules: Rules | None = None):
    """Every world's verdict on `metric`: one row per claim x decision, one column per map
    family x protocol x learning in test rounds, coloured by outcome. The pre-registered
    headline world (`rules`: its family, protocol and learning mode, baseline decisions) is
    framed in black and its column label set in bold; the title names the seeds per world,
    the scenes and the interval the verdicts are read from."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch, Rectangle

    rules = rules or Rules()
    part = judged[judged["metric"] == metric].copy()
    part["row"] = part["claim"] + " | " + part["decision"]
    learn_word = {True: "learn", False: "frozen"}
    part["col"] = (part["family"] + " " + part["protocol"] + " " + part["learn"].map(learn_word))
    order = {**{c: i for i, c in enumerate(CLAIMS)}, **{d: i for i, d in enumerate(DECISIONS)}}
    rows = list(dict.fromkeys(part.sort_values(["claim", "decision"], key=lambda s: s.map(order))["row"]))
    cols = sorted(set(part["col"]), key=lambda c: (FAMILY_NAMES.index(c.split()[0]), c))
    code = {o: i for i, o in enumerate(OUTCOMES)}
    grid = part.pivot_table(index="row", columns="col", values="verdict", aggfunc="first").reindex(index=rows,
                                                                                                  columns=cols)
    z = grid.map(lambda v: code.get(v, np.nan)).to_numpy(dtype=float)
    fig, axes = figure_grid(figsize=(max(0.32 * len(cols) + 4.5, 11.0), 0.34 * len(rows) + 2.6))
    ax = axes[0][0]
    ax.imshow(np.ma.masked_invalid(z), cmap=ListedColormap([OUTCOME_COLOURS[o] for o in OUTCOMES]), vmin=-0.5,
              vmax=len(OUTCOMES) - 0.5, aspect="auto")
    ax.set_yticks(range(len(rows)), rows, fontsize="small")
    ax.set_xticks(range(len(cols)), cols, rotation=90, fontsize="x-small")
    handles = [Patch(color=OUTCOME_COLOURS[o], label=o) for o in OUTCOMES]
    head_col = f"{rules.headline_family} {rules.headline_protocol} {learn_word[bool(rules.headline_learn)]}"
    head_rows = [i for i, r in enumerate(rows) if r.endswith(" | baseline")]
    if head_col in cols and head_rows:
        j = cols.index(head_col)
        ax.get_xticklabels()[j].set_fontweight("bold")
        for i in head_rows:
            ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="black", lw=2.2, gid="headline"))
        handles.append(Patch(facecolor="none", edgecolor="black", lw=2.2,
                             label=f"headline world (pre-registered):\n{head_col}, baseline"))
    ax.set_xlabel("world: map family, test protocol, learning in test rounds")
    ax.set_ylabel("claim | training decision")
    seeds = part["seeds"] if "seeds" in part else pd.Series(dtype=float)
    n = f"{int(seeds.min())}-{int(seeds.max())}" if len(seeds) and seeds.min() != seeds.max() else \
        (f"{int(seeds.iloc[0])}" if len(seeds) else "?")
    ax.set_title(f"Verdict in every world (metric: {metric}); {n} seeds per world\n"
                 f"{scenes_note(set(part['family']))}\nverdicts: the {CONFIDENCE:.0%} percentile-bootstrap "
                 "interval over seeds against each claim's bound", fontsize="medium")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    return fig
