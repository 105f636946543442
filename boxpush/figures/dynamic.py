"""Figures of the dynamic world (notebook 11): success against the turnover rate λ per learner,
the transfer between the static and the dynamic world, and a round in which obstacles come
and go.

Pure functions of the tables of `judge.dynamic` (`levels_table`, `transfer_table`) and of
trained tables, returning a `matplotlib.figure.Figure` built with the object API. Every
interval is the 95% percentile bootstrap over seeds × maps (`judge.stats.crossed_ci`).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from ..study.dynamic import rate_text
from .plotting import figure_grid

LEARNER_COLOURS = {"single": "#1f77b4", "R1": "#ff9896", "R2": "#d62728", "R3": "#8c1c13",
                   "tuned team": "#9467bd", "tuned single": "#17becf"}
"""A colour per learner of the study (others: grey)."""


def _positions(rates) -> dict[float, int]:
    """Rates on an even axis (0, 1/2000, 1/500, 1/100 are not evenly spaced on any scale)."""
    return {r: i for i, r in enumerate(sorted(set(rates)))}


def success_figure(levels: pd.DataFrame, title: str = "Success against the turnover rate"):
    """Trained success (solid) and zero-table success (dotted) against λ per learner, each with
    its 95% interval, from `judge.dynamic.levels_table` (same-rate tests)."""
    t = levels[levels["trained"] == levels["tested"]]
    pos = _positions(t["trained"])
    fig, axes = figure_grid(1, 1, figsize=(8.0, 4.4))
    ax = axes[0][0]
    learners = list(dict.fromkeys(t["learner"]))
    shift = {a: (i - (len(learners) - 1) / 2) * 0.05 for i, a in enumerate(learners)}
    for a in learners:
        colour = LEARNER_COLOURS.get(a, "grey")
        for after, style in ((True, "-"), (False, ":")):
            g = t[(t["learner"] == a) & (t["after"] == after)].sort_values("trained")
            if not len(g):
                continue
            x = g["trained"].map(pos).to_numpy(float) + shift[a]
            y = g["success"].to_numpy(float)
            err = np.vstack([y - g["success_low"].to_numpy(float), g["success_high"].to_numpy(float) - y])
            ax.errorbar(x, y, yerr=np.nan_to_num(np.clip(err, 0, None)), color=colour, ls=style, marker="o",
                        ms=4, capsize=3, label=a if after else None)
    ax.set_xticks(list(pos.values()), [rate_text(r) for r in pos])
    ax.set_xlabel("turnover rate λ per push (trained and tested at the same λ)")
    ax.set_ylabel("success per test round")
    ax.set_ylim(-0.03, 1.03)
    ax.set_title(f"{title} (solid: trained; dotted: zero tables)")
    ax.legend(fontsize=8, ncol=3, loc="best")
    return fig


def transfer_figure(transfer: pd.DataFrame):
    """The transfer matrix: per direction (`judge.dynamic.transfer_table`), learners x rates,
    each cell the success difference (transferred minus native tables) with its interval;
    the registered band ±0.1 sets the colour scale."""
    directions = list(dict.fromkeys(transfer["direction"]))
    fig, axes = figure_grid(1, len(directions), figsize=(5.6 * len(directions), 3.8))
    for ax, direction in zip(axes[0], directions):
        g = transfer[transfer["direction"] == direction]
        learners, rates = list(dict.fromkeys(g["learner"])), sorted(set(g["rate"]))
        grid = g.pivot(index="learner", columns="rate", values="estimate").reindex(index=learners, columns=rates)
        im = ax.imshow(grid.to_numpy(float), cmap="RdBu", vmin=-0.3, vmax=0.3, aspect="auto")
        for _, r in g.iterrows():
            i, j = learners.index(r["learner"]), rates.index(r["rate"])
            ax.text(j, i, f"{r['estimate']:+.2f}\n[{r['ci_low']:+.2f}, {r['ci_high']:+.2f}]",
                    ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(rates)), [rate_text(r) for r in rates])
        ax.set_yticks(range(len(learners)), learners)
        ax.set_xlabel("λ")
        ax.set_title(direction, fontsize=10)
    fig.colorbar(im, ax=axes[0].tolist(), label="success difference (transferred − native)", shrink=0.85)
    return fig


def filmstrip_figure(tables, scene, config, *, panels: int = 6, max_steps: int = 600, seed: int = 0):
    """`panels` frames of one test round of `tables` on `scene` under `config` (its
    `obstacle_turnover` > 0: obstacles come and go between the frames), evenly spaced over the
    round, drawn by the renderer (`rendering.render_round`)."""
    from PIL import Image, ImageSequence

    from .rendering import render_round

    every = max(1, max_steps // (4 * panels))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "round.gif"
        out = render_round(tables, scene, config, path, seed=seed, every=every, max_steps=max_steps)
        with Image.open(path) as gif:
            frames = [np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(gif)]
    picks = np.unique(np.linspace(0, len(frames) - 1, panels).round().astype(int))
    cols = min(3, len(picks))
    rows = -(-len(picks) // cols)
    fig, axes = figure_grid(rows, cols, figsize=(4.2 * cols, 3.6 * rows))
    for k, ax in enumerate(axes.flat):
        ax.axis("off")
        if k < len(picks):
            ax.imshow(frames[picks[k]])
    fig.suptitle(f"One round at λ = {rate_text(config.obstacle_turnover)}: "
                 f"{'goal reached' if out['success'] else 'not reached'} in {out['steps']} steps", fontsize=11)
    return fig
