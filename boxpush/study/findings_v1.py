"""docs/findings.md's fragments on version 1's multiverse (`boxpush.study.answer` writes and
checks them with the others): the exploratory dashboard, its worlds judged by the version-2
rules (`judge.tables.judge_grid`, identical worlds merged), and what moved from version 1's
verdicts (`judge.tables.versions_side_by_side`). Each number is written by one of
`numbers`' formatters, each outcome word is a rule's own label, from the results
`numbers.load` reads from the cache."""

from __future__ import annotations

import pandas as pd

from .numbers import Results, count, effect, interval, percent

GLIE = "GLIE c/n(s) (p = 1)"
"""The multiverse's decision that is R1's schedule (`multiverse.DECISIONS`)."""
THREE_X = "3x training"
"""The multiverse's decision that is the paper's remedy "increase the training numbers"."""

CLAIM_NAMES = {"single improves": "C1 single-agent Q improves", "team flat": "C2 Team Q does not improve",
               "single better": "C3 single-agent Q better",
               "team improves": "C4 a remedy, against baseline-trained Team Q"}
"""How the dashboard's rows name each claim (`verdict_v2.CLAIMS`)."""
DECISION_NAMES = {"baseline": "the baseline", GLIE: "GLIE c/n(s)", "tau never restarts": "τ never restarts"}
"""How the prose names a training decision of the multiverse (others by their label)."""


def _counted(counts: pd.Series) -> str:
    """'*a* in 3, *b* in 2' from outcome -> worlds, largest first."""
    return ", ".join(f"*{o}* in {count(n)}" for o, n in counts.sort_values(ascending=False, kind="stable").items())


def _from_decisions(board: pd.DataFrame, claim: str) -> str:
    """How many of a claim's *reproduced* distinct worlds have the GLIE decision: '16 of 19 (l = 30 in 2, ...)'."""
    hits = board[(board["claim"] == claim) & (board["verdict"] == "reproduced")]
    glie = int((hits["decision"] == GLIE).sum())
    if glie == len(hits):
        return f"all {count(glie)}"
    rest = hits[hits["decision"] != GLIE]["decision"].value_counts()
    others = ", ".join(f"{DECISION_NAMES.get(d, d)} in {count(n)}" for d, n in rest.items())
    return f"{count(glie)} of {count(len(hits))} ({others})"


def findings_dashboard(res: Results) -> str:
    """The exploratory dashboard: distinct worlds per version-2 outcome, where C2's and C3's
    reproductions come from, and the remedy "3x training" under both versions' rules."""
    from ..judge.tables import outcome_counts
    from ..judge.verdict_v2 import OUTCOMES

    families = list(dict.fromkeys(res.multiverse["family"]))
    rows = ["| claim | " + " | ".join(OUTCOMES) + " | distinct (grid) worlds |", "|---" * (len(OUTCOMES) + 2) + "|"]
    for _, r in outcome_counts(res.board).iterrows():
        rows.append(f"| {CLAIM_NAMES[r['claim']]} | " + " | ".join(count(r[o]) for o in OUTCOMES)
                    + f" | {count(r['distinct worlds'])} ({count(r['grid worlds'])}) |")
    hits = res.board[res.board["claim"].isin(["team flat", "single better"]) & (res.board["verdict"] == "reproduced")]
    share = (hits["decision"] == GLIE).mean()
    how = "only" if share == 1 else "mostly" if share > 0.5 else "partly"
    v2 = res.grid[res.grid["decision"] == THREE_X]["verdict"].value_counts()
    v1 = res.judged_v1[(res.judged_v1["decision"] == THREE_X) & (res.judged_v1["metric"] == "steps")]
    held = ((res.coprimary["remedy"] == THREE_X).any() if "remedy" in res.coprimary else False)
    where = ("here and, not co-primary, on the held-out family" if held else
             "here only (not on the held-out family: it did not fit the session's compute)")
    return (
        f"**The exploratory dashboard** (the version-1 multiverse's {count(len(res.multiverse))} test rounds on "
        f"{', '.join(families[:-1])} and {families[-1]}, judged by the version-2 rules; identical worlds merged; "
        "not a frequency, since worlds share tables, maps and zero-table units), distinct worlds per outcome on "
        "steps:\n\n" + "\n".join(rows) + "\n\n"
        f"\"Reproduced\" for C2 and C3 comes {how} from the GLIE c/n(s) decision (R1's schedule): "
        f"of the distinct worlds where C2 is reproduced, {_from_decisions(res.board, 'team flat')}; of C3's, "
        f"{_from_decisions(res.board, 'single better')}. The remedy \"3x training\" is judged {where}: against Team "
        f"Q's 1x training it is {_counted(v2)} of its {count(v2.sum())} grid worlds; version 1's rules, against "
        f"zero tables, called it {_counted(v1['verdict'].value_counts())}.")


def findings_moved(res: Results) -> str:
    """What moved from version 1's verdicts to version 2's over the grid's worlds, on steps."""
    from ..judge.tables import versions_side_by_side
    from ..judge.verdict import Rules

    rules = Rules()

    def headline(t: pd.DataFrame) -> pd.Series:
        w = t[(t["family"] == rules.headline_family) & (t["protocol"] == rules.headline_protocol)
              & (t["learn"] == rules.headline_learn) & (t["decision"] == "baseline")
              & (t["claim"] == "single improves")]
        return w[w["metric"] == "steps"].iloc[0]

    h1, h2 = headline(res.judged_v1), headline(res.grid)
    wider = "widens" if h2["ci_high"] - h2["ci_low"] > h1["ci_high"] - h1["ci_low"] else "narrows"
    moves = versions_side_by_side(res.judged_v1, res.grid, by=("decision",))

    def moved(claim, v1: str, v2: str | None = None) -> pd.DataFrame:
        m = moves[moves["claim"].isin([claim] if isinstance(claim, str) else claim) & (moves["verdict v1"] == v1)]
        return m if v2 is None else m[m["verdict v2"] == v2]

    levels = {v2: moved("team flat", "inconclusive", v2) for v2 in ("reproduced", "not reproduced")}
    glie = int(levels["reproduced"][levels["reproduced"]["decision"] == GLIE]["worlds"].sum())
    partly = moved(("single improves", "single better"), "partly").groupby("verdict v2", sort=False)["worlds"].sum()
    remedies = moved("team improves", "reproduced").groupby("verdict v2", sort=False)["worlds"].sum()
    kept = int(remedies.get("reproduced", 0))
    lost = remedies.drop("reproduced", errors="ignore")
    return (
        f"**What moved from version 1.** With maps resampled, the headline interval of single-agent Q's gain on "
        f"{rules.headline_family} {wider} from {interval(h1['ci_low'], h1['ci_high'])} to "
        f"{interval(h2['ci_low'], h2['ci_high'])}; the level rule turns "
        f"{count(levels['reproduced']['worlds'].sum())} of version 1's \"inconclusive\" Team Q grid worlds into "
        f"\"reproduced\" ({count(glie)} of them GLIE c/n(s)) and {count(levels['not reproduced']['worlds'].sum())} "
        f"into \"not reproduced\"; version 1's \"partly\" for C1 and C3 becomes {_counted(partly)} grid worlds; the "
        f"remedies, now judged against Team Q's own training, "
        + (f"lose all {count(lost.sum())}" if kept == 0 else f"keep {count(kept)} and lose {count(lost.sum())}")
        + f" of their version-1 \"reproduced\" worlds ({_counted(lost)}). Notebook 07 tabulates every move.")


FRAGMENTS = {"dashboard": findings_dashboard, "moved": findings_moved}
"""docs/findings.md's fragments on version 1's multiverse, by name (`answer.FRAGMENTS` adds them)."""


# --------------------------------------------------------------------------- version 1's verdict

HEADLINE_ROWS = {"single improves": ("single-agent Q improves with training (Fig. 6, ~5,000 → ~1,000 steps)",
                                     "improve_margin", "single-agent Q improves"),
                 "team flat": ("Team Q does not improve (Fig. 7)", "flat_margin", "Team Q improves"),
                 "single better": ("single-agent Q does better than Team Q after training (Figs. 6d vs 7c)",
                                   "better_margin", "single-agent Q is better")}
"""Version 1's headline table, per claim: the paper's claim, the `verdict.Rules` margin it is
judged against, and what a positive effect means."""
REVERSED = {"single better": "Team Q is better"}
"""What an effect below 0 means, where it is not just "worse"."""


def _where(claim: str, r: pd.Series, margin: float) -> str:
    """Where a version-1 interval lies: against 0 and the claim's margin, and what that means."""
    from .numbers import share

    lo, hi, m = r["ci_low"], r["ci_high"], share(margin).rstrip("0")
    meaning = HEADLINE_ROWS[claim][2]
    if hi < 0:
        return f"the interval is below 0: {REVERSED.get(claim, 'the reverse holds')}"
    if lo <= 0:
        return "the interval covers 0"
    if hi < margin:
        return f"{meaning}, by less than the pre-registered {m} (the interval is above 0, below {m})"
    if lo < margin:
        return f"{meaning}, but not shown to reach the pre-registered {m} (the interval straddles it)"
    return f"{meaning} (the interval is above the pre-registered {m})"


def _levels(res: Results, algo: str, decision: str = "baseline") -> pd.DataFrame:
    """Mean steps and success of `algo` under `decision` in version 1's headline world, before
    and after training (index ``after``), over its test rounds."""
    from ..judge.verdict import Rules

    rules, log = Rules(), res.multiverse
    w = log[(log["family"] == rules.headline_family) & (log["protocol"] == rules.headline_protocol)
            & (log["learn"] == rules.headline_learn) & (log["decision"] == decision) & (log["algo"] == algo)]
    return w.groupby("after")[["steps", "success"]].mean()


def _outcomes(g: pd.DataFrame) -> str:
    """'partly in 11, inconclusive in 13' over version 1's outcomes, in their order."""
    from ..judge.verdict import OUTCOMES

    counts = g["verdict"].value_counts()
    return ", ".join(f"{o} in {count(counts[o])}" for o in OUTCOMES if counts.get(o, 0))


def findings_v1_headline(res: Results) -> str:
    """Version 1's headline table: each claim's effect and verdict in its pre-registered
    headline world, and its outcomes over the baseline worlds and over every world."""
    from ..judge.verdict import Rules
    from ..judge.worlds import headline

    rules = Rules()
    judged = res.judged_v1[res.judged_v1["metric"] == "steps"]
    head = headline(judged, rules).set_index("claim")
    single, team = _levels(res, "single"), _levels(res, "team")
    levels = {
        "single improves": f"{count(single.loc[False, 'steps'])} → {count(single.loc[True, 'steps'])} steps; "
                           f"success {percent(single.loc[False, 'success'])} → {percent(single.loc[True, 'success'])}",
        "team flat": f"{count(team.loc[False, 'steps'])} → {count(team.loc[True, 'steps'])} steps; success "
                     f"{percent(team.loc[False, 'success'])} → {percent(team.loc[True, 'success'])}",
        "single better": f"after training single-agent Q {count(single.loc[True, 'steps'])} steps, Team Q "
                         f"{count(team.loc[True, 'steps'])}"}
    base = judged[judged["decision"] == "baseline"]
    per_world = base.groupby(["family", "protocol", "learn"]).ngroups
    rows = ["| claim (paper) | headline world: effect on steps, share of the 5,000-step cap | verdict | in the "
            f"{count(per_world)} baseline worlds ({count(base['family'].nunique())} families × "
            f"{count(base['protocol'].nunique())} protocols × learning on/off) | in all worlds (× the decisions that "
            "concern the claim) |",
            "|---|---|---|---|---|"]
    for claim, (paper, margin, _) in HEADLINE_ROWS.items():
        r, every = head.loc[claim], judged[judged["claim"] == claim]
        hits = every[every["verdict"] == "reproduced"]["decision"].value_counts()
        where = ", ".join(f"{DECISION_NAMES.get(d, d)} in {count(n)}" for d, n in hits.items())
        decisions = ", ".join(DECISION_NAMES.get(d, d) for d in dict.fromkeys(every["decision"]))
        rows.append(f"| {paper} | {effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])} ({levels[claim]}) | "
                    f"**{r['verdict']}**: {_where(claim, r, getattr(rules, margin))} | "
                    f"{_outcomes(base[base['claim'] == claim])} | {count(len(every))} worlds ({decisions}): "
                    f"{_outcomes(every)}" + (f" (reproduced under {where})" if len(hits) else "") + " |")
    decisions = res.multiverse["decision"].nunique()
    return (f"At the paper's scale (10 seeds × 10,000 training rounds of at most 5,000 steps; "
            f"{count(len(res.multiverse))} test rounds over all {count(decisions)} training decisions), the "
            "headline world with the **baseline decisions**, and the counts over every world (`python -m boxpush "
            "verdict` prints them):\n\n" + "\n".join(rows))


FRAGMENTS["v1headline"] = findings_v1_headline
