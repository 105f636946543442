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

Each outcome word is the registered rule's own label (`verdict_v2.judge_claim`,
`mechanism.judge_learning`, version 1's `verdict.judge_world`); each number is written by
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

from . import findings, findings_v1, findings_worlds
from .findings import LEARNER_NAMES
from .numbers import MissingResults, Results, count, effect, interval, load, percent, power, share

__all__ = ["FRAGMENTS", "MissingResults", "Results", "count", "differing", "effect", "interval", "load", "main",
           "percent", "power", "render", "share", "splice", "wrapped"]

# --------------------------------------------------------------------------- the fragments

C4_CONJECTURE = "a conjecture of the paper, not a result it shows: Sec. V's \"two possible ways to improve\""
"""What C4 is, said beside its verdict."""


def _marked(r: pd.Series) -> str:
    """" (changes under multiplicity)" where the row's Bonferroni verdict differs, else ""."""
    return f" ({r['multiplicity']})" if r.get("multiplicity") else ""


def _said(r: pd.Series) -> str:
    """A co-primary row as its registered label and its effect with the interval."""
    return f"{r['verdict']}, {effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])}{_marked(r)}"


def _failed_rounds(res: Results, reading: str) -> tuple[int, int]:
    """(successes, test rounds) of `reading`'s trained Team Q, learning on and off together."""
    from ..judge.tables import in_mode

    t = pd.concat([in_mode(res.test, mode) for mode in ("learning on", "learning off")])
    t = t[(t["decision"] == reading) & t["after"]]
    return int(t["success"].sum()), len(t)


def readme_plain(res: Results) -> str:
    """The README's answer in plain words."""
    c1, c1_off = res.claim("single improves"), res.claim("single improves", test="learning off")
    r1, r3 = _failed_rounds(res, "R1"), _failed_rounds(res, "R3")
    c3, c3_off = res.claim("single better", "R2"), res.claim("single better", "R2", "learning off")
    return (
        f"**In plain words.** Single-agent Q learns: on 40 held-out maps "
        f"{percent(res.success('single', after=False))} → {percent(res.success('single'))} of test rounds reach "
        f"the goal (C1 *{c1['verdict']}*: {effect(c1['estimate'])} {interval(c1['ci_low'], c1['ci_high'])} of "
        "the step cap, short of the paper's 0.8, straddling the margin 0.4). Whether Team Q fails depends on how "
        "fast its ε decays. With ε = c/n(s) per robot (R1, not GLIE over joint actions) or per team (R3, GLIE) it "
        f"succeeds in {count(r1[0] + r3[0])} of {count(r1[1] + r3[1])} test rounds (C3 "
        f"{_both(res, 'single better')}); more exploration, the paper's conjectured remedy, lifts it to "
        f"{percent(res.success('R1 remedy'))} and {percent(res.success('R3 remedy'))}. With c/n(s)^(1/3) per "
        f"robot (R2) it learns ({percent(res.success('R2'))}) and leads (C3 *{c3['verdict']}*). Frozen tables "
        f"shrink single-agent Q's gain ({effect(c1_off['estimate'])}, *{c1_off['verdict']}*) and widen Team Q's "
        f"lead under R2 ({effect(c3['estimate'])} → {effect(c3_off['estimate'])}).")


def readme_coprimary(res: Results) -> str:
    """The README's table of registered labels, learning on in the test rounds."""
    rows = ["| claim | R1 | R2 | R3 |", "|---|---|---|---|",
            f"| C1 single-agent Q improves | {_said(res.claim('single improves'))} (all readings) | | |",
            "| C2 Team Q never learns (Fig. 7) | " + " | ".join(
                f"{f['verdict']}, {percent(f['success_after'])} success"
                for f in (res.claim("team flat", r) for r in ("R1", "R2", "R3"))) + " |",
            "| C3 single-agent Q does better | "
            + " | ".join(_said(res.claim("single better", r)) for r in ("R1", "R2", "R3")) + " |",
            "| C4 more exploration helps Team Q (the paper's conjecture; its 3× training dropped for compute) | "
            + " | ".join(_said(res.claim("team improves", r)) for r in ("R1", "R2", "R3")) + " |"]
    return "\n".join(rows)


def readme_why(res: Results) -> str:
    """The README's why: the mechanism study's registered outcomes for the at-rest reward and peer noise."""
    from .why import AT_REST_SHIFT

    shifted, noisy = res.mechanism("n=3 p=1 R'"), res.mechanism("n=3 p=1 + peer noise")
    return (
        "**Why (notebook 10).** Greedy by a state's 100th visit (ε ≤ 0.01), Team Q under c/n(s) keeps the box "
        f"at rest, which pays {effect(-AT_REST_SHIFT)} a step, above an untried action's 0. Under "
        f"R′ = R − {share(-AT_REST_SHIFT)}: {percent(shifted['success before'])} (zero tables) → "
        f"{percent(shifted['success after'])}, {effect(shifted['gain'])} "
        f"{interval(shifted['gain low'], shifted['gain high'])}, *{shifted['judged']}* (R′ also makes zero "
        f"tables optimistic). With single-agent Q's {percent(res.noise)} random actions per robot: "
        f"{percent(noisy['success before'])} → {percent(noisy['success after'])}, {effect(noisy['gain'])} "
        f"{interval(noisy['gain low'], noisy['gain high'])}, *{noisy['judged']}* (below the rule's 0.1).")


def _tuned(res: Results, learner: str, test: str = "learning on") -> pd.Series:
    t = res.contest
    return t[(t["family"] == "heldout") & (t["learner"] == learner) & (t["test"] == test)].iloc[0]


def readme_contest(res: Results) -> str:
    """The README's contest sentence."""
    best = res.ranking["best"].iloc[0]
    ahead = "ahead of all" if res.ranking["ahead"].all() else "tied with some"
    held = res.contest[(res.contest["family"] == "heldout") & (res.contest["test"] == "learning on")]
    last = held.sort_values("success").iloc[0]
    return (f"Six tuned learners (held-out maps, learning on): {LEARNER_NAMES[best]} best by the registered "
            f"rule ({percent(_tuned(res, best)['success'])}), {ahead}; {LEARNER_NAMES[last['learner']]} last "
            f"({percent(last['success'])}).")


def _c2_cell(r: pd.Series) -> str:
    level = f"trained success {percent(r['success_after'])} {interval(r['success_low'], r['success_high'], percent)}"
    moved = "distance" if r["metric"] == "distance" else "steps improve"
    return (f"**{r['verdict']}**: {level}, steps {share(r['steps_after'])} of the cap; {moved} "
            f"{effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])}")


def _findings_cell(res: Results, claim: str, reading: str, test: str) -> str:
    r = res.claim(claim, reading, test)
    if claim == "team flat":
        return _c2_cell(r) + _marked(r)
    cell = f"**{r['verdict']}**{_marked(r)}: {effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])}"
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


def _both(res: Results, claim: str) -> str:
    """The labels of `claim` under R1 and R3 (learning on): one when they agree."""
    r1, r3 = (res.claim(claim, r)["verdict"] for r in ("R1", "R3"))
    return f"*{r1}* under both" if r1 == r3 else f"*{r1}* under R1 and *{r3}* under R3"


def findings_answer(res: Results) -> str:
    """docs/findings.md's answer paragraph."""
    c1 = res.claim("single improves")
    r1, r3 = _failed_rounds(res, "R1"), _failed_rounds(res, "R3")
    c3_on, c3_off = res.claim("single better", "R2"), res.claim("single better", "R2", "learning off")
    c4_on, c4_off = res.claim("team improves", "R2"), res.claim("team improves", "R2", "learning off")
    return (
        f"**The answer.** Single-agent Q learns: with learning on, {percent(res.success('single', False))} → "
        f"{percent(res.success('single'))} of held-out rounds reach the goal, a gain of {effect(c1['estimate'])} "
        f"of the step cap {interval(c1['ci_low'], c1['ci_high'])} (C1 *{c1['verdict']}*). The paper's Figs. 6-7 "
        "claim 5,000 → 1,000 steps, 0.8 of the cap, which the interval excludes; it straddles only the project's "
        "registered margin of 0.4. Whether Team Q fails, the paper's central contrast, is decided by how fast its "
        "ε decays. R1 (ε = c/n(s) per robot, the textbook schedule) is not GLIE over the 216 joint actions "
        "(decision 4: a joint deviation is tried with probability of order ε³, whose sum converges); R3 (one "
        "ε = c/n(s) draw per step for the team, ε-greedy over joint actions, the literal reading) is GLIE; both "
        f"decay as 1/n(s), and under both trained Team Q never reaches the goal ({count(r1[0])} of {count(r1[1])} "
        f"and {count(r3[0])} of {count(r3[1])} test rounds, learning on and off): C2 {_both(res, 'team flat')}, C3 "
        f"{_both(res, 'single better')}, and the paper's conjectured remedy, more exploration, lifts Team Q to "
        f"{percent(res.success('R1 remedy'))} and {percent(res.success('R3 remedy'))} (C4 "
        f"{_both(res, 'team improves')}). Under R2 (ε = c/n(s)^(1/3) per robot, "
        f"which decays far more slowly), Team Q learns ({percent(res.success('R2'))}) and ends ahead of "
        f"single-agent Q (C3 *{c3_on['verdict']}*, {effect(c3_on['estimate'])}). With frozen tables in the test "
        f"rounds the effects do not all shrink: trained single-agent Q succeeds in "
        f"{percent(res.success('single', test='learning off'))} and Team Q under R2 in "
        f"{percent(res.success('R2', test='learning off'))}, so much of what single-agent Q shows in a test round is "
        f"learning within it; but Team Q's lead under R2 grows ({effect(c3_on['estimate'])} → "
        f"{effect(c3_off['estimate'])} {interval(c3_off['ci_low'], c3_off['ci_high'])}), and R2's remedy goes from "
        f"*{c4_on['verdict']}* ({effect(c4_on['estimate'])}) to *{c4_off['verdict']}* "
        f"({effect(c4_off['estimate'])} {interval(c4_off['ci_low'], c4_off['ci_high'])}).")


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
    """docs/findings.md's contest table on the held-out family and the registered rule's ranking."""
    rows = ["| learner | success, learning on | steps, learning on | success, learning off | MB per team |",
            "|---|---|---|---|---|"]
    for learner in LEARNER_NAMES:
        on, off = _tuned(res, learner), _tuned(res, learner, "learning off")
        rows.append(f"| {LEARNER_NAMES[learner]} | {percent(on['success'])} "
                    f"{interval(on['success_low'], on['success_high'], percent)} | {count(on['steps'])} | "
                    f"{percent(off['success'])} {interval(off['success_low'], off['success_high'], percent)} | "
                    f"{on['MB per team']:.2f} |")
    best = LEARNER_NAMES[res.ranking["best"].iloc[0]]
    against = "; ".join(f"against {LEARNER_NAMES[r['against']]} {effect(r['estimate'])} "
                        f"{interval(r['ci_low'], r['ci_high'])} ({'ahead' if r['ahead'] else 'tied'})"
                        for _, r in res.ranking.iterrows())
    return "\n".join(rows) + (f"\n\nBy the rule registered with the contest's code (`contest.best_learner`), "
                              f"tuned {best} is the best learner; its success gain (learning on): {against}.")


FRAGMENTS = {
    "README.md": {"plain": readme_plain, "coprimary": readme_coprimary, "why": readme_why,
                  "contest": readme_contest},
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
