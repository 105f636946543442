"""The registered rules of the mechanism study (docs/decisions.md, "Predictions for the mechanism", "The
second referee round", prediction 5): when a training learns or fails, the GLIE boundary per team size,
the second round's separating controls, the team-size reading of the paper-scale points and the share
of cells showing the whole Fig. 6-7 pattern, each applied to the test logs the study computes.

The measures of trained tables and traced rounds the study reads besides are
`boxpush.study.mechanism`'s, which re-exports every name of this module (its historical home).
"""

from __future__ import annotations

import pandas as pd

__all__ = ["CONTROLS", "FAILS_LEVEL", "FAILS_TOP", "INCONCLUSIVE", "LEARNS_GAIN", "NEITHER", "NOISE_WORDS",
           "OPTIMISM_WORDS", "PATTERN", "PREDICTION_WORDS", "SEPARATION", "SHARED_WITHIN", "control_outcomes",
           "judge_boundary", "judge_correlated_noise", "judge_learning", "judge_optimism", "judge_prediction",
           "judge_shared_stream", "judge_team_size", "outcomes", "pattern_share", "power_label", "separate",
           "sweep_points", "within"]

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


PREDICTION_WORDS = {"learns": "supported", "fails": "refuted"}
"""Predictions 3 and 4b (docs/decisions.md, "Predictions for the mechanism": "Team Q under p = 1
learns; refuted if it still fails"): the word for the training's registered outcome; a
training that neither learns nor fails leaves the prediction `NEITHER`."""
NEITHER = "neither supported nor refuted"
SHARED_WITHIN = 0.05
"""Prediction 4a's registered margin: refuted if the shared stream's trained success is within
0.05 of independent single-agent Q's, or higher."""


def judge_prediction(judged: str) -> str:
    """Prediction 3 or 4b's outcome from its training's `judge_learning` label."""
    return PREDICTION_WORDS.get(judged, NEITHER)


def judge_shared_stream(shared_after: float, independent_after: float) -> str:
    """Prediction 4a (one shared stream of Boltzmann draws is a loss for single-agent Q) from
    the two trainings' trained success: "refuted" if the shared stream's is within
    `SHARED_WITHIN` of the independent one's or higher, else "supported"."""
    return "refuted" if shared_after - independent_after >= -SHARED_WITHIN else "supported"


def outcomes(log: pd.DataFrame, protocol: str = "restart") -> pd.DataFrame:
    """Per training (``decision``) of a test log with zero-table ("before") and trained
    ("after") rounds: success before and after, the gain, steps after, each with its 95%
    seeds × maps interval (`judge.stats.crossed_ci`), and the registered judgement. Only the
    rounds of test `protocol` are read where the log says ("restart", the headline; or
    "frozen-greedy", learning switched off entirely), so protocols are never pooled."""
    from .stats import cell_means, crossed_ci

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
    from .stats import cell_means, crossed_ci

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


# --------------------------------------------------------------------------- the Fig. 6-7 pattern

PATTERN = {"single before": 4_000, "single after": 1_500, "team": 4_750}
"""The registered thresholds of the paper's full pattern on one (seed, map) cell
(docs/decisions.md, prediction 5): single-agent Q's mean steps >= 4,000 with zero tables and
<= 1,500 trained; Team Q's >= 4,750 (95% of the cap) with zero tables and trained."""


def pattern_share(log: pd.DataFrame, single: str = "single", readings=("R1", "R2", "R3")) -> pd.DataFrame:
    """Per Team Q reading and test mode (``learning in tests``: "off", "on", and "frozen-greedy"
    where the log has it; `tables.in_mode`, never pooled) of the confirmatory study's test log:
    the share of (seed, map) cells showing the whole Fig. 6-7 pattern (`PATTERN`), single-agent
    Q's seed i beside Team Q's seed i, with its seeds × maps interval."""
    from .stats import cell_means, crossed_ci
    from .tables import in_mode

    rows = []
    def steps(g, decision, after):
        part = g[(g["decision"] == decision) & (g["after"] == after)]
        return part, cell_means(part, "steps")

    for mode, said in (("learning off", "off"), ("learning on", "on"), ("frozen-greedy", "frozen-greedy")):
        g = in_mode(log, mode)
        if not len(g):
            continue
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
            rows.append({"reading": reading, "learning in tests": said,
                         "cells": int(full.size), "share with the pattern": est, "low": lo, "high": hi,
                         **{f"share, {k}": float(v.mean()) for k, v in parts.items()}})
    return pd.DataFrame(rows)
