"""The verdict's rules, version 2: the pieces registered in docs/decisions.md ("Verdict
rules, version 2 (pre-registered)") before any result under them existed.

* `stats.crossed_ci`: the percentile bootstrap over seeds × maps (both random: a trained team
  and a map are crossed random effects), resampling seeds and maps independently with
  replacement (Owen 2007's two-way "pigeonhole" bootstrap) over per-(seed, map) means
  (`stats.cell_means`), the design "crossed" of `effects.paired_effect` and
  `effects.unpaired_effect`.
* `effects.judge_improvement`: an improvement claim with five outcomes (version 1's "partly"
  split into "smaller than claimed" and "size unresolved").
* `judge_level`: the level rule for Fig. 7's "Team Q does not improve / always fails".

Version 1 (`boxpush.judge.verdict`) is unchanged and stays reproducible.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .effects import BOUND_SHARE, column, judge_improvement, paired_effect, unpaired_effect
from .stats import CONFIDENCE, cell_means, crossed_ci

OUTCOMES = ("reproduced", "smaller than claimed", "size unresolved", "not reproduced", "inconclusive")
"""The outcomes of a version-2 verdict, from the claim's full support to none."""

LEVEL_SUCCESS = 0.05
"""C2's level: after training, the interval of Team Q's success lies at or below 5%."""
LEVEL_STEPS = 0.95
"""C2's level: after training, the interval of Team Q's steps (share of the cap) lies at or above 95%."""
FLAT_MARGIN = 0.1
"""C2's "does not improve" margin, version 1's `Rules.flat_margin`, unchanged."""


def judge_level(success_after: tuple[float, float], steps_after: tuple[float, float],
                improvement: tuple[float, float], margin: float = FLAT_MARGIN) -> str:
    """Fig. 7's level claim ("near 5,000 steps before and after; the robots always fail").

    `success_after` and `steps_after` are the intervals (low, high) of trained Team Q's
    success and steps (share of the cap); `improvement` the interval of its improvement on
    the judged metric (final distance when steps and success of both conditions sit at the
    cap, else steps). Reproduced when the success interval lies at or below `LEVEL_SUCCESS`,
    the steps interval at or above `LEVEL_STEPS` and the improvement's top is below
    `margin` with its low end at most 0; smaller than claimed when the levels hold and the
    improvement is real but below `margin`; not reproduced when the success interval lies
    above `LEVEL_SUCCESS` or the improvement's low end reaches `margin`; inconclusive
    otherwise (or without intervals)."""
    values = (*success_after, *steps_after, *improvement)
    if not all(np.isfinite(values)):
        return "inconclusive"
    (s_low, s_high), (t_low, _), (i_low, i_high) = success_after, steps_after, improvement
    if s_low > LEVEL_SUCCESS or i_low >= margin:
        return "not reproduced"
    if s_high <= LEVEL_SUCCESS and t_low >= LEVEL_STEPS and i_high < margin:
        return "reproduced" if i_low <= 0 else "smaller than claimed"
    return "inconclusive"


# --------------------------------------------------------------------------- judging a claim

IMPROVE_MARGIN = 0.4
"""C1's margin, version 1's `Rules.improve_margin`, unchanged."""
BETTER_MARGIN = 0.2
"""C3's margin, version 1's `Rules.better_margin`, unchanged."""
REMEDY_MARGIN = 0.1
"""C4's margin (a remedy against the reading's own training), version 1's `Rules.flat_margin`."""
# BOUND_SHARE (`effects`): version 1's floor; for C2 it chooses final distance as the judged metric.

CLAIMS = {
    "single improves": ("C1", "Single-agent Q improves with training (Fig. 6: ~5,000 -> ~1,000 steps)"),
    "team flat": ("C2", "Team Q does not improve with training: near 5,000 steps, always fails (Fig. 7)"),
    "single better": ("C3", "Single-agent Q does better than Team Q after training (Figs. 6d vs 7c)"),
    "team improves": ("C4", "The paper's remedy makes Team Q improve, against its own training (Sec. V)"),
}
"""The claims of version 2: name -> (co-primary label, the paper's claim)."""


def level(after: pd.DataFrame, metric: str, confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """The mean of `metric` after training and its seeds × maps interval."""
    return crossed_ci(cell_means(after, column(metric)), confidence=confidence)


def at_floor(before: pd.DataFrame, after: pd.DataFrame) -> bool:
    """Version 1's floor: more than `BOUND_SHARE` of the rounds of both conditions fail."""
    return all(1 - p["success"].astype(float).mean() > BOUND_SHARE for p in (before, after))


def judge_claim(claim: str, parts: dict[str, pd.DataFrame], metric: str = "steps", *,
                confidence: float = CONFIDENCE) -> dict:
    """One claim judged by the version-2 rules on normalised test logs: `parts` holds "single
    before", "single after", "team before", "team after" and, for "team improves", "team
    baseline after" (Team Q trained with the reading's own schedule), as the claim needs.

    C1 and C4 are paired improvements (margins `IMPROVE_MARGIN`, `REMEDY_MARGIN`), C3 an
    unpaired one (`BETTER_MARGIN`), all judged by `judge_improvement` on `metric`; C2 is the
    level rule (`judge_level`), whose judged metric is final distance when both conditions
    sit at the floor and steps otherwise (`metric` does not apply to it). Every interval has
    coverage `confidence` (the multiplicity column's is `secondary.BONFERRONI`). Returns the
    effect's columns (`paired_effect`), the margin, the judged metric and the verdict, and for
    C2 the levels of trained success and steps."""
    if claim == "single improves":
        e = paired_effect(parts["single before"], parts["single after"], metric, confidence=confidence)
        return {**e, "metric": metric, "margin": IMPROVE_MARGIN,
                "verdict": judge_improvement(e["ci_low"], e["ci_high"], IMPROVE_MARGIN)}
    if claim == "single better":
        e = unpaired_effect(parts["single after"], parts["team after"], metric, confidence=confidence)
        return {**e, "metric": metric, "margin": BETTER_MARGIN,
                "verdict": judge_improvement(e["ci_low"], e["ci_high"], BETTER_MARGIN)}
    if claim == "team improves":
        e = paired_effect(parts["team baseline after"], parts["team after"], metric, confidence=confidence)
        return {**e, "metric": metric, "margin": REMEDY_MARGIN,
                "verdict": judge_improvement(e["ci_low"], e["ci_high"], REMEDY_MARGIN)}
    if claim != "team flat":
        raise ValueError(f"claim {claim!r} is unknown: choose one of {list(CLAIMS)}")
    before, after = parts["team before"], parts["team after"]
    judged = "distance" if at_floor(before, after) else "steps"
    e = paired_effect(before, after, judged, confidence=confidence)
    success, steps = level(after, "success", confidence), level(after, "steps", confidence)
    verdict = judge_level(success[1:], steps[1:], (e["ci_low"], e["ci_high"]))
    return {**e, "metric": judged, "margin": FLAT_MARGIN, "verdict": verdict,
            "success_after": success[0], "success_low": success[1], "success_high": success[2],
            "steps_after": steps[0], "steps_low": steps[1], "steps_high": steps[2]}


def summarise_crossed(df: pd.DataFrame, values, by=()) -> pd.DataFrame:
    """Per group of `by`: for each of `values`, the mean over the group's (seed, map) cells and
    its seeds x maps interval (`crossed_ci`), as columns ``<value>``, ``<value>_low``,
    ``<value>_high``, with ``seeds`` and ``maps`` (the columns of `stats.summarise`, whose
    interval resamples seeds only)."""
    rows = []
    groups = df.groupby(list(by), sort=True, observed=True) if len(by) else [((), df)]
    for key, g in groups:
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(by, key)) | {"seeds": int(g["seed"].nunique()), "maps": int(g["map"].nunique())}
        for v in values:
            est, lo, hi = crossed_ci(cell_means(g, v))
            if g["seed"].nunique() < 2:  # one seed: the mean, no interval (as `stats.summarise`)
                est = float(g.groupby(["seed", "map"])[v].mean().mean())
            row |= {v: est, f"{v}_low": lo, f"{v}_high": hi}
        rows.append(row)
    return pd.DataFrame(rows)
