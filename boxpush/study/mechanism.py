"""The mechanism behind Team Q's failure under some readings of "the GLIE policy": how much of
the joint-action space trained tables have ever tried.

A Team Q table holds Q(s, a) for 8192 states x 6^n joint actions, starting at +0.0; the
update Q(s, a) <- (1 - ε)·Q(s, a) + ε·(r + β·max Q(s', ·)) moves every pair it touches away
from +0.0 (exactly 0 would need r + β·max Q(s', ·) = 0 to the last bit, which the
continuous rewards of eq. 5 never give), so a pair whose bits are not +0.0 has been tried at
least once. `joint_coverage` reads that off trained `Tables`, with the visits n(s) that set
GLIE's ε (Sec. III).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd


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


# --------------------------------------------------------------------------- learning outcomes

LEARNS_GAIN = 0.1
"""Registered rule (docs/decisions.md, "Predictions for the mechanism"): a training *learns*
when trained success exceeds untrained success by at least 0.1 with the interval above 0."""
FAILS_LEVEL, FAILS_TOP = 0.05, 0.10
"""... and *fails* when trained success is at most 5% with the interval's top below 10%."""


def judge_learning(gain: tuple[float, float, float], after: tuple[float, float, float]) -> str:
    """"learns", "fails" or "neither" from the success gain (estimate, low, high) and the
    trained success level (estimate, low, high), by the registered rule."""
    if gain[0] >= LEARNS_GAIN and gain[1] > 0:
        return "learns"
    if after[0] <= FAILS_LEVEL and after[2] < FAILS_TOP:
        return "fails"
    return "neither"


def outcomes(log: pd.DataFrame, protocol: str = "restart") -> pd.DataFrame:
    """Per training (``decision``) of a test log with zero-table ("before") and trained
    ("after") rounds: success before and after, the gain, steps after, each with its 95%
    seeds × maps interval (`judge.stats.crossed_ci`), and the registered judgement. Only the
    rounds of test `protocol` are read where the log says ("restart", the headline; or
    "frozen-greedy", learning switched off entirely), so protocols are never pooled."""
    from ..judge.stats import cell_means, crossed_ci

    if "protocol" in log.columns:
        log = log[log["protocol"] == protocol]
    rows = []
    for decision, g in log.groupby("decision", sort=False):
        before, after = g[~g["after"]], g[g["after"]]
        seeds = sorted(set(before["seed"]) & set(after["seed"]))
        maps = sorted(set(before["map"]) & set(after["map"]))
        sb = cell_means(before.assign(success=before["success"].astype(float)), "success", seeds, maps)
        sa = cell_means(after.assign(success=after["success"].astype(float)), "success", seeds, maps)
        lvl, gain = crossed_ci(sa), crossed_ci(sa, sb, paired=True)
        steps = crossed_ci(cell_means(after, "steps", seeds, maps))
        rows.append({"training": decision, "algo": g["algo"].iloc[0], "seeds": len(seeds), "maps": len(maps),
                     "success before": crossed_ci(sb)[0], "success after": lvl[0], "after low": lvl[1],
                     "after high": lvl[2], "gain": gain[0], "gain low": gain[1], "gain high": gain[2],
                     "steps after": steps[0], "steps low": steps[1], "steps high": steps[2],
                     "judged": judge_learning(gain, lvl)})
    return pd.DataFrame(rows)


def sweep_points(table: pd.DataFrame) -> pd.DataFrame:
    """The sweep's rows of an `outcomes` table (labels ``n=N p=P``) with n and p as numbers,
    sorted by n, then p."""
    parsed = table["training"].str.extract(r"^n=(\d) p=(\d+)(?:/(\d+))?$")
    keep = parsed[0].notna()
    t = table[keep].copy()
    t["n"] = parsed.loc[keep, 0].astype(int)
    t["p"] = parsed.loc[keep, 1].astype(float) / parsed.loc[keep, 2].fillna("1").astype(float)
    return t.sort_values(["n", "p"]).reset_index(drop=True)


def judge_boundary(table: pd.DataFrame) -> pd.DataFrame:
    """Prediction 1 per team size n, from `outcomes` rows labelled ``n=N p=P`` (the sweep's):
    *supported* when every p ≤ 1/n learns and every p ≥ 2/n fails, *refuted* when some p ≤ 1/n
    fails or some p ≥ 2/n learns, else *inconclusive*; with the largest p that learns."""
    rows = []
    t = sweep_points(table)
    for n, g in t.groupby("n"):
        low, high = g[g["p"] <= 1 / n + 1e-12], g[g["p"] >= 2 / n - 1e-12]
        if (low["judged"] == "fails").any() or (high["judged"] == "learns").any():
            verdict = "refuted"
        elif (low["judged"] == "learns").all() and (high["judged"] == "fails").all():
            verdict = "supported"
        else:
            verdict = "inconclusive"
        learned = g.loc[g["judged"] == "learns", "p"]
        rows.append({"n": int(n), "predicted p*": f"1/{int(n)}", "largest p that learns":
                     _power_text(learned.max()) if len(learned) else "none",
                     "p <= 1/n": ", ".join(f"{_power_text(p)}: {j}" for p, j in zip(low["p"], low["judged"])),
                     "p >= 2/n": ", ".join(f"{_power_text(p)}: {j}" for p, j in zip(high["p"], high["judged"])),
                     "prediction 1": verdict})
    return pd.DataFrame(rows)


def _power_text(p: float) -> str:
    return power_label(float(p))


def power_label(p: float) -> str:
    """The label of GLIE power p: "1", "2/3", "1/2", "1/3", "1/4"."""
    for text, value in (("1", 1.0), ("2/3", 2 / 3), ("1/2", 1 / 2), ("1/3", 1 / 3), ("1/4", 1 / 4)):
        if p == value:
            return text
    return f"{p:g}"


# --------------------------------------------------------------------------- the second round's controls

SEPARATION = 0.1
"""Registered (docs/decisions.md, "The second referee round"): a control is *within 0.1* of a
reference when the interval of their difference in success lies inside [-0.1, 0.1]."""

OPTIMISM_WORDS = ("an optimistic start", "the at-rest reward")
"""The optimism-matched control's explanations: its trained success within 0.1 of R''s, or of R's."""
NOISE_WORDS = ("coordination", "dependence")
"""The correlated-noise control's explanations: its zero-table success within 0.1 of the
independent learner's (the shared stream's effect is coordination of the pushes), or of the
shared stream's (it is dependence of the noise)."""
INCONCLUSIVE = "inconclusive"


def within(diff: tuple[float, float, float], margin: float = SEPARATION) -> bool:
    """Whether the interval (estimate, low, high) of a difference lies inside [-margin, margin]."""
    return -margin <= diff[1] and diff[2] <= margin


def separate(to_first: tuple[float, float, float], to_second: tuple[float, float, float],
             words: tuple[str, str]) -> str:
    """The registered separating outcome: words[0] when the control is within 0.1 of the first
    reference only, words[1] when within 0.1 of the second only, else "inconclusive" (neither,
    or an interval spanning both)."""
    near = within(to_first), within(to_second)
    return words[0] if near == (True, False) else words[1] if near == (False, True) else INCONCLUSIVE


def judge_optimism(to_shifted: tuple[float, float, float], to_paper: tuple[float, float, float]) -> str:
    """The optimism-matched control's outcome from the intervals of its trained success minus
    R''s (`to_shifted`) and minus R's (`to_paper`): "an optimistic start", "the at-rest
    reward" or "inconclusive"."""
    return separate(to_shifted, to_paper, OPTIMISM_WORDS)


def judge_correlated_noise(to_independent: tuple[float, float, float], to_shared: tuple[float, float, float]) -> str:
    """The correlated-noise control's outcome from the intervals of its zero-table success
    minus independent single-agent Q's and minus the shared stream's: "coordination",
    "dependence" or "inconclusive"."""
    return separate(to_independent, to_shared, NOISE_WORDS)


CONTROLS = {
    "optimism, single-agent Q": ("single Q0", "single R'", "single", True, judge_optimism),
    "optimism, Team Q (p = 1)": ("n=3 p=1 Q0", "n=3 p=1 R'", "n=3 p=1", True, judge_optimism),
    "correlated noise": ("single shifted stream", "single", "single shared stream", False, judge_correlated_noise),
}
"""Each control of the second round: (its training, the first and second references, whether
trained (True) or zero-table (False) success is compared, the judging function)."""


def control_outcomes(log: pd.DataFrame, protocol: str = "restart") -> pd.DataFrame:
    """Per control of `CONTROLS` whose trainings the test log holds (rounds of `protocol`):
    the compared success of the control and its references, the differences with their
    seeds × maps intervals (unpaired: independent trainings on the same maps) and the
    registered outcome."""
    from ..judge.stats import cell_means, crossed_ci

    if "protocol" in log.columns:
        log = log[log["protocol"] == protocol]
    rows = []
    for name, (control, first, second, trained, judge) in CONTROLS.items():
        parts = [log[(log["decision"] == d) & (log["after"] == trained)] for d in (control, first, second)]
        if any(len(p) == 0 for p in parts):
            continue
        maps = sorted(set.intersection(*(set(p["map"]) for p in parts)))
        cells = [cell_means(p.assign(success=p["success"].astype(float)), "success", maps=maps) for p in parts]
        d1, d2 = crossed_ci(cells[0], cells[1], paired=False), crossed_ci(cells[0], cells[2], paired=False)
        rows.append({"control": name, "compared": "trained" if trained else "zero tables",
                     "success": crossed_ci(cells[0])[0], "first reference": first,
                     "first's success": crossed_ci(cells[1])[0], "second reference": second,
                     "second's success": crossed_ci(cells[2])[0],
                     "minus first": d1[0], "first low": d1[1], "first high": d1[2],
                     "minus second": d2[0], "second low": d2[1], "second high": d2[2],
                     "outcome": judge(d1, d2)})
    return pd.DataFrame(rows)


def judge_team_size(paper: pd.DataFrame) -> dict[str, str]:
    """The registered reading of the paper-scale points (`outcomes` of the mechanism study's
    paper points): "The boundary rises with team size" is said ("supported") only if at
    n = 4 some p ≥ 1/2 learns while at n = 3 p = 1 fails, and single-agent Q at n = 2
    learns; otherwise "not supported", and where single-agent Q does not learn at n = 2 the
    n = 2 comparison is "confounded" (a team of two cannot learn the task either way)."""
    t = sweep_points(paper)
    judged = {(int(n), float(p)): j for n, p, j in zip(t["n"], t["p"], t["judged"])}
    n4 = any(j == "learns" for (n, p), j in judged.items() if n == 4 and p >= 0.5 - 1e-12)
    n3 = judged.get((3, 1.0)) == "fails"
    single2 = paper.loc[paper["training"] == "single n=2", "judged"]
    two = len(single2) > 0 and single2.iloc[0] == "learns"
    return {"rises with team size": "supported" if n4 and n3 and two else "not supported",
            "n = 2": "unconfounded" if two else "confounded"}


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
    """An `on_step` hook of `training.run_rounds`: per world and round, the steps at rest, the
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


# --------------------------------------------------------------------------- the Fig. 6-7 pattern

PATTERN = {"single before": 4_000, "single after": 1_500, "team": 4_750}
"""The registered thresholds of the paper's full pattern on one (seed, map) cell
(docs/decisions.md, prediction 5): single-agent Q's mean steps >= 4,000 with zero tables and
<= 1,500 trained; Team Q's >= 4,750 (95% of the cap) with zero tables and trained."""


def pattern_share(log: pd.DataFrame, single: str = "single", readings=("R1", "R2", "R3")) -> pd.DataFrame:
    """Per Team Q reading and protocol (``learn``) of the confirmatory study's test log: the
    share of (seed, map) cells showing the whole Fig. 6-7 pattern (`PATTERN`), single-agent Q's
    seed i beside Team Q's seed i, with its seeds × maps interval."""
    from ..judge.stats import cell_means, crossed_ci

    rows = []
    def steps(g, decision, after):
        part = g[(g["decision"] == decision) & (g["after"] == after)]
        return part, cell_means(part, "steps")

    for learn, g in log.groupby("learn"):
        (s0, sb), (_, sa) = steps(g, single, False), steps(g, single, True)
        for reading in readings:
            (t0, tb), (_, ta) = steps(g, reading, False), steps(g, reading, True)
            if not len(t0) or not len(s0):
                continue
            full = ((sb >= PATTERN["single before"]) & (sa <= PATTERN["single after"])
                    & (tb >= PATTERN["team"]) & (ta >= PATTERN["team"])).astype(float)
            parts = {"single only": (sb >= PATTERN["single before"]) & (sa <= PATTERN["single after"]),
                     "team only": (tb >= PATTERN["team"]) & (ta >= PATTERN["team"])}
            est, lo, hi = crossed_ci(full)
            rows.append({"reading": reading, "learning in tests": "on" if learn else "off",
                         "cells": int(full.size), "share with the pattern": est, "low": lo, "high": hi,
                         **{f"share, {k}": float(v.mean()) for k, v in parts.items()}})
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
