"""The pieces the generated answer's sentences are made of (`boxpush.study.answer`,
`boxpush.study.readme`): a co-primary row said as its registered label with its effect and
interval, the levels and counts a sentence quotes, and the comparative words a sentence uses,
each computed from the results (`against_size`, `changes`, `lifts`) or, where a sentence rests
on a premise the numbers must support, checked (`holds`: a premise the results no longer
support stops the generator with `Unsupported`, naming the sentence, rather than print it)."""

from __future__ import annotations

import pandas as pd

from .findings_v1 import THREE_X
from .numbers import Results, effect, interval

__all__ = ["C4_CONJECTURE", "PAPER_C1", "Unsupported", "against_size", "both_readings", "changes", "failed_rounds",
           "holds", "lifts", "multiplicity_mark", "said", "three_times", "tuned"]

C4_CONJECTURE = "a conjecture of the paper, not a result it shows: Sec. V's \"two possible ways to improve\""
"""What C4 is, said beside its verdict."""


def multiplicity_mark(r: pd.Series) -> str:
    """" (changes under multiplicity)" where the row's Bonferroni verdict differs, else ""."""
    return f" ({r['multiplicity']})" if r.get("multiplicity") else ""


def said(r: pd.Series) -> str:
    """A co-primary row as its registered label and its effect with the interval."""
    return f"{r['verdict']}, {effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])}{multiplicity_mark(r)}"


def failed_rounds(res: Results, reading: str) -> tuple[int, int]:
    """(successes, test rounds) of `reading`'s trained Team Q, learning on and off together."""
    from ..judge.tables import in_mode

    t = pd.concat([in_mode(res.test, mode) for mode in ("learning on", "learning off")])
    t = t[(t["decision"] == reading) & t["after"]]
    return int(t["success"].sum()), len(t)


class Unsupported(ValueError):
    """A hand-written premise of a generated sentence that the results no longer support: the
    sentence must be rewritten where its fragment is rendered, not printed."""


def holds(premise: bool, sentence: str) -> None:
    """Refuse (`Unsupported`, naming `sentence`) to render a sentence whose premise is false."""
    if not premise:
        raise Unsupported(f"the generated sentence {sentence!r} is not what these results support: rewrite it "
                          "where its fragment is rendered (boxpush/study: answer, readme, findings)")


PAPER_C1 = 0.8
"""C1's size as the paper's Figs. 6-7 show it: 5,000 → 1,000 steps, 0.8 of the step cap."""


def against_size(r: pd.Series, size: float, what: str) -> str:
    """Where a row's interval lies against `size`: "short of WHAT", "beyond WHAT" or "straddling WHAT"."""
    return (f"short of {what}" if r["ci_high"] < size else f"beyond {what}" if r["ci_low"] > size
            else f"straddling {what}")


def changes(first: float, second: float, words: tuple[str, str]) -> str:
    """The first of `words` when `second` is further from 0 than `first` (a gain grows, a lead widens), else
    the second."""
    return words[0] if abs(second) > abs(first) else words[1]


def lifts(res: Results, reading: str) -> bool:
    """Whether `reading`'s remedy (the GLIE power halved) succeeds more often than its own training, learning on."""
    return res.success(f"{reading} remedy") > res.success(reading)


def three_times(res: Results, test: str = "learning on") -> pd.Series | None:
    """R2's "3x training" against R2's own training (the paper's other remedy, Sec. V; not
    co-primary) in test mode `test`, or None where the results do not hold it (results version 1)."""
    t = res.coprimary
    if "remedy" not in t:
        return None
    rows = t[(t["remedy"] == THREE_X) & (t["test"] == test) & (t["metric"] == "steps")]
    return rows.iloc[0] if len(rows) else None


def tuned(res: Results, learner: str, test: str = "learning on") -> pd.Series:
    """The contest table's row of tuned `learner` on the held-out family in test mode `test`."""
    t = res.contest
    return t[(t["family"] == "heldout") & (t["learner"] == learner) & (t["test"] == test)].iloc[0]


def both_readings(res: Results, claim: str) -> str:
    """The labels of `claim` under R1 and R3 (learning on): one when they agree."""
    r1, r3 = (res.claim(claim, r)["verdict"] for r in ("R1", "R3"))
    return f"*{r1}* under both" if r1 == r3 else f"*{r1}* under R1 and *{r3}* under R3"
