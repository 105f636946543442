"""The mechanism behind Team Q's failure under some readings of "the GLIE policy": how much of
the joint-action space trained tables have ever tried.

A Team Q table holds Q(s, a) for 8192 states x 6^n joint actions, starting at +0.0; the
update Q(s, a) <- (1 - ε)·Q(s, a) + ε·(r + β·max Q(s', ·)) moves every pair it touches away
from +0.0 (exactly 0 would need r + β·max Q(s', ·) = 0 to the last bit, which the
continuous rewards of eq. 5 never give), so a pair whose bits are not +0.0 has been tried at
least once. `joint_coverage` reads that off trained `Tables`, with the visits n(s) that set
GLIE's ε (Sec. III).

This module holds the measures of trained tables (`joint_coverage`, `coverage`,
`tries_histogram`) and of traced rounds (`stillness`) and the study's answers in words
(`answers`); the registered rules that judge the test logs (`outcomes`, `judge_boundary`,
the controls, `pattern_share`) are `boxpush.judge.mechanism`'s, all importable from here too.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..judge.mechanism import (  # noqa: F401 - the study's rules, importable from here as before
    CONTROLS,
    FAILS_LEVEL,
    FAILS_TOP,
    INCONCLUSIVE,
    LEARNS_GAIN,
    NOISE_WORDS,
    OPTIMISM_WORDS,
    PATTERN,
    SEPARATION,
    control_outcomes,
    judge_boundary,
    judge_correlated_noise,
    judge_learning,
    judge_optimism,
    judge_team_size,
    outcomes,
    pattern_share,
    power_label,
    separate,
    sweep_points,
    within,
)


def joint_coverage(tables, label: str = "") -> pd.DataFrame:
    """Per team (seed) of Team Q tables (first copy): the states visited (n(s) > 0), and over
    them the median and mean number of joint actions tried (Q not +0.0), the share of the
    joint actions tried, the share of visited states whose every joint action was tried, and
    the median visits n(s). One row per seed, with `label`."""
    if tables.algo != "team":
        raise ValueError(f"joint_coverage reads Team Q tables, not {tables.algo!r}")
    q = np.asarray(tables.arrays["q"])[:, 0]  # (K, S, 6^n)
    visits = np.asarray(tables.arrays["visits"])
    tried = (q.view(np.uint64) != 0).sum(axis=-1)  # +0.0 only: -0.0 has been written
    rows = []
    for k, seed in enumerate(tables.seeds):
        seen = visits[k] > 0
        t = tried[k][seen]
        rows.append({"training": label, "seed": int(seed), "visited states": int(seen.sum()),
                     "joint actions tried (median)": float(np.median(t)) if len(t) else np.nan,
                     "joint actions tried (mean)": float(t.mean()) if len(t) else np.nan,
                     "share tried": float(t.mean() / q.shape[-1]) if len(t) else np.nan,
                     "states with all tried": float((t == q.shape[-1]).mean()) if len(t) else np.nan,
                     "visits n(s) (median)": float(np.median(visits[k][seen])) if len(t) else np.nan})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- joint-space coverage


ANSWER_MEASURE = "steps with eps < 0.01"
"""The measure the answer rests on (docs/decisions.md, "The second referee round"): the share
of training steps taken at ε < 0.01 separates learning from failing (`coverage`)."""
SECONDARY_MEASURES = ("pairs never tried", "all tried >= 1")
"""Coverage of the joint space, reported as secondary: it does not separate learning from
failing (n = 4, p = 1/2 learns with as many pairs never tried as the failing n = 3, p = 1)."""


def coverage(tables, label: str = "", ks=(1, 2, 5), eps_below: float = 0.01) -> pd.DataFrame:
    """Per team of counted Team Q tables (``team_counted``: ``tries`` (K, S, 6^n)): the share
    of visited states whose every joint action was executed at least k times (each k of
    `ks`), the median tries per (visited state, joint action), and, from the visits n(s)
    (GLIE's ε = c/k^p at a state's k-th visit), the share of training steps taken with
    ε < `eps_below` and the share taken so at states that still had an untried joint action
    at the end of training (a lower bound of the steps greedy among untried actions)."""
    c = tables.config
    tries = np.asarray(tables.arrays["tries"])
    visits = np.asarray(tables.arrays["visits"])
    # visits k with c/k^p < x  <=>  k > (c/x)^(1/p): all but the first floor((c/x)^(1/p))
    first = np.floor((c.glie_c / eps_below) ** (1 / c.glie_power))
    rows = []
    for k, seed in enumerate(tables.seeds):
        seen = visits[k] > 0
        t = tries[k][seen]
        low_eps = np.maximum(visits[k] - first, 0)
        untried = np.zeros_like(seen)
        untried[seen] = (t == 0).any(axis=1)
        row = {"training": label, "seed": int(seed), "visited states": int(seen.sum()),
               **{f"all tried >= {j}": float((t >= j).all(axis=1).mean()) for j in ks},
               "tries per pair (median)": float(np.median(t)),
               "pairs never tried": float((t == 0).mean()),
               f"steps with eps < {eps_below:g}": float(low_eps.sum() / visits[k].sum()),
               "... at states with an untried pair": float(low_eps[untried].sum() / visits[k].sum())}
        rows.append(row)
    return pd.DataFrame(rows)


def tries_histogram(tables, label: str = "", edges=(0, 1, 2, 10, 100, 1000)) -> pd.DataFrame:
    """The distribution of tries per (visited state, joint action) pair of counted Team Q
    tables, all teams pooled: the share of pairs with ``from`` <= tries < ``to`` for each bin
    of `edges` (the last bin open: ``to`` = inf); `tries_label` names a bin."""
    tries = np.asarray(tables.arrays["tries"])
    seen = np.asarray(tables.arrays["visits"]) > 0
    t = tries[seen].ravel()
    bounds = [*map(float, edges), np.inf]
    return pd.DataFrame([{"training": label, "from": lo, "to": hi,
                          "share of pairs": float(((t >= lo) & (t < hi)).mean())}
                         for lo, hi in zip(bounds[:-1], bounds[1:])])


def tries_label(lo: float, hi: float) -> str:
    """A bin of `tries_histogram` as text: "0", "2-9", ">= 1000"."""
    if not np.isfinite(hi):
        return f">= {lo:g}"
    return f"{lo:g}" if hi == lo + 1 else f"{lo:g}-{hi - 1:g}"


def epsilon_by_visit(power: float, glie_c: float = 1.0, visits=(1, 10, 100, 1000, 10000)) -> pd.DataFrame:
    """GLIE's ε = c / k^p at a state's k-th visit (Sec. III), per k of `visits`."""
    return pd.DataFrame({"visit k": list(visits), "epsilon": [glie_c / k**power for k in visits]})


# --------------------------------------------------------------------------- the box at rest

REST_MOVE, REST_TURN = 0.01, 1e-4
"""A step leaves the box *at rest* when it moves its centre less than 0.01 (a full push of
three robots moves it up to 4 a step) and turns it less than 1e-4 rad."""


class StillnessTracker:
    """An `on_step` hook of `rounds.run_rounds`: per world and round, the steps at rest, the
    steps at rest while the box touches an obstacle (`Worlds.count_contacts`), and the longest
    such spell. The first step of a round after the first is counted as moving (its start
    pose is placed after the hook runs)."""

    def __init__(self):
        self.rounds: list[list[dict]] = []

    def __call__(self, worlds, actions, steps, ended) -> None:
        n = worlds.n
        if actions is None:
            self.rounds = [[] for _ in range(n)]
            self.xy, self.angle = worlds.box_xy.copy(), worlds.box_angle.copy()
            self.fresh = np.zeros(n, bool)
            self.touch_count = np.zeros(n, np.int64)
            self.still, self.still_touch = np.zeros(n, np.int64), np.zeros(n, np.int64)
            self.spell, self.longest = np.zeros(n, np.int64), np.zeros(n, np.int64)
            return
        moved = np.hypot(*(worlds.box_xy - self.xy).T)
        turned = np.abs(worlds.box_angle - self.angle)
        rest = (moved < REST_MOVE) & (turned < REST_TURN) & (steps > 0) & ~self.fresh
        before = self.touch_count.copy()
        worlds.count_contacts(steps, self.touch_count)
        stuck = rest & (self.touch_count > before)
        self.still += rest
        self.still_touch += stuck
        self.spell = np.where(stuck, self.spell + 1, 0)
        self.longest = np.maximum(self.longest, self.spell)
        self.xy, self.angle = worlds.box_xy.copy(), worlds.box_angle.copy()
        self.fresh[:] = False
        for k in np.flatnonzero(ended):
            self.rounds[k].append({"steps": int(steps[k]), "at rest": int(self.still[k]),
                                   "at rest touching": int(self.still_touch[k]),
                                   "longest spell": int(self.longest[k])})
            self.still[k] = self.still_touch[k] = self.spell[k] = self.longest[k] = 0
            self.fresh[k] = True


EPS_LOW = 0.01
"""The ε below which a Team Q step counts as almost greedy in the traces."""


def epsilon_recorder(learner, config):
    """Wrap a Team Q learner's `act` so that it records, per world and step, GLIE's ε at the
    visit it is about to count (c / (n(s) + 1)^p, Sec. III); None for other learners. Returns
    the (B,) sums of ε over the steps and the (B,) counts of steps with ε < `EPS_LOW`, filled as
    the learner acts (`stillness` divides them by the steps)."""
    if "visits" not in getattr(learner, "arrays", {}):
        return None
    visits = learner.arrays["visits"]
    sums, low = np.zeros(len(visits)), np.zeros(len(visits), np.int64)
    act = learner.act
    c, p = config.glie_c, config.glie_power

    def recording(s, active):
        # math.pow is the C library's pow, as in the kernels; numpy's vectorised power
        # dispatches by CPU (SVML on AVX-512), so its last bit would depend on the machine
        n = visits[np.arange(len(s)), s]
        eps = np.array([c / math.pow(float(v) + 1.0, p) for v in n.tolist()])
        sums[active] += eps[active]
        low[active] += eps[active] < EPS_LOW
        return act(s, active)

    learner.act = recording
    return sums, low


def stillness(tables, scenes, *, label: str = "", seed: int = 0, learn: bool = True) -> pd.DataFrame:
    """One test round of every team of `tables` on each scene of `scenes` (as
    `evaluation.evaluate` runs them: streams from ``[seed, id, map]`` with the team's id of
    `evaluation.team_stream_ids`, the learner exploring
    as in training), traced by `StillnessTracker`: one row per (team, map) with the round's
    steps, success, steps at rest, at rest touching an obstacle and the longest such spell;
    for Team Q also the round's mean GLIE ε and its share of steps with ε < `EPS_LOW`."""
    from ..evaluation import team_stream_ids
    from ..training import make_learner, run_rounds, seed_streams

    config = tables.config.replace(algorithm=tables.algo, map=None)
    rows = []
    ks = np.arange(len(tables))
    for m, scene in enumerate(scenes):
        keys = [[seed, i, m] for i in team_stream_ids(tables, ks)]
        streams = seed_streams(keys, config)
        learner = make_learner(config, len(ks), streams, tables, teams=ks, exploration="train")
        eps = epsilon_recorder(learner, config)
        tracker = StillnessTracker()
        log, _ = run_rounds(config, learner, keys, streams[0], 1, fixed_map=scene, learn=learn, on_step=tracker)
        for w, success in zip(log["world"], log["success"]):
            row = {"training": label, "seed": int(tables.seeds[w]), "map": m, "success": bool(success),
                   **tracker.rounds[w][0]}
            if eps is not None:
                row |= {"eps (mean)": eps[0][w] / row["steps"], "eps < 0.01 (share)": eps[1][w] / row["steps"]}
            rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- the answers

def answers(table: pd.DataFrame, boundary: pd.DataFrame, coverage_by: pd.DataFrame, probe: pd.DataFrame) -> list[str]:
    """The study's answers in words, generated from `outcomes`, `judge_boundary`, the mean
    `coverage` per training and single-agent Q's probe counts (notebook 10's last cell)."""
    t = table.set_index("training")
    lines = []
    for _, r in boundary.iterrows():
        lines.append(f"n = {r['n']}: the largest p at which Team Q learns is {r['largest p that learns']} "
                     f"(predicted 1/{r['n']}); prediction 1 {r['prediction 1']} (p <= 1/n: {r['p <= 1/n']}; "
                     f"p >= 2/n: {r['p >= 2/n']})")
    cov = coverage_by.set_index("training")
    if {"n=3 p=1", "n=3 p=1/3"} <= set(cov.index):
        a, b = cov.loc["n=3 p=1"], cov.loc["n=3 p=1/3"]
        key = "... at states with an untried pair"
        lines.append(f"exploration (n = 3, the measure the answer rests on): under p = 1 the team took "
                     f"{a[ANSWER_MEASURE]:.1%} of its training steps with ε < 0.01, under p = 1/3 "
                     f"{b[ANSWER_MEASURE]:.1%}; at states with an untried joint action {a[key]:.1%} and {b[key]:.1%}")
        lines.append(f"joint space (n = 3, secondary: coverage does not separate learning from failing): under "
                     f"p = 1 the team ever tried {1 - a['pairs never tried']:.1%} of the (visited state, joint "
                     f"action) pairs, under p = 1/3 {1 - b['pairs never tried']:.1%}; every joint action of a "
                     f"state was tried in {a['all tried >= 1']:.2%} and {b['all tried >= 1']:.2%} of visited states")

    def judged(name):
        return t.loc[name, "judged"] if name in t.index else "not run"

    def success(name):
        return f"{t.loc[name, 'success after']:.1%}" if name in t.index else "-"

    team_r, single_r = "n=3 p=1 R'", "single R'"
    lines.append(f"reward: with R' (a box at rest earns at most 0) Team Q under p = 1 {judged(team_r)} (trained "
                 f"success {success(team_r)}; with R {success('n=3 p=1')}); single-agent Q with R' "
                 f"{success(single_r)} (with R {success('single')})")
    if len(probe):
        rate = probe["non_greedy"].sum() / probe["actions"].sum()
        noisy = "n=3 p=1 + peer noise"
        lines.append(f"peer noise: single-agent Q's robots took a non-greedy action {rate:.1%} of the time; Team Q "
                     f"under p = 1 with that noise per robot {judged(noisy)} (trained success {success(noisy)}); "
                     f"single-agent Q with one shared stream {success('single shared stream')} against "
                     f"{success('single')} with independent streams")
    return lines
