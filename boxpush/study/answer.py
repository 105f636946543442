"""The answer generated from the results: the numbers README.md and docs/findings.md quote,
computed from the results cache by the studies' own functions and rendered as Markdown
fragments, so a number in the prose cannot differ from the number computed.

Sources (read from the cache by `numbers.load`, never computed; it refuses when a result is missing):

* the co-primary table of the verdict's version 2 (`judge.tables.coprimary` of the
  confirmatory study, `confirmatory.run`), with the success levels of its trainings;
* the mechanism study's registered outcomes (`mechanism.outcomes` of `why.run`) and
  single-agent Q's measured rate of non-greedy actions (`why.measured_noise`);
* the contest of the tuned learners (`contest.contest_table`, `contest.best_learner`);
* for docs/findings.md's other numbers (`boxpush.study.findings`): the Bonferroni column and
  the secondary analyses (`judge.secondary`), the mechanism's paper-scale points, answers and
  analyses, the SQKF verdict, the tuning budget, the contest under every test mode
  (`rerank.rankings`), Lenient Q's diagnosis (`lenient.lenient_falls`) and the confirmatory
  trainings' records (`numbers.trainings`: simulated steps, shipped bytes);
* for version 1's part of docs/findings.md (`boxpush.study.findings_v1`,
  `boxpush.study.findings_worlds`): the version-1 multiverse's test log, its worlds judged by
  both versions' rules (`multiverse.verdicts`, `judge.tables.judge_grid`), the sensitivity
  study's logs and the learners at their defaults (`experiments.run`, `beyond.after_training`).

The README's fragments are `boxpush.study.readme`'s; the pieces every sentence is made of, and
the comparative words computed or premises checked (`sentences.holds` stops the generator on a
premise the results no longer support), are `boxpush.study.sentences`'. Each outcome word is
the registered rule's own label (`verdict_v2.judge_claim`, `mechanism.judge_learning`,
version 1's `verdict.judge_world`); each number is written by
one of `numbers`' formatters (`percent`, `effect`, `interval`, `share`, `count`, ...), once,
from the unrounded value.

A fragment NAME lives in its file between ``<!--answer:NAME-->`` and
``<!--/answer:NAME-->`` (one word each: the README counts its words). ``python -m
boxpush.study.answer --write`` (run by ``make reproduce``) writes every fragment;
``--check`` (run by ``make check-outputs``) exits 1 naming the first fragment that
differs from the generated one.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pandas as pd

from . import findings, findings_v1, findings_worlds, readme
from .findings import LEARNER_NAMES
from .numbers import MissingResults, Results, count, effect, interval, load, percent, power, share
from .sentences import (
    C4_CONJECTURE,
    PAPER_C1,
    against_size,
    both_readings,
    changes,
    failed_rounds,
    holds,
    lifts,
    multiplicity_mark,
    three_times,
    tuned,
)

__all__ = ["FRAGMENTS", "MissingResults", "Results", "count", "differing", "effect", "interval", "load", "main",
           "percent", "power", "render", "share", "splice", "wrapped"]

# --------------------------------------------------------------------------- the fragments

def _c2_cell(r: pd.Series) -> str:
    level = f"trained success {percent(r['success_after'])} {interval(r['success_low'], r['success_high'], percent)}"
    moved = "distance" if r["metric"] == "distance" else "steps improve"
    return (f"**{r['verdict']}**: {level}, steps {share(r['steps_after'])} of the cap; {moved} "
            f"{effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])}")


def _findings_cell(res: Results, claim: str, reading: str, test: str) -> str:
    r = res.claim(claim, reading, test)
    if claim == "team flat":
        return _c2_cell(r) + multiplicity_mark(r)
    cell = f"**{r['verdict']}**{multiplicity_mark(r)}: {effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])}"
    if claim == "single improves":
        return cell + (f"; success {percent(res.success('single', False, test))} → "
                       f"{percent(res.success('single', True, test))}")
    if claim == "team improves":
        return cell + (f"; success {percent(res.success(reading, True, test))} → "
                       f"{percent(res.success(f'{reading} remedy', True, test))}")
    return cell + (" (Team Q ahead)" if r["ci_high"] < 0 else "")


MODE_HEADS = {"learning on": "learning on in test rounds", "learning off": "learning off (frozen tables)",
              "frozen-greedy": "frozen-greedy (frozen tables, greedy actions)"}
"""docs/findings.md's column head of each test mode (`judge.tables.TEST_MODES`)."""


def findings_coprimary(res: Results) -> str:
    """docs/findings.md's co-primary table, a column per test mode the results hold."""
    from .confirmatory import REMEDY_POWER

    modes = res.modes()
    rows = ["| claim | reading | " + " | ".join(MODE_HEADS[m] for m in modes) + " |", "|---|---|" + "---|" * len(modes)]
    heads = {"single improves": "C1 single-agent Q improves (Fig. 6: 5,000 → 1,000 steps, 0.8 of the cap; margin 0.4)",
             "team flat": "C2 Team Q does not improve, always fails (Fig. 7; level rule)",
             "single better": "C3 single-agent Q does better than Team Q after training (margin 0.2)",
             "team improves": "C4 the remedy \"more exploration\" (GLIE power halved) against the reading's own "
                              f"training (margin 0.1; {C4_CONJECTURE})"}
    for claim, head in heads.items():
        for i, reading in enumerate(("",) if claim == "single improves" else ("R1", "R2", "R3")):
            label = reading or "-"
            if claim == "team improves":
                label += f" (p = {power(REMEDY_POWER[reading])})"
            cells = [_findings_cell(res, claim, reading, mode) for mode in modes]
            rows.append(f"| {head if i == 0 else ''} | {label} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _all_shrink(res: Results) -> bool:
    """Whether every co-primary effect is nearer 0 with learning off than with learning on."""
    t = res.coprimary[res.coprimary["co_primary"] & (res.coprimary["metric"] != "success")]
    on = t[t["test"] == "learning on"].set_index(["label", "reading"])["estimate"]
    off = t[t["test"] == "learning off"].set_index(["label", "reading"])["estimate"]
    return bool((off.abs() < on.abs()).all())


def findings_answer(res: Results) -> str:
    """docs/findings.md's answer paragraph; each comparative word computed, each premise checked (`holds`)."""
    c1 = res.claim("single improves")
    r1, r3 = failed_rounds(res, "R1"), failed_rounds(res, "R3")
    c3_on, c3_off = res.claim("single better", "R2"), res.claim("single better", "R2", "learning off")
    c4_on, c4_off = res.claim("team improves", "R2"), res.claim("team improves", "R2", "learning off")
    holds(c1["ci_low"] > 0, "Single-agent Q learns")
    holds(lifts(res, "R1") and lifts(res, "R3"), "the paper's conjectured remedy ... lifts Team Q")
    holds(c3_on["ci_high"] < 0, "[under R2] Team Q learns and ends ahead of single-agent Q")
    holds(res.success("single", test="learning off") < res.success("single") / 2,
          "much of what single-agent Q shows in a test round is learning within it")
    margin = against_size(c1, c1["margin"], f"the project's registered margin of {c1['margin']:g}")
    lead = changes(c3_on["estimate"], c3_off["estimate"], ("grows", "narrows"))
    never = r1[0] + r3[0] == 0
    reached = (f"never reaches the goal ({count(r1[0])} of {count(r1[1])} and {count(r3[0])} of {count(r3[1])} "
               "test rounds, learning on and off)" if never else
               f"reaches the goal in {count(r1[0])} of {count(r1[1])} and {count(r3[0])} of {count(r3[1])} test "
               "rounds, learning on and off")
    text = (
        f"**The answer.** Single-agent Q learns: with learning on, {percent(res.success('single', False))} → "
        f"{percent(res.success('single'))} of held-out rounds reach the goal, a gain of {effect(c1['estimate'])} "
        f"of the step cap {interval(c1['ci_low'], c1['ci_high'])} (C1 *{c1['verdict']}*). The paper's Figs. 6-7 "
        f"claim 5,000 → 1,000 steps, 0.8 of the cap: the interval is {against_size(c1, PAPER_C1, 'it')}, and "
        f"{margin}. "
        "Whether Team Q fails, the paper's central contrast, is decided by how fast its "
        "ε decays. R1 (ε = c/n(s) per robot, the textbook schedule) is not GLIE over the 216 joint actions "
        "(decision 4: a joint deviation is tried with probability of order ε³, whose sum converges); R3 (one "
        "ε = c/n(s) draw per step for the team, ε-greedy over joint actions, the literal reading) is GLIE; both "
        f"decay as 1/n(s), and under both trained Team Q {reached}: C2 {both_readings(res, 'team flat')}, C3 "
        f"{both_readings(res, 'single better')}, and the paper's conjectured remedy, more exploration, lifts Team Q to "
        f"{percent(res.success('R1 remedy'))} and {percent(res.success('R3 remedy'))} (C4 "
        f"{both_readings(res, 'team improves')}). Under R2 (ε = c/n(s)^(1/3) per robot, "
        f"which decays far more slowly), Team Q learns ({percent(res.success('R2'))}) and ends ahead of "
        f"single-agent Q (C3 *{c3_on['verdict']}*, {effect(c3_on['estimate'])}). With frozen tables in the test "
        f"rounds {'every effect shrinks' if _all_shrink(res) else 'the effects do not all shrink'}: trained "
        f"single-agent Q succeeds in {percent(res.success('single', test='learning off'))} and Team Q under R2 in "
        f"{percent(res.success('R2', test='learning off'))}, so much of what single-agent Q shows in a test round is "
        f"learning within it; Team Q's lead under R2 {lead} ({effect(c3_on['estimate'])} → "
        f"{effect(c3_off['estimate'])} {interval(c3_off['ci_low'], c3_off['ci_high'])}), "
        f"and R2's remedy goes from *{c4_on['verdict']}* ({effect(c4_on['estimate'])}) to *{c4_off['verdict']}* "
        f"({effect(c4_off['estimate'])} {interval(c4_off['ci_low'], c4_off['ci_high'])}).")
    if "frozen-greedy" in res.modes():
        g1 = res.claim("single improves", test="frozen-greedy")
        g3, g4 = res.claim("single better", "R2", "frozen-greedy"), res.claim("team improves", "R2", "frozen-greedy")
        text += (" With learning switched off entirely (frozen tables, greedy actions, the protocol registered in "
                 "the second referee round) trained single-agent Q succeeds in "
                 f"{percent(res.success('single', test='frozen-greedy'))} and Team Q under R2 in "
                 f"{percent(res.success('R2', test='frozen-greedy'))}: C1 *{g1['verdict']}* "
                 f"({effect(g1['estimate'])} {interval(g1['ci_low'], g1['ci_high'])}), C3 under R2 "
                 f"*{g3['verdict']}* ({effect(g3['estimate'])}), C4 under R2 *{g4['verdict']}* "
                 f"({effect(g4['estimate'])}).")
    three = three_times(res)
    if three is not None:
        off = three_times(res, "learning off")
        text += (f" The paper's other remedy, 3× the training rounds (R2 only, not co-primary, judged by C4's rule "
                 f"against R2's own training): *{three['verdict']}* with learning on ({effect(three['estimate'])} "
                 f"{interval(three['ci_low'], three['ci_high'])}, success {percent(res.success('R2 3x'))}) and "
                 f"*{off['verdict']}* with learning off ({effect(off['estimate'])} "
                 f"{interval(off['ci_low'], off['ci_high'])}).")
    return text


def findings_mechanism(res: Results) -> str:
    """docs/findings.md's table of the mechanism study's registered outcomes, one row per training."""
    rows = ["| training | zero tables | trained success [95%] | gain over zero tables [95%] | judged |",
            "|---|---|---|---|---|"]
    for _, r in res.why.iterrows():
        rows.append(f"| {r['training']} | {percent(r['success before'])} | {percent(r['success after'])} "
                    f"{interval(r['after low'], r['after high'], percent)} | {effect(r['gain'])} "
                    f"{interval(r['gain low'], r['gain high'])} | {r['judged']} |")
    return "\n".join(rows)


def findings_contest(res: Results) -> str:
    """docs/findings.md's contest table on the held-out family (success under every test mode the
    contest holds) and the registered rule's ranking."""
    modes = [m for m in ("learning off", "frozen-greedy") if (res.contest["test"] == m).any()]
    heads = " | ".join(f"success, {m}" for m in modes)
    rows = [f"| learner | success, learning on | steps, learning on | {heads} | MB per team |",
            "|---|---|---|" + "---|" * len(modes) + "---|"]
    for learner in LEARNER_NAMES:
        on = tuned(res, learner)
        cells = [tuned(res, learner, m) for m in modes]
        rows.append(f"| {LEARNER_NAMES[learner]} | {percent(on['success'])} "
                    f"{interval(on['success_low'], on['success_high'], percent)} | {count(on['steps'])} | "
                    + " | ".join(f"{percent(c['success'])} {interval(c['success_low'], c['success_high'], percent)}"
                                 for c in cells) + f" | {on['MB per team']:.2f} |")
    best = LEARNER_NAMES[res.ranking["best"].iloc[0]]
    against = "; ".join(f"against {LEARNER_NAMES[r['against']]} {effect(r['estimate'])} "
                        f"{interval(r['ci_low'], r['ci_high'])} ({'ahead' if r['ahead'] else 'tied'})"
                        for _, r in res.ranking.iterrows())
    return "\n".join(rows) + (f"\n\nBy the rule registered with the contest's code (`contest.best_learner`), "
                              f"tuned {best} is the best learner; its success gain (learning on): {against}.")


FRAGMENTS = {
    "README.md": readme.FRAGMENTS,
    "docs/findings.md": {"coprimary": findings_coprimary, "answer": findings_answer,
                         "mechanism": findings_mechanism, "contest": findings_contest, **findings.FRAGMENTS,
                         **findings_v1.FRAGMENTS, **findings_worlds.FRAGMENTS},
}
"""Per file (relative to the checkout), the fragments it holds and the function that renders each."""


# --------------------------------------------------------------------------- writing and checking

def marked(name: str) -> re.Pattern:
    """The span of fragment `name` in a file: its opening and closing markers and what lies between."""
    return re.compile(rf"(<!--answer:{re.escape(name)}-->\n)(.*?)(\n<!--/answer:{re.escape(name)}-->)", re.S)


WIDTH = 92
"""The column at which a generated paragraph wraps (tables stay one row a line)."""


def wrapped(markdown: str) -> str:
    """`markdown` with each paragraph wrapped at `WIDTH` (a table, a block starting with a bar, is kept;
    a list, a block of items one a line, each starting with a dash and a space, has each item
    wrapped with its lines indented)."""
    import textwrap

    def fill(text: str, indent: str = "") -> str:
        return textwrap.fill(text, WIDTH, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False)

    def block(b: str) -> str:
        if b.startswith("|"):
            return b
        if b.startswith("- "):  # a list, one item a line: each item wrapped, its lines indented under it
            return "\n".join(fill(item, "  ") for item in b.split("\n"))
        return fill(b)

    return "\n\n".join(block(b) for b in markdown.split("\n\n"))


def render(res: Results) -> dict[str, dict[str, str]]:
    """Every fragment's Markdown, per file (`FRAGMENTS`), paragraphs wrapped (`wrapped`)."""
    return {path: {name: wrapped(fn(res)) for name, fn in names.items()} for path, names in FRAGMENTS.items()}


def splice(text: str, fragments: dict[str, str], path: str) -> str:
    """`text` with each fragment's span replaced by its generated Markdown; ValueError naming a
    fragment whose markers are missing."""
    for name, body in fragments.items():
        if len(marked(name).findall(text)) != 1:
            raise ValueError(f"{path} has no single <!--answer:{name}--> ... <!--/answer:{name}--> span")
        text = marked(name).sub(lambda m, body=body: m[1] + body + m[3], text)
    return text


def differing(root: Path, generated: dict[str, dict[str, str]]) -> list[str]:
    """The fragments (``path:name``) whose text in the files under `root` is not the generated one."""
    out = []
    for path, fragments in generated.items():
        text = (root / path).read_text(encoding="utf-8")
        for name, body in fragments.items():
            found = marked(name).findall(text)
            if len(found) != 1 or found[0][1] != body:
                out.append(f"{path}:{name}")
    return out


def main(argv=None) -> int:
    """``python -m boxpush.study.answer --write | --check [--root DIR] [--cache DIR]``: write the
    answer's fragments into README.md and docs/findings.md from the results cache, or check
    that they are what the cache gives (exit 1 naming the first that differs). Computes
    nothing: a missing result is one line and exit status 2."""
    from ..arguments import OneLineParser

    p = OneLineParser(prog="python -m boxpush.study.answer", description=main.__doc__.splitlines()[0])
    mode = p.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="write every fragment into its file")
    mode.add_argument("--check", action="store_true", help="exit 1 if a fragment differs from the generated one")
    p.add_argument("--root", type=Path, default=Path("."), help="the checkout holding the files (default .)")
    p.add_argument("--cache", default=None, help="the results cache (default data/cache)")
    a = p.parse_args(argv)
    try:
        generated = render(load("paper", a.cache))
        if a.write:
            for path, fragments in generated.items():
                file = a.root / path
                file.write_text(splice(file.read_text(encoding="utf-8"), fragments, path), encoding="utf-8")
            return 0
        bad = differing(a.root, generated)
    except (MissingResults, ValueError, OSError) as e:
        print(f"{p.prog}: error: {e}", file=sys.stderr)
        return 2
    if bad:
        print(f"{p.prog}: {bad[0]} differs from what the results cache gives ({len(bad)} fragment(s) in all); "
              "`python -m boxpush.study.answer --write` writes them", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
