"""Version 1's judging of the multiverse's grid of worlds (docs/decisions.md, "Verdict rules
(pre-registered)"): every claim judged in every world (`verdicts`), how robust each claim is
across the worlds (`robustness_table`), and the pre-registered headline world (`headline`).

A *world* (`WORLD`) is a map family x a test protocol x learning on/off x a training
decision; the decisions are the study's (`boxpush.study.multiverse.DECISIONS`), passed in, and
every one is compared with the `BASELINE` decision. These are version 1's rules, unchanged, so
that its verdicts stay reproducible beside version 2's (`judge.tables`).
"""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

from ..config import Config
from .effects import normalise
from .verdict import CLAIMS, OUTCOMES, Rules, judge_world

BASELINE = "baseline"
"""The decision every other one is compared with (`verdicts` takes the learners a decision does
not concern from it); the `verdict` command always includes it."""

WORLD = ("family", "protocol", "learn", "decision")


def _claim_decisions(claim: str, decisions: dict) -> list[str]:
    """The decisions in which a claim is judged: those that concern its algorithms (the
    remedy claim: the remedies only; the others: every non-remedy decision)."""
    algos = {"single improves": {"single"}, "team flat": {"team"}, "single better": {"single", "team"},
             "team improves": {"team"}}[claim]
    remedy = claim == "team improves"
    return [d for d, (a, _, _, r) in decisions.items() if set(a) & algos and r == remedy]


def verdicts(log: pd.DataFrame, decisions: Mapping[str, tuple], rules: Rules | None = None,
             max_steps: int | None = None) -> pd.DataFrame:
    """Every claim x metric judged in every world of a multiverse log (`multiverse.run_multiverse`)
    whose training decisions are `decisions` (label: (algorithms it concerns, overrides, rounds
    factor, remedy?), `multiverse.DECISIONS`). An algorithm a decision does not concern is taken
    from the baseline of the same family and protocol."""
    rules = rules or Rules()
    log = normalise(log, max_steps or Config().max_steps)
    known = decisions
    logged = set(log["decision"].unique())  # once: a set of the column per decision walks the whole log each time
    decisions = {d: v for d, v in known.items() if d in logged}
    if decisions and BASELINE not in decisions:
        raise ValueError(f"the multiverse log holds decisions {sorted(decisions)} but not {BASELINE!r}, which "
                         "each of them is compared with: run it with the baseline too")
    rows = []
    for (fam, protocol, learn), world in log.groupby(["family", "protocol", "learn"], sort=True):
        for claim in CLAIMS:
            for d in _claim_decisions(claim, decisions):
                own = known[d][0]
                part = pd.concat([world[(world["algo"] == a) & (world["decision"] == (d if a in own else BASELINE))]
                                  for a in ("single", "team")], ignore_index=True)
                out = judge_world(part, rules, claims=[claim])
                rows.append(out.assign(family=fam, protocol=protocol, learn=bool(learn), decision=d))
    cols = ["claim", "metric", *WORLD, "estimate", "ci_low", "ci_high", "bound", "seeds", "verdict"]
    return pd.concat(rows, ignore_index=True)[cols]


def _flips(g: pd.DataFrame, column: str) -> str:
    """The world dimensions whose value alone changes `column` between two worlds that agree
    in every other dimension, each with its count of such groups: "protocol (2 of 8: ...)"."""
    found = []
    for dim in WORLD:
        rest = [d for d in WORLD if d != dim]
        flips = g.groupby(rest)[column].agg(lambda v: int(v.nunique() > 1))
        if flips.sum():
            values = sorted(map(str, g[dim].unique()))
            found.append(f"{dim} ({int(flips.sum())} of {len(flips)}: {', '.join(values)})")
    return "; ".join(found)


def robustness_table(judged: pd.DataFrame, metric: str = "steps") -> pd.DataFrame:
    """Per claim, on `metric`: in how many worlds it is reproduced, partly reproduced, not
    reproduced, inconclusive (the columns are `verdict.OUTCOMES`, the words of the verdicts
    themselves), out of how many; the world dimensions it hinges on: a dimension whose value
    alone flips "reproduced" between two worlds that agree in every other dimension (with the
    number of such flipping groups); and, in the same way, the dimensions the verdict moves
    with (any change of outcome, e.g. partly to inconclusive), which says what a claim that is
    never reproduced depends on."""
    rows = []
    for claim, g in judged[judged["metric"] == metric].groupby("claim", sort=False):
        counts = g["verdict"].value_counts()
        g = g.assign(reproduced=g["verdict"] == "reproduced")
        hinges = _flips(g, "reproduced") or ("nothing: reproduced in every world" if g["reproduced"].all()
                                             else "nothing: reproduced in no world")
        rows.append({"claim": claim, "paper": CLAIMS[claim], **{o: int(counts.get(o, 0)) for o in OUTCOMES},
                     "worlds": len(g), "hinges on": hinges, "verdict moves with": _flips(g, "verdict") or "nothing"})
    return pd.DataFrame(rows)


def headline(judged: pd.DataFrame, rules: Rules | None = None) -> pd.DataFrame:
    """The verdict of every claim in the pre-registered headline world (`verdict.Rules`:
    family, protocol, learning; baseline decisions), on every metric."""
    rules = rules or Rules()
    w = judged[(judged["family"] == rules.headline_family) & (judged["protocol"] == rules.headline_protocol)
               & (judged["learn"] == rules.headline_learn) & (judged["decision"] == BASELINE)]
    return w.reset_index(drop=True)


