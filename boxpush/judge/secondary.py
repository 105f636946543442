"""The pre-stated secondary analyses of the co-primary table and its multiplicity column
(docs/decisions.md, "The second referee round: protocols, controls and analyses").

* `secondary`: C1–C4 on success instead of steps (the same margins, on the share of rounds
  succeeding), and on steps with the cap cut to `SECONDARY_CAP` (`capped`: each round's
  steps min(steps, 3,000), a round over 3,000 steps counted as failing, the share of the
  3,000-step cap as the metric). Reported beside the co-primary table, never the headline.
* `multiplicity`: each co-primary verdict beside the verdict its Bonferroni-adjusted
  intervals give (two-sided level `BONFERRONI` = 1 − 0.05/30: the bootstrap's 0.083% and
  99.917% percentiles, the same 10,000 resamples), and `CHANGES` where the two differ. The
  per-comparison verdict stays the headline.

Both take a confirmatory test log (`boxpush.study.confirmatory.run`) with whatever test
modes it holds (`tables.TEST_MODES`: learning on and off today, frozen-greedy when its rows
exist), and judge it with `tables.coprimary`, so every rule is the registered one.
"""

from __future__ import annotations

import pandas as pd

from .tables import coprimary

SECONDARY_CAP = 3_000
"""The step cap of the secondary analysis on steps: 3,000 of the paper's 5,000."""

FAMILY = 30
"""The co-primary family's size: C1, C2 ×3, C3 ×3 and C4 ×3 readings under each of three test
modes (learning on, learning off, frozen-greedy); the level is fixed by it even where a log
holds two modes (20 comparisons), so the column does not depend on which results exist."""

FAMILY_ALPHA = 0.05
"""The family-wise error rate the Bonferroni column holds."""

BONFERRONI = 1 - FAMILY_ALPHA / FAMILY
"""The two-sided coverage of each adjusted interval, 1 − 0.05/30 ≈ 99.833%."""

CHANGES = "changes under multiplicity"
"""The mark of a co-primary verdict its Bonferroni-adjusted intervals do not give."""

KEYS = ["label", "claim", "reading", "remedy", "test", "learn", "metric"]
"""The columns that name one comparison of a `coprimary` table."""


def capped(log: pd.DataFrame, cap: int = SECONDARY_CAP) -> pd.DataFrame:
    """A test log cut at `cap` steps: steps min(steps, cap), success only if the goal was
    reached within `cap` steps. Final distance stays the round's own (the log does not hold
    the distance at step `cap`), so C2, where its level rule judges distance, reads it as in
    the co-primary table."""
    steps = log["steps"].astype("int64")
    return log.assign(steps=steps.clip(upper=cap), success=log["success"].astype(bool) & (steps <= cap))


def secondary(log: pd.DataFrame, max_steps: int, cap: int = SECONDARY_CAP) -> pd.DataFrame:
    """The secondary analyses of a confirmatory log: the co-primary comparisons judged on
    success (column ``analysis`` "success"; C2 by its level rule, as in the table) and on
    steps cut at `cap` (``analysis`` "steps, 3,000-step cap"), co-primary rows only."""
    on_success = coprimary(log, max_steps, ("success",))
    on_success = on_success[(on_success["metric"] == "success") | (on_success["claim"] == "team flat")]
    on_cap = coprimary(capped(log, cap), cap)
    parts = [on_success.assign(analysis="success"), on_cap.assign(analysis=f"steps, {cap:,}-step cap")]
    out = pd.concat(parts, ignore_index=True)
    return out[out["co_primary"]].reset_index(drop=True)


def multiplicity(table: pd.DataFrame, adjusted: pd.DataFrame) -> pd.DataFrame:
    """A `coprimary` table with the Bonferroni column: `adjusted` is the same log's `coprimary`
    at `BONFERRONI` coverage; adds ``adjusted_low``, ``adjusted_high``, ``adjusted_verdict``
    and ``multiplicity`` (`CHANGES` where the adjusted verdict differs, else "")."""
    adj = adjusted[KEYS + ["ci_low", "ci_high", "verdict"]].rename(
        columns={"ci_low": "adjusted_low", "ci_high": "adjusted_high", "verdict": "adjusted_verdict"})
    out = table.merge(adj, on=KEYS, how="left", validate="one_to_one")
    differs = out["adjusted_verdict"].notna() & (out["adjusted_verdict"] != out["verdict"]) & out["co_primary"]
    return out.assign(multiplicity=differs.map({True: CHANGES, False: ""}))


def with_multiplicity(log: pd.DataFrame, max_steps: int, metrics: tuple[str, ...] = ("steps",)) -> pd.DataFrame:
    """The co-primary table of a confirmatory log (`tables.coprimary`) with its Bonferroni
    column (`multiplicity`)."""
    return multiplicity(coprimary(log, max_steps, metrics),
                        coprimary(log, max_steps, metrics, confidence=BONFERRONI))
