"""The README's generated fragments (`answer.FRAGMENTS`' "README.md"): the answer in plain
words, the table of registered labels, its robustness to the physics' last bits (results
version 1 beside version 2), the mechanism's why and the contest sentence, each number written
by `numbers`' formatters from the results cache and each comparative word computed or checked
(`sentences`)."""

from __future__ import annotations

import pandas as pd

from .findings import LEARNER_NAMES
from .numbers import Results, count, effect, percent
from .sentences import (
    PAPER_C1,
    against_size,
    both_readings,
    changes,
    failed_rounds,
    holds,
    lifts,
    said,
    three_times,
)

__all__ = ["FRAGMENTS", "readme_contest", "readme_coprimary", "readme_fragile", "readme_plain", "readme_why",
           "standing"]


def readme_plain(res: Results) -> str:
    """The README's answer in plain words; each comparative word computed, each premise checked (`holds`)."""
    c1 = res.claim("single improves")
    r1, r3 = failed_rounds(res, "R1"), failed_rounds(res, "R3")
    c3, c3_off = res.claim("single better", "R2"), res.claim("single better", "R2", "learning off")
    holds(c1["ci_low"] > 0, "Single-agent Q learns")
    holds(all(res.claim("team flat", r)["verdict"] == "reproduced" for r in ("R1", "R3"))
          and res.claim("team flat", "R2")["verdict"] == "not reproduced",
          "Whether Team Q fails depends on how fast its ε decays")
    holds(lifts(res, "R1") and lifts(res, "R3"), "more exploration ... lifts it")
    holds(c3["ci_high"] < 0 and c3_off["ci_high"] < 0, "[Team Q under R2] leads")
    sizes = (against_size(c1, PAPER_C1, "the paper's 0.8") + ", "
             + against_size(c1, c1["margin"], f"the margin {c1['margin']:g}"))
    text = (
        f"**In plain words.** Single-agent Q learns: on 40 held-out maps "
        f"{percent(res.success('single', after=False))} → {percent(res.success('single'))} of test rounds reach "
        f"the goal (C1 *{c1['verdict']}*: {sizes}). Whether Team Q fails depends on how "
        "fast its ε decays. With ε = c/n(s) per robot (R1, not GLIE over joint actions) or per team (R3, GLIE) it "
        f"succeeds in {count(r1[0] + r3[0])} of {count(r1[1] + r3[1])} test rounds (C3 "
        f"{both_readings(res, 'single better')}); more exploration, the paper's conjectured remedy, lifts it to "
        f"{percent(res.success('R1 remedy'))} and {percent(res.success('R3 remedy'))}. With c/n(s)^(1/3) per "
        f"robot (R2) it learns ({percent(res.success('R2'))}) and leads (C3 *{c3['verdict']}*). Frozen tables "
        f"(learning off) leave {percent(res.success('single', test='learning off'))} and "
        f"{percent(res.success('R2', test='learning off'))} (R2; Team Q's lead "
        f"{changes(c3['estimate'], c3_off['estimate'], ('widening', 'narrowing'))} to {effect(c3_off['estimate'])}).")
    if "frozen-greedy" in res.modes():
        holds(all(res.success(t, test="frozen-greedy") < res.success(t) / 2 for t in ("single", "R2")),
              "most success is learned within the test round")
        g1, g3 = res.claim("single improves", test="frozen-greedy"), res.claim("single better", "R2", "frozen-greedy")
        text += (f" Frozen and greedy: {percent(res.success('single', test='frozen-greedy'))} and "
                 f"{percent(res.success('R2', test='frozen-greedy'))} (C1 *{g1['verdict']}*, C3 under R2 "
                 f"*{g3['verdict']}*): most success is learned within the test round.")
    return text


def readme_coprimary(res: Results) -> str:
    """The README's table of registered labels, learning on in the test rounds (with R2's 3x
    training, not co-primary, where the results hold it)."""
    three = three_times(res)
    rows = ["| claim | R1 | R2 | R3 |", "|---|---|---|---|",
            f"| C1 single-agent Q improves | {said(res.claim('single improves'))} (all readings) | | |",
            "| C2 Team Q never learns (Fig. 7) | " + " | ".join(
                f"{f['verdict']}, {percent(f['success_after'])} success"
                for f in (res.claim("team flat", r) for r in ("R1", "R2", "R3"))) + " |",
            "| C3 single-agent Q does better | "
            + " | ".join(said(res.claim("single better", r)) for r in ("R1", "R2", "R3")) + " |",
            "| C4 more exploration helps Team Q (the paper's conjecture"
            + ("" if three is not None else "; its 3× training dropped for compute") + ") | "
            + " | ".join(said(res.claim("team improves", r)) for r in ("R1", "R2", "R3")) + " |"]
    if three is not None:
        rows.append(f"| C4′ 3× training helps Team Q (not co-primary) | | {said(three)} | |")
    return "\n".join(rows)


def readme_why(res: Results) -> str:
    """The README's why: the mechanism study's registered outcomes for the at-rest reward and peer noise."""
    still = res.derived["stillness"]
    p1 = still[still["training"] == "n=3 p=1"]
    holds(p1["at rest"].sum() / p1["steps"].sum() > 0.5, "trained Team Q under c/n(s) leaves the box at rest")
    shifted, noisy = res.mechanism("n=3 p=1 R'"), res.mechanism("n=3 p=1 + peer noise")
    return (
        f"**Why (notebook 10).** Under c/n(s) Team Q turns greedy early and leaves the box at rest on "
        f"{percent(p1['at rest'].sum() / p1['steps'].sum())} of traced steps. Zero tables → trained, making rest "
        f"earn at most 0 (R′): {percent(shifted['success before'])} → {percent(shifted['success after'])}, "
        f"*{shifted['judged']}*; adding single-agent Q's {percent(res.noise)} random actions: "
        f"{percent(noisy['success before'])} → {percent(noisy['success after'])}, *{noisy['judged']}*.")


MODE_PHRASES = {"learning on": "with learning on", "learning off": "with learning off"}


def _comparison(r: pd.Series) -> str:
    """A co-primary comparison named as the README names it: "C4 under R2 with learning off"."""
    return f"{r['label']}{' under ' + r['reading'] if r['reading'] else ''} {MODE_PHRASES[r['test']]}"


def standing(ranking: pd.DataFrame, learn: bool) -> str:
    """The registered rule's outcome of a contest ranking (`contest.best_learner`'s rows, column
    ``learn``) in one protocol: the best learner, ahead of all or tied with whom."""
    g = ranking[ranking["learn"].astype(bool) == learn]
    tied = [LEARNER_NAMES[a] for a, ahead in zip(g["against"], g["ahead"].astype(bool)) if not ahead]
    return f"{LEARNER_NAMES[g['best'].iloc[0]]} " + (f"tied with {', '.join(tied)}" if tied else "ahead of all")


def readme_fragile(res: Results) -> str:
    """The README's robustness to the physics' last bits: every co-primary verdict and the
    contest's ranking under results version 1 (`versions.read_snapshot`) beside version 2's,
    each verdict that moved named as fragile with its two numbers, and how many shifts exceed
    the registered 3 s (`versions.side_by_side`)."""
    from . import versions

    v1 = versions.read_snapshot()
    both = versions.side_by_side(v1["coprimary"], res.coprimary)
    ranks = res.rankings[res.rankings["test"].isin(versions.COMPARED_MODES)]
    ranks = ranks.assign(learn=ranks["test"] == "learning on")
    ranked = versions.ranking_side_by_side(v1["contest"], ranks)
    moved = both[both["fragile"]]
    verdicts = ("none moves" if moved.empty else "fragile: " + "; ".join(
        f"{_comparison(r)}, *{r['verdict v1']}* {effect(r['estimate v1'])} → *{r['verdict v2']}* "
        f"{effect(r['estimate v2'])}" for _, r in moved.iterrows()))
    over = int((both["shift in s"].abs() > 3).sum())
    moved_modes = [learn for learn in (True, False) if ranked.loc[ranked["learn"] == learn, "moved"].any()]
    ranking = "the contest's ranking stays" if not moved_modes else "the contest's ranking moves: " + "; ".join(
        f"with {'learning on' if learn else 'learning off'}, {standing(v1['contest'], learn)} → "
        f"{standing(ranks, learn)}" for learn in moved_modes)
    over = {0: "no shift", 1: "one shift"}.get(over, f"{count(over)} shifts")
    return (
        f"**Version 1 → 2** (one pymunk Space per world; `data/results_v1`): of {count(len(both))} co-primary "
        f"verdicts {verdicts} ({over} over the registered 3 s); {ranking}.")


def readme_contest(res: Results) -> str:
    """The README's contest sentence: the registered rule's outcome, learning on, and the last learner."""
    held = res.contest[(res.contest["family"] == "heldout") & (res.contest["test"] == "learning on")]
    best, last = held.sort_values("success").iloc[-1], held.sort_values("success").iloc[0]
    holds(best["learner"] == res.ranking["best"].iloc[0], "the registered rule's best has the highest success")
    return (f"Six tuned learners (held-out maps, learning on), by the registered rule: "
            f"{standing(res.ranking.assign(learn=True), True)} ({percent(best['success'])}); "
            f"{LEARNER_NAMES[last['learner']]} last ({percent(last['success'])}).")


FRAGMENTS = {"plain": readme_plain, "coprimary": readme_coprimary, "fragile": readme_fragile, "why": readme_why,
             "contest": readme_contest}
"""README.md's fragments, by name, in the order they stand."""
