"""Fig. 5 (notebook 04): the pushing process of one round, the Q history of a traced state and the
rewards per step, for single-agent Q and Team Q, with the summary of how each algorithm's traced
Q values settle. `boxpush.figures.results` holds the other results' figures (Figs. 6-7, learning
curves, the sensitivity and n-robot studies) and re-exports these names.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..config import Config, Map
from ..engine.world import ACTION_NAMES
from .plotting import ALGO_COLOURS, ALGO_LABELS, ALGOS, SEED_ALPHA, figure_grid, seeds_note
from .world import draw_map

__all__ = ["fig5", "fig5_summary", "most_visited_state", "settle_ratio", "trace_q"]


def trace_q(trace: pd.DataFrame) -> np.ndarray:
    """The traced state's Q values of every trace row as one array ``(rows, *q.shape)``."""
    return np.stack(trace["q"].to_numpy())


def most_visited_state(trace: pd.DataFrame, seed: int) -> int:
    """The state a seed's round spends most steps in (ties: the smallest code)."""
    counts = trace.loc[trace["seed"] == seed, "state"].value_counts()
    best = counts.max()
    return int(counts[counts == best].index.min())


def settle_ratio(trace: pd.DataFrame, state: int, seed: int) -> tuple[float, int]:
    """How much the updates of `state`'s Q values shrink over a round (Fig. 5 b).

    The size of an update is Σ|ΔQ| over the state's entries between consecutive trace rows
    at a step spent in `state` (the trace records Q after each step's update). The ratio is
    the mean update size over the last third of the visits divided by that over the first
    third: below 1 the values settle, about 1 or above they keep moving. Returns (ratio,
    visits); NaN when there are fewer than 6 visits or the first third changes nothing.
    """
    rows = trace[trace["seed"] == seed].sort_values("step")
    q = trace_q(rows).reshape(len(rows), -1)
    prev = np.vstack([np.zeros((1, q.shape[1])), q[:-1]])
    size = np.abs(q - prev).sum(axis=1)[rows["state"].to_numpy() == state]
    n = len(size)
    if n < 6:
        return math.nan, n
    third = n // 3
    first, last = size[:third].mean(), size[-third:].mean()
    return (math.nan if first == 0 else float(last / first)), n


def fig5_summary(results: dict, state: int = 5) -> pd.DataFrame:
    """One row per algorithm and seed of the Fig. 5 runs: steps, success, visits to `state`,
    its settle ratio, and the most visited state. `results` maps algo to `train(...)` results
    made with ``trace_state=state``."""
    rows = []
    for algo, res in results.items():
        for _, r in res.log.iterrows():
            seed = int(r["seed"])
            ratio, visits = settle_ratio(res.trace, state, seed)
            rows.append({"algo": algo, "seed": seed, "steps": int(r["steps"]), "success": bool(r["success"]),
                         "visits": visits, "settle_ratio": ratio,
                         "most_visited": most_visited_state(res.trace, seed)})
    return pd.DataFrame(rows)


def fig5(results: dict, scene: Map, config: Config, seed: int, state: int = 5,
         extra: dict | None = None) -> object:
    """Fig. 5 for both algorithms: (a) the box's path, (b) the Q history of `state`,
    (c) the reward per step.

    `results` maps algo to a `train(...)` result of one round on `scene` with
    ``trace_state=state``; `seed` is drawn bold, the other seeds faintly. `extra` maps algo
    to (state, result) traced at another state (e.g. the most visited one), drawn as a
    fourth row.
    """
    algos = [a for a in ALGOS if a in results]
    nrows = 4 if extra else 3
    fig, ax = figure_grid(nrows, len(algos), figsize=(5.2 * len(algos), 3.3 * nrows + 1.2),
                      height_ratios=[1.35] + [1] * (nrows - 1))
    for j, algo in enumerate(algos):
        res = results[algo]
        tr = res.trace
        label = ALGO_LABELS[algo]
        col = j + 1
        a = ax[0, j]
        draw_map(a, scene, config)
        for s, g in tr.groupby("seed"):
            bold = s == seed
            a.plot(g["x"], g["y"], color=ALGO_COLOURS[algo] if bold else "black", lw=1.4 if bold else 0.6,
                   alpha=1 if bold else SEED_ALPHA, zorder=5 if bold else 3)
        ok = res.log.set_index("seed")["success"]
        a.set_title(f"(a{col}) {label}: box paths, seed {seed} bold\n"
                    f"{int(ok.sum())}/{len(ok)} seeds reach the goal in one round", fontsize=9)
        _q_history(ax[1, j], tr, seed, state, algo, f"(b{col})")
        _reward_history(ax[2, j], tr, seed, f"(c{col}) {label}")
        if extra and algo in extra:
            s2, res2 = extra[algo]
            _q_history(ax[3, j], res2.trace, seed, s2, algo, f"(b{col}')")
    seeds = sorted({int(x) for res in results.values() for x in res.log["seed"].unique()})
    fig.suptitle(f"one training round per seed on the {scene.name or 'given'} map ({seeds_note(seeds)}), "
                 "each seed drawn: no intervals", fontsize=10)
    return fig


def _q_history(ax, trace: pd.DataFrame, seed: int, state: int, algo: str, tag: str) -> None:
    rows = trace[trace["seed"] == seed].sort_values("step")
    q = trace_q(rows)
    steps = rows["step"].to_numpy()
    visits = int((rows["state"] == state).sum())
    if q.shape[-1] == len(ACTION_NAMES):  # per-robot tables (steps, robots, 6): colour = action, style = robot
        styles = ["-", "--", ":", "-.", (0, (1, 3))]
        for i in range(q.shape[1]):
            for k in range(q.shape[2]):
                ax.plot(steps, q[:, i, k], color=f"C{k}", ls=styles[i % len(styles)], lw=0.9,
                        label=ACTION_NAMES[k] if i == 0 else None)
        ax.legend(fontsize=6, ncol=3, title="action (robot: -, --, :)", title_fontsize=6)
    else:  # joint-action tables (steps, 1, 6^n): the joint actions ever updated
        flat = q[:, 0, :]
        used = np.flatnonzero(np.abs(flat).max(axis=0) > 0)
        for k in used:
            ax.plot(steps, flat[:, k], lw=0.9)
        ax.text(0.01, 0.97, f"{len(used)} of {flat.shape[1]} joint actions updated", transform=ax.transAxes,
                va="top", fontsize=7)
    ax.set(xlabel="step", ylabel=f"Q(s = {state}, ·)")
    ax.set_title(f"{tag} Q history of state {state}: {visits} visits (seed {seed})", fontsize=9)


def _reward_history(ax, trace: pd.DataFrame, seed: int, title: str, window: int = 50) -> None:
    for s, g in trace.groupby("seed"):
        g = g.sort_values("step")
        if s == seed:
            ax.plot(g["step"], g["reward"], color="black", lw=0.3, alpha=0.5)
        smooth = g["reward"].rolling(window, min_periods=1).mean()
        ax.plot(g["step"], smooth, color="#d62728" if s == seed else "grey", lw=1.2 if s == seed else 0.6,
                alpha=1 if s == seed else SEED_ALPHA)
    ax.axhline(0, color="grey", lw=0.6)
    ax.set(xlabel="step", ylabel="reward R (eq. 5)")
    ax.set_title(f"{title}: reward per step (red: {window}-step mean; grey: other seeds)", fontsize=9)
