"""Figures of the results (notebooks 05-08): Figs. 6-7 before and after training, learning
curves, condition comparisons, the sensitivity study and the n-robot study; Fig. 5 (notebook
04) is `boxpush.figures.fig5`'s, whose names are importable from here too.
Statistics follow one rule throughout: the unit of replication is the seed (one trained
team), so every interval is a 95% percentile bootstrap over seeds (`boxpush.judge.stats`).

One short function per figure, sharing the same helpers of `plotting`."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from ..config import Config
from ..judge.stats import binned_rounds, bootstrap_ci, mean_band, per_seed, training_drop
from .fig5 import fig5, fig5_summary, most_visited_state, settle_ratio, trace_q  # noqa: F401
from .plotting import (
    ALGO_COLOURS,
    ALGO_LABELS,
    ALGOS,
    PHASE_COLOURS,
    SEED_ALPHA,
    figure_grid,
    interval_note,
    mark_cap,
    percent,
    seeds_note,
    with_note,
    zoom_limits,
)

# --------------------------------------------------------------------------- Figs. 6-7


FIG6_SCENE = "the fig6 map (Fig. 6 a, 11 obstacles)"
"""The scene of the Figs. 6-7 test rounds, as their figures name it."""


def steps_before_after(test: pd.DataFrame, algo: str, max_steps: int = 5000, scene: str = FIG6_SCENE) -> object:
    """Figs. 6 b-d / 7 a-c: steps per test round before and after training, and their distribution.

    `test` is the study's test log (columns algo, after, seed, round, steps). Each seed is a
    faint line; the bold line is the mean over seeds per test round; the shaded band and the
    label give the mean over seeds with its 95% bootstrap interval. The third panel is the
    empirical distribution function (ECDF, `seaborn.ecdfplot`) of every test round pooled
    (bold) and of each seed (faint): steps pile up at the step limit (a failed round), a point
    mass that a kernel density would smear into a bump below it, while the ECDF jumps there by
    exactly the share of failed rounds. The step limit is drawn as a dotted line in every panel;
    "after" is drawn wide and "before" dashed on top of it, so neither hides the other. The
    suptitle names the learner, the scene, the seeds and the interval.
    """
    import seaborn as sns

    d = test[test["algo"] == algo]
    fig, ax = figure_grid(1, 3, figsize=(13.0, 4.4))
    label = ALGO_LABELS[algo]
    lo_y, hi_y, note_y = zoom_limits(d["steps"], 0, max_steps)
    n_seeds = d["seed"].nunique()
    n_rounds = d.groupby(["after", "seed"]).size().max() if len(d) else 0
    for j, after in enumerate((False, True)):
        a = ax[0, j]
        part = d[d["after"] == after]
        wide = part.pivot_table(index="seed", columns="round", values="steps")
        for _, row in wide.iterrows():
            a.plot(wide.columns, row.to_numpy(), color=PHASE_COLOURS[after], alpha=SEED_ALPHA, lw=0.8, marker=".",
                   ms=3)
        a.plot(wide.columns, wide.mean(axis=0).to_numpy(), color="black", lw=1.5, label="mean over seeds")
        seeds = per_seed(part, "steps")["steps"].to_numpy()
        m = seeds.mean()
        lo, hi = bootstrap_ci(seeds)
        a.axhspan(lo, hi, color=PHASE_COLOURS[after], alpha=0.2)
        a.axhline(m, color=PHASE_COLOURS[after], lw=1.2, ls="--",
                  label=f"mean {m:,.0f} steps, 95% interval [{lo:,.0f}, {hi:,.0f}]")
        if hi_y >= max_steps:
            mark_cap(a, max_steps, axis="y")
        fail = 1 - part["success"].mean()
        a.xaxis.get_major_locator().set_params(integer=True)
        a.set(ylim=(lo_y, hi_y), xlabel="test round", ylabel=with_note("steps per round", note_y),
              title=f"{'AFTER' if after else 'BEFORE'} training: {len(seeds)} seeds, {percent(fail)} failed")
        a.legend(fontsize=7, loc="lower right")
    a = ax[0, 2]
    for after in (True, False):  # after first (wide, pale), before dashed on top: neither hides the other
        part = d[d["after"] == after]
        if part.empty:
            continue
        for _, g in part.groupby("seed"):
            sns.ecdfplot(x=g["steps"].to_numpy(dtype=float), ax=a, color=PHASE_COLOURS[after], alpha=SEED_ALPHA,
                         lw=0.7)
        at_cap = float((part["steps"] >= max_steps).mean())
        sns.ecdfplot(x=part["steps"].to_numpy(dtype=float), ax=a, color=PHASE_COLOURS[after],
                     lw=5 if after else 1.8, ls="-" if after else (0, (4, 2)), alpha=0.5 if after else 1,
                     zorder=4 if after else 5,
                     label=f"{'after' if after else 'before'} training: {percent(at_cap)} of {len(part)} "
                           "rounds at the limit")
    mark_cap(a, max_steps, axis="x")
    a.set(xlim=(0, max_steps * 1.03), ylim=(-0.02, 1.02), xlabel="steps per round",
          ylabel="share of test rounds within x steps", title="distribution of steps per round (ECDF)")
    a.yaxis.set_major_formatter(lambda v, _: f"{v:.0%}")
    a.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"{label} on {scene}: test rounds before and after training "
                 f"({seeds_note(d['seed'].unique())}, {n_rounds} test rounds each, step limit {max_steps:,})\n"
                 f"{interval_note(n_seeds)}", fontsize=10)
    return fig


def training_scenes(config: Config | None = None) -> str:
    """The training rounds' scenes, as the figures name them: 'random scenes with 0-11 obstacles'."""
    lo, hi = (config or Config()).n_obstacles_train
    return f"random scenes with {lo}-{hi} obstacles"


def learning_curve(train: pd.DataFrame, algos: Sequence[str] = ALGOS, bins: int = 100,
                   scenes: str | None = None) -> object:
    """Steps and success rate over training rounds: each seed faint (block means of rounds),
    the mean over seeds bold with its 95% bootstrap band; the suptitle names the seeds, the
    scenes (default `training_scenes`) and the interval."""
    fig, ax = figure_grid(1, 2, figsize=(11.0, 4.2))
    n_seeds = 0
    for algo in algos:
        d = train[train["algo"] == algo]
        if d.empty:
            continue
        for a, value, scale in ((ax[0, 0], "steps", 1.0), (ax[0, 1], "success", 1.0)):
            x, _, m = binned_rounds(d.assign(success=d["success"].astype(float)), value, bins)
            m = m * scale
            for row in m:
                a.plot(x, row, color=ALGO_COLOURS[algo], alpha=SEED_ALPHA, lw=0.7)
            mean, lo, hi = mean_band(m)
            n_seeds = max(n_seeds, len(m))
            a.plot(x, mean, color=ALGO_COLOURS[algo], lw=2, label=f"{ALGO_LABELS[algo]} ({len(m)} seeds)")
            a.fill_between(x, lo, hi, color=ALGO_COLOURS[algo], alpha=0.2, lw=0)
    rounds = int(train["round"].max()) + 1
    per = max(1, rounds // max(1, min(bins, rounds)))
    def drawn(a):  # every y value drawn on `a`, to zoom onto
        return np.concatenate([np.ravel(line.get_ydata()) for line in a.lines]) if a.lines else np.array([])

    steps = drawn(ax[0, 0])
    lo, hi, note = zoom_limits(steps, 0, float(steps.max()) if len(steps) else 1.0)
    ax[0, 0].set(xlabel="training round", ylabel=with_note(f"steps per round (mean of {per} rounds)", note),
                 ylim=(max(lo, 0), hi), title="training rounds: steps")
    lo, hi, note = zoom_limits(drawn(ax[0, 1]), 0, 1)
    ax[0, 1].set(xlabel="training round", ylabel=with_note("success rate", note), ylim=(lo, hi),
                 title="success rate")
    ax[0, 1].yaxis.set_major_formatter(lambda v, _: percent(v) if 0 <= v <= 1 else "")
    ax[0, 0].legend(fontsize=8)
    shown = train[train["algo"].isin(list(algos))]
    fig.suptitle(f"training on {scenes or training_scenes()}: {seeds_note(shown['seed'].unique())} x {rounds:,} "
                 f"rounds, bold = mean over seeds, faint = one seed\n"
                 f"bands: {interval_note(n_seeds).removeprefix('intervals: ')}", fontsize=9)
    return fig


def compare_conditions(test: pd.DataFrame, value: str = "steps") -> object:
    """Per-seed mean `value` of the test rounds for each algorithm before and after training:
    each seed a dot, the mean over seeds with its 95% bootstrap interval."""
    fig, ax = figure_grid(figsize=(7.2, 4.4))
    a = ax[0, 0]
    ticks, labels = [], []
    all_values: list[float] = []
    n_seeds = 0
    rng = np.random.default_rng(0)
    for i, algo in enumerate(ALGOS):
        for j, after in enumerate((False, True)):
            part = test[(test["algo"] == algo) & (test["after"] == after)]
            if part.empty:
                continue
            x0 = i * 2.5 + j
            seeds = per_seed(part, value)[value].to_numpy(dtype=float)
            all_values.extend(seeds.tolist())
            n_seeds = max(n_seeds, len(seeds))
            a.scatter(x0 + rng.uniform(-0.12, 0.12, len(seeds)), seeds, color=ALGO_COLOURS[algo],
                      alpha=0.5, s=14)
            lo, hi = bootstrap_ci(seeds)
            all_values.extend([lo, hi])
            a.errorbar([x0 + 0.3], [seeds.mean()], yerr=[[seeds.mean() - lo], [hi - seeds.mean()]], fmt="s",
                       color="black", capsize=4, ms=5)
            ticks.append(x0 + 0.15)
            labels.append(f"{ALGO_LABELS[algo]}\n{'after' if after else 'before'}")
    a.set_xticks(ticks, labels, fontsize=8)
    full_hi = 5000.0 if value == "steps" else float(np.nanmax(all_values)) if all_values else 1.0
    lo, hi, note = zoom_limits(all_values, 0, max(full_hi, max(all_values, default=0)))
    a.set(ylim=(lo, hi), ylabel=with_note(f"mean {value} per test round (one dot per seed)", note),
          title="the study: per-seed means (dots),\nmean over seeds with 95% interval (black)")
    fig.suptitle(f"{seeds_note(test['seed'].unique())} per condition, test rounds on {FIG6_SCENE}\n"
                 + interval_note(n_seeds), fontsize=8)
    return fig


def sensitivity_figure(sens: dict[str, pd.DataFrame], max_steps: int = 5000) -> object:
    """The sensitivity study, one row per decision, per algorithm: left, the mean steps per
    test round after training; right, the relative drop in steps from the first to the last
    10% of training rounds. Each seed a dot, the mean over seeds with its 95% bootstrap interval."""
    test, train = sens["test"], sens["train"]
    test = test[test["after"].astype(bool)]
    labels = list(dict.fromkeys(train["label"]))
    fig, ax = figure_grid(1, 2, figsize=(11.0, 0.55 * len(labels) + 1.8), sharey=True)
    rng = np.random.default_rng(0)
    shown: dict[int, list[float]] = {0: [], 1: []}
    n_seeds = test["seed"].nunique() if len(test) else 0

    def row(a, i, j, algo, values, first):
        y = i + (j - 0.5) * 0.3
        values = np.asarray(values, dtype=float)
        if len(values) == 0:
            return
        a.scatter(values, y + rng.uniform(-0.05, 0.05, len(values)), color=ALGO_COLOURS[algo], alpha=0.4, s=10)
        m = float(np.nanmean(values))
        lo, hi = bootstrap_ci(values)
        shown[0 if a is ax[0, 0] else 1].extend([*values.tolist(), lo, hi])
        err = [[m - lo], [hi - m]] if np.isfinite(lo) else None
        a.errorbar([m], [y], xerr=err, fmt="s", color=ALGO_COLOURS[algo], capsize=3, ms=4,
                   label=ALGO_LABELS[algo] if first else None)

    seen = set()
    for i, label in enumerate(labels):
        for j, algo in enumerate(ALGOS):
            part = test[(test["label"] == label) & (test["algo"] == algo)]
            if part.empty:
                continue
            first = algo not in seen
            seen.add(algo)
            row(ax[0, 0], i, j, algo, per_seed(part, "steps")["steps"], first)
            row(ax[0, 1], i, j, algo, training_drop(train[(train["label"] == label) & (train["algo"] == algo)]),
                False)
    ax[0, 0].set_yticks(range(len(labels)), labels, fontsize=8)
    ax[0, 0].invert_yaxis()
    lo, hi, note = zoom_limits(shown[0], 0, max_steps)
    ax[0, 0].set(xlim=(lo, hi), xlabel=with_note("mean steps per test round after training", note),
                 title="after training (test rounds on the fig6 map)")
    ax[0, 1].axvline(0, color="grey", lw=0.6)
    ax[0, 1].set(xlabel="drop in steps, first to last 10% of training rounds", title="improvement with training")
    ax[0, 1].xaxis.set_major_formatter(lambda v, _: f"{v:.0%}")
    ax[0, 0].legend(fontsize=8, loc="lower left")
    seeds = seeds_note(test["seed"].unique()) if len(test) else "no seeds"
    fig.suptitle(f"sensitivity: each decision changed alone (one dot per seed, {seeds}); trained on "
                 f"{training_scenes()}, tested on {FIG6_SCENE}\n{interval_note(n_seeds)}", fontsize=10)
    return fig


def robots_summary(train: pd.DataFrame, window: int = 50, threshold: float = 0.5) -> pd.DataFrame:
    """Per algorithm, robot count and seed: rounds to success (`evaluation.rounds_to_success`),
    the success rate and mean steps over all training rounds, and the table memory."""
    from ..evaluation import rounds_to_success
    from ..learners import table_bytes

    rows = []
    for (algo, n), g in train.groupby(["algo", "n_robots"], sort=True):
        rts = rounds_to_success(g, window=window, threshold=threshold)
        for seed, r in rts.items():
            gs = g[g.seed == seed]
            rows.append({"algo": algo, "n_robots": int(n), "seed": int(seed), "rounds_to_success": r,
                         "success": gs.success.mean(), "steps": gs.steps.mean(),
                         "table_mb": table_bytes(algo, int(n)) / 2**20})
    return pd.DataFrame(rows)


def robots_scaling(summary: pd.DataFrame, speed: pd.DataFrame | None = None, rounds: int | None = None) -> object:
    """Team Q vs single-agent Q with n = 2..5 robots: table memory, training speed (from
    the benchmark, if given) and rounds to success (each seed faint; never = drawn at `rounds`)."""
    panels = 3 if speed is not None else 2
    fig, ax = figure_grid(1, panels, figsize=(4.2 * panels, 3.6))
    for algo in ALGOS:
        s = summary[summary.algo == algo]
        if s.empty:
            continue
        c, lab = ALGO_COLOURS[algo], ALGO_LABELS[algo]
        mem = s.groupby("n_robots").table_mb.first()
        ax[0, 0].semilogy(mem.index, mem.values, "o-", color=c, label=lab)
        k = 1
        if speed is not None:
            sp = speed[speed.algo == algo].sort_values("n_robots")
            ax[0, 1].plot(sp.n_robots, sp.world_steps_per_s / 1e3, "o-", color=c, label=lab)
            k = 2
        r = s.rounds_to_success.fillna(rounds if rounds is not None else np.nan)
        jitter = (0.06 if algo == "team" else -0.06)
        ax[0, k].scatter(s.n_robots + jitter, r, color=c, alpha=SEED_ALPHA, s=18)
        med = r.groupby(s.n_robots).median()
        ax[0, k].plot(med.index + jitter, med.values, "o-", color=c, label=f"{lab} (median)")
    ax[0, 0].set(xlabel="robots n", ylabel="MB per team (log)", title="Q-table memory")
    if speed is not None:
        ax[0, 1].set(xlabel="robots n", ylabel="thousand world-steps/s", title="training speed (benchmark)")
    title = "rounds to 50% success in 50"
    if rounds is not None:
        ax[0, -1].axhline(rounds, color="0.6", lw=0.8, ls=":")
        title += f"\n(dotted: not within {rounds})"
    ax[0, -1].set(xlabel="robots n", ylabel="training round")
    ax[0, -1].set_title(title, fontsize=10)
    for a in ax[0]:
        a.legend(fontsize=7)
        a.set_xticks(sorted(summary.n_robots.unique()))
    seeds = seeds_note(summary["seed"].unique()) if len(summary) else "no seeds"
    fig.suptitle(f"{seeds} per robot count, trained on {training_scenes()}: dots = one seed, line = median over "
                 "seeds\n(no interval: rounds to success is censored at the training length)", fontsize=9)
    return fig

