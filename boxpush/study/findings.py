"""docs/findings.md's generated fragments beyond the co-primary table and the answer
(`boxpush.study.answer` holds those and writes and checks them all): the Bonferroni column
and the secondary analyses, the mechanism's paper-scale points and answers, the SQKF
verdict, the tuning budget and the contest under every test mode. Each number is written by
one of `numbers`' formatters, from the results `numbers.load` reads from the cache."""

from __future__ import annotations

import pandas as pd

from .numbers import Results, count, effect, interval, percent, share
from .sentences import holds

LEARNER_NAMES = {"single": "single-agent Q", "team": "Team Q", "distributed": "Distributed Q",
                 "hysteretic": "Hysteretic Q", "lenient": "Lenient Q", "sqkf": "SQKF"}
"""How the prose names each learner of the contest (`contest.LEARNERS`)."""

def fine_percent(x: float) -> str:
    """A small share as a percentage with two decimals: 0.0001 -> '0.01%'."""
    return f"{float(100 * x):.2f}%"


def _named(r: pd.Series) -> str:
    """A co-primary row's name: 'C4 under R2 with learning off'."""
    under = f" under {r['reading']}" if r["reading"] else ""
    return f"{r['label']}{under} with {r['test']}"


def findings_multiplicity(res: Results) -> str:
    """The Bonferroni column's verdicts that differ from the per-comparison ones."""
    from ..judge.secondary import BONFERRONI, CHANGES

    t = res.coprimary[res.coprimary["co_primary"]]
    moved = t[t["multiplicity"] == CHANGES]
    said = "; ".join(f"{_named(r)} (*{r['verdict']}* → *{r['adjusted_verdict']}*, {r['metric']} "
                     f"{interval(r['adjusted_low'], r['adjusted_high'])})" for _, r in moved.iterrows())
    return (f"**Multiplicity** (registered in docs/decisions.md, \"The second referee round\"). With "
            f"Bonferroni-adjusted intervals (two-sided level {100 * BONFERRONI:.3f}%, 1 − 0.05/30), "
            f"{count(len(moved))} of the {count(len(t))} co-primary verdicts above change: "
            f"{said or 'none'}; each is marked *{CHANGES}* in the table. The per-comparison verdict stays "
            "the headline.")


def findings_secondary(res: Results) -> str:
    """The pre-stated secondary analyses: each comparison on success and on steps cut at 3,000."""
    from ..judge.secondary import SECONDARY_CAP

    t = res.secondary[res.secondary["claim"] != "team flat"]
    cap = f"steps, {SECONDARY_CAP:,}-step cap"
    modes = list(dict.fromkeys(t["test"]))
    rows = ["| claim | reading | " + " | ".join(f"{what}, {m}" for m in modes for what in ("success", "3,000-step cap"))
            + " |", "|---|---|" + "---|" * (2 * len(modes))]
    for (label, reading), g in t.groupby(["label", "reading"], sort=False):
        cells = []
        for m in modes:
            for analysis in ("success", cap):
                r = g[(g["test"] == m) & (g["analysis"] == analysis)].iloc[0]
                cells.append(f"{r['verdict']}, {effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])}")
        rows.append(f"| {label} | {reading or '-'} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def findings_points(res: Results) -> str:
    """The mechanism's paper-scale points beside the reduced scale's trainings of the same n and p."""
    reduced = res.why.set_index("training")
    names = {"n=3 p=1": "n = 3, p = 1", "n=3 p=1/3": "p = 1/3", "n=2 p=1/2": "n = 2, p = 1/2",
             "n=4 p=1/4": "n = 4, p = 1/4", "n=4 p=1/2": "n = 4, p = 1/2", "n=4 p=2/3": "n = 4, p = 2/3",
             "single n=2": "single-agent Q with n = 2"}
    bits = [f"{names.get(r['training'], r['training'])} {percent(r['success after'])} (reduced "
            f"{percent(reduced.loc[r['training'], 'success after'])})" for _, r in res.points.iterrows()]
    return ("Paper-scale points (10 seeds × 10,000 rounds, 5 rounds per map; the first round's n = 2 and 4 points "
            "chosen after the sweep's first results, the second referee round's n = 4 at p = 1/2 and 2/3 and "
            "single-agent Q at n = 2 registered before theirs, docs/decisions.md) beside the reduced scale, trained "
            "success: "
            + "; ".join(bits) + ".")


def _prediction_1(res: Results) -> tuple[str, str]:
    """Prediction 1's word over the team sizes (refuted if any size refutes it, supported if every
    size supports it, else inconclusive) and the largest p that learns per n."""
    from ..judge.mechanism import judge_boundary

    b = judge_boundary(res.why)
    words = set(b["prediction 1"])
    word = "refuted" if "refuted" in words else "supported" if words == {"supported"} else "inconclusive"
    return word, ", ".join(f"n = {r['n']}: {r['largest p that learns']}" for _, r in b.iterrows())


def findings_answers(res: Results) -> str:
    """The mechanism's answers, numbered as its predictions, each prediction's word computed by its
    registered rule (`judge.mechanism`)."""
    from ..judge.mechanism import LEARNS_GAIN, judge_prediction, judge_shared_stream, judge_team_size

    cov = res.derived["coverage"].groupby("training", sort=False).mean(numeric_only=True)
    still = res.derived["stillness"]
    p1 = still[still["training"] == "n=3 p=1"]
    a, b = cov.loc["n=3 p=1"], cov.loc["n=3 p=1/3"]
    greedy, shifted, noisy = "... at states with an untried pair", res.mechanism("n=3 p=1 R'"), res.mechanism(
        "n=3 p=1 + peer noise")
    shared, single = res.mechanism("single shared stream"), res.mechanism("single")
    held = res.pattern.set_index(["reading", "learning in tests"])
    on = held.loc[("R1", "on")]
    word1, largest = _prediction_1(res)
    size = judge_team_size(res.points)
    two = res.mechanism("single n=2")
    word3, word4b = judge_prediction(shifted["judged"]), judge_prediction(noisy["judged"])
    word4a = judge_shared_stream(shared["success after"], single["success after"])
    reading3 = (", the local maximum is the at-rest reward beating untried actions' 0" if word3 == "supported"
                else "")
    noise = ("no longer fails, but" if noisy["judged"] != "fails" else "still fails:")
    below = (f"its gain over zero tables, which the noise alone lifts, stays below {share(LEARNS_GAIN)[:3]}"
             if noisy["gain"] < LEARNS_GAIN else "its gain over zero tables")
    hurt = "does not hurt it" if shared["success after"] >= single["success after"] else "hurts it"
    return (
        f"**Answers.** (1) Prediction 1 (p* = 1/n) is *{word1}* (the largest p that learns: {largest}); that the "
        f"boundary rises with team size is *{size['rises with team size']}* by the paper-scale points' registered "
        f"reading (n = 2 *{size['n = 2']}*), and team size also changes the task (two robots move the box less; "
        f"single-agent Q with two robots: {percent(two['success after'])}, *{two['judged']}*, at the reduced "
        f"scale). (2) Under p = 1 the team tried "
        f"{percent(1 - a['pairs never tried'])} of its (visited state, joint action) pairs and took "
        f"{percent(a[greedy])} of its training steps with ε < 0.01 at states with an untried pair; under p = 1/3, "
        f"{percent(1 - b['pairs never tried'])} and {percent(b[greedy])}. Every joint action of a state was tried "
        f"in {fine_percent(a['all tried >= 1'])} and {fine_percent(b['all tried >= 1'])} of visited states: "
        "prediction 2 holds by its letter, but the schedules differ in how much of the space they try and how "
        "greedily, not in complete states. (3) The trained p = 1 team leaves the box at rest on "
        f"{percent(p1['at rest'].sum() / p1['steps'].sum())} of the traced steps "
        f"({percent(p1['at rest touching'].sum() / p1['steps'].sum())} touching an obstacle); with R' it "
        f"*{shifted['judged']}* ({percent(shifted['success before'])} → {percent(shifted['success after'])}): "
        f"prediction 3 *{word3}*{reading3} (R' also makes the zero start optimistic). (4) With single-agent Q's "
        f"measured rate of non-greedy actions ({percent(res.noise)}) as noise per robot Team Q under p = 1 {noise} "
        f"by the registered rule it is *{noisy['judged']}* ({below}): prediction 4b is *{word4b}*. Correlating "
        f"single-agent Q's draws {hurt} ({percent(shared['success after'])} against "
        f"{percent(single['success after'])}: prediction 4a *{word4a}*), but the shared stream also makes the "
        "robots push the same way: its zero tables succeed in "
        f"{percent(shared['success before'])} against independent single-agent Q's "
        f"{percent(single['success before'])}, so it does not isolate the independence of the "
        "noise. (5) On the held-out family the paper's whole Fig. 6-7 pattern shows on "
        f"{percent(on['share with the pattern'])} {interval(on['low'], on['high'], percent)} of (seed, map) cells "
        f"under R1 (R3: {percent(held.loc[('R3', 'on'), 'share with the pattern'])}) with learning on, "
        f"{percent(held.loc[('R2', 'on'), 'share with the pattern'])} under R2, and "
        f"{percent(held.xs('off', level=1)['share with the pattern'].max())} at most with learning off; its "
        "definition was committed after the held-out rows it reads were in the repository (docs/decisions.md).")


def findings_sqkf(res: Results) -> str:
    """The SQKF verdict at its defaults (the primary), learning on and off, and at its tuned setting."""
    t = res.sqkf[(res.sqkf["metric"] == "steps")]
    level = res.levels[(res.levels["decision"] == "sqkf") & res.levels["after"]].set_index("test")["success"]
    names = {"single": "single-agent Q", "R1": "Team Q R1 (ε = c/n(s))", "R2": "Team Q R2 (c/n(s)^(1/3))"}
    rows = ["| SQKF better than | learning on | learning off |", "|---|---|---|"]
    for other, name in names.items():
        cells = [t[(t["setting"] == "defaults") & (t["against"] == other) & (t["test"] == mode)].iloc[0]
                 for mode in ("learning on", "learning off")]
        rows.append(f"| {name} | " + " | ".join(f"{r['verdict']}, {effect(r['estimate'])} "
                                                f"{interval(r['ci_low'], r['ci_high'])}" for r in cells) + " |")
    tuned = res.sqkf[(res.sqkf["setting"] == "tuned") & (res.sqkf["test"] == "learning on")].set_index(
        ["against", "metric"])
    said = "; ".join(
        f"better than tuned {LEARNER_NAMES[o]} *{tuned.loc[(f'tuned {o}', 'steps'), 'verdict']}* (steps "
        f"{effect(tuned.loc[(f'tuned {o}', 'steps'), 'estimate'])} "
        f"{interval(tuned.loc[(f'tuned {o}', 'steps'), 'ci_low'], tuned.loc[(f'tuned {o}', 'steps'), 'ci_high'])}"
        f" of the cap; success {effect(tuned.loc[(f'tuned {o}', 'success'), 'estimate'])} "
        f"{interval(tuned.loc[(f'tuned {o}', 'success'), 'ci_low'], tuned.loc[(f'tuned {o}', 'success'), 'ci_high'])})"
        for o in ("single", "team"))
    return (f"SQKF at its defaults: {percent(level['learning on'])} success with learning on in the test rounds "
            f"({percent(level['learning off'])} with learning off).\n\n" + "\n".join(rows)
            + f"\n\n**Secondary** (tuned against tuned, the same rule, learning on): SQKF {said}.")


def findings_tuning(res: Results) -> str:
    """The tuning budget's validation success per learner, defaults -> tuned, best tuned first."""
    from .contest import TUNED

    last = res.tuning.groupby("learner", sort=False).agg(defaults=("success", "first"), tuned=("best so far", "last"))
    rows = ["| learner | defaults → tuned |", "|---|---|"]
    for learner, r in last.sort_values("tuned", ascending=False, kind="stable").iterrows():
        note = (" (its best trial observes no earlier robot: Kalman only)"
                if learner == "sqkf" and TUNED["sqkf"].get("sqkf_observe") == "none" else "")
        rows.append(f"| {LEARNER_NAMES[learner]} | {percent(r['defaults'])} → {percent(r['tuned'])}{note} |")
    return "\n".join(rows)


def findings_modes(res: Results) -> str:
    """The registered ranking rule under every test mode the contest holds, and the disclosure."""
    from .rerank import DISCLOSURE

    bits = []
    for mode, g in res.rankings.groupby("test", sort=False):
        best = LEARNER_NAMES[g["best"].iloc[0]]
        tied = [f"{LEARNER_NAMES[r['against']]} ({effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])})"
                for _, r in g.iterrows() if not r["ahead"]]
        bits.append(f"with {mode}, tuned {best} is best, " + (f"tied with {', '.join(tied)}" if tied
                                                             else "ahead of every other learner"))
    off = res.contest[res.contest["test"] == "learning off"]
    leaders = off.loc[off.groupby("family", sort=False)["success"].idxmax()]
    per_family = ", ".join(f"{r['family']} " + (f"{LEARNER_NAMES[r['learner']]} ({percent(r['success'])})"
                                                 if r["success"] > 0 else "none (every learner 0.0%)")
                           for _, r in leaders.iterrows() if r["family"] != "heldout")
    return ("**The ranking under every test mode** (the same rule, registered for the second referee round): "
            + "; ".join(bits) + f". With learning off, the highest success per exploratory family: {per_family}. "
            + DISCLOSURE)


def findings_twenty(res: Results) -> str:
    """The registered ranking rule over 20 seeds for the contest's four best learners (seeds 0-9
    the contest's, 10-19 added in the second referee round), under each test mode; empty
    under results version 1, which has no such runs."""
    from .rerank import MORE_SEEDS, TOP_FOUR

    if res.twenty.empty:
        return "The four best learners at 20 seeds: not computed under this results version."
    bits = []
    for mode, g in res.twenty.groupby("test", sort=False):
        best = LEARNER_NAMES[g["best"].iloc[0]]
        against = ", ".join(f"{'ahead of' if r['ahead'] else 'tied with'} {LEARNER_NAMES[r['against']]} "
                            f"({effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])})" for _, r in g.iterrows())
        bits.append(f"with {mode}, tuned {best} is best: {against}")
    seeds = MORE_SEEDS["paper"]
    return (f"**The four best at 20 seeds** ({', '.join(LEARNER_NAMES[a] for a in TOP_FOUR)}, the learning-on "
            f"contest's four highest, trained again with seeds {seeds[0]}-{seeds[-1]} at their tuned settings and "
            "tested alike; the same rule over all 20 seeds × 40 maps): " + "; ".join(bits) + ".")


def _team_tuned(res: Results, held: pd.DataFrame) -> str:
    """Tuned Team Q beside the confirmatory study's Team Q under R2 and its remedy: the same
    training where its tuning kept the defaults, else where its tuned GLIE power lies."""
    from .contest import TUNED

    team = TUNED["team"]
    beside = (f"the confirmatory study's Team Q under R2 ({percent(res.success('R2'))}) and its remedy p = 1/6 "
              f"({percent(res.success('R2 remedy'))})")
    if not team:
        return (f"Tuned Team Q ({percent(held.loc['team', 'success'])}) is the confirmatory study's Team Q under "
                "R2, trained once: no tuning trial beat its defaults (per-robot GLIE power 1/3), so its contest "
                f"training is R2's; beside it, R2's remedy p = 1/6 reaches {percent(res.success('R2 remedy'))}.")
    p = team["glie_exponent"]
    where = "between the two" if 1 / 6 < p < 1 / 3 else "outside the two"
    return (f"Tuned Team Q ({percent(held.loc['team', 'success'])}) stands beside {beside}; its tuning chose "
            f"per-robot GLIE power {p:.2f}, {where}, and learning rate {team['epsilon']:.2f}.")


def findings_exploratory(res: Results) -> str:
    """The contest on the exploratory families and beside the confirmatory study's trainings."""
    on = res.contest[res.contest["test"] == "learning on"]
    r11 = on[on["family"] == "random11"].sort_values("success", ascending=False, kind="stable")
    fig6 = on[on["family"] == "fig6"].set_index("learner")["success"]
    best_everywhere = all(g.loc[g["success"].idxmax(), "learner"] == "team"
                          for family, g in on.groupby("family") if family != "heldout")
    held = on[on["family"] == "heldout"].set_index("learner")
    off = res.contest[(res.contest["test"] == "learning off") & (res.contest["family"] == "heldout")].set_index(
        "learner")["success"]
    holds(fig6.max() < 0.1, "fig6's one map defeats every learner")
    off = off.sort_values(ascending=False, kind="stable")
    lost = [LEARNER_NAMES[a] for a, v in off.items() if v < 0.05]
    return (
        ("Team Q has the highest success on every exploratory family" if best_everywhere
         else "Success on the exploratory families, learning on") + " (random11: "
        + ", ".join(f"{LEARNER_NAMES[r['learner']]} {percent(r['success'])}" for _, r in r11.iterrows())
        + f"; fig6's one map defeats every learner, Team Q {percent(fig6['team'])}). " + _team_tuned(res, held)
        + f" Tuning moved single-agent Q from {percent(res.success('single'))} "
        f"(confirmatory) to {percent(held.loc['single', 'success'])} and SQKF from "
        f"{percent(res.success('sqkf'))} to {percent(held.loc['sqkf', 'success'])}. With learning off (held-out "
        "maps): " + ", ".join(f"{LEARNER_NAMES[a]} {percent(v)}" for a, v in off.items())
        + (f"; {' and '.join(lost)} {'succeeds' if len(lost) == 1 else 'succeed'} only while exploring and "
           "updating" if lost else "")
        + ". Tuned SQKF takes "
        f"{float(held.loc['sqkf', 'steps'] / held.loc['single', 'steps']):.1f} times single-agent Q's steps "
        f"({count(held.loc['sqkf', 'steps'])} against {count(held.loc['single', 'steps'])}).")


def findings_coverage(res: Results) -> str:
    """How much of the joint space the shipped Team Q tables tried (mean over seeds of each
    seed's median per visited state), and whether any visited state tried every joint action."""
    by = res.coverage.groupby("training", sort=False)
    med = by["joint actions tried (median)"].mean()
    complete = by["states with all tried"].max()
    none = [t for t in ("R1", "R3") if complete[t] == 0]
    return ("In the trained tables (notebook 07, \"Where the readings part\"; `boxpush.study.mechanism`), under R1 "
            f"a visited state has tried a median of {count(med['R1'])} of its 216 joint actions (R3: "
            f"{count(med['R3'])}; R2: {count(med['R2'])}; the remedies {count(med['R1 remedy'])} and "
            f"{count(med['R3 remedy'])}), and under {' and '.join(none) or 'neither R1 nor R3'} no visited state has "
            f"tried them all. {_measure(res)}")


def _measure(res: Results) -> str:
    """The measure the answer rests on (`mechanism.ANSWER_MEASURE`, the share of training steps at
    ε < 0.01) for n = 3 under p = 1 and 1/3, and its range over the sweep's trainings that learn
    and that fail: whether it separates them is read off the numbers, not asserted."""
    from .mechanism import ANSWER_MEASURE

    cov = res.derived["coverage"].groupby("training", sort=False)[ANSWER_MEASURE].mean()
    judged = res.why.set_index("training")["judged"]
    sweep = [t for t in cov.index if t in judged.index and t.startswith("n=") and " " in t and t.count(" ") == 1]
    learn = [cov[t] for t in sweep if judged[t] == "learns"]
    fail = [cov[t] for t in sweep if judged[t] == "fails"]
    apart = min(fail) > max(learn) if learn and fail else False
    return (f"The measure the answer rests on (docs/decisions.md, \"The second referee round\"), the share of "
            f"training steps taken with ε < 0.01, is {percent(cov['n=3 p=1'])} under p = 1 and "
            f"{percent(cov['n=3 p=1/3'])} under p = 1/3 (n = 3); over the sweep it is {percent(min(learn))}-"
            f"{percent(max(learn))} in the trainings that learn and {percent(min(fail))}-{percent(max(fail))} in "
            f"those that fail, so it {'separates' if apart else 'does not cleanly separate'} them across team sizes "
            "(coverage of the joint actions does not either: notebook 10).")


FRAGMENTS = {"coverage": findings_coverage, "multiplicity": findings_multiplicity, "secondary": findings_secondary,
             "points": findings_points, "twenty": findings_twenty,
             "answers": findings_answers, "sqkf": findings_sqkf, "tuning": findings_tuning,
             "modes": findings_modes, "exploratory": findings_exploratory}
"""docs/findings.md's fragments rendered here, by name (`answer.FRAGMENTS` adds them)."""


def findings_lenient(res: Results) -> str:
    """Lenient Q's diagnosis: each probe's success over the first and last traced rounds, and
    what the registered causes' tests (docs/decisions.md, "Lenient Q's unlearning") give."""
    from .lenient import LENIENT_PROBES, LENIENT_SCALES

    f = res.lenient.set_index("probe")
    base, cool, lenient, scale = (f.loc[p] for p in LENIENT_PROBES)
    s = LENIENT_SCALES["paper"]

    def span(r: pd.Series) -> str:
        return f"{percent(r['success, first rounds'])} → {percent(r['success, last rounds'])}"

    def removes(r: pd.Series) -> str:
        return "removes the fall" if r["fall gone"] else "does not remove the fall"

    early = ("It is not evidence for the registered cause (c), which predicted lower early success."
             if scale["success, first rounds"] >= base["success, first rounds"] else
             "Its early success is below the defaults', as the registered cause (c) predicted.")
    return (
        f"**Lenient Q's unlearning** (the diagnosis's design registered before its runs; {count(len(s['seeds']))} "
        f"seeds × {count(s['rounds'])} rounds, traced every {count(s['chunk'])} rounds). "
        f"Defaults: {percent(base['success, first rounds'])} success over the first 1,000 "
        f"rounds, {percent(base['success, last rounds'])} over the last (fall {effect(base['fall'])}). Keeping "
        f"every state Boltzmann (MinTemp 10⁻⁶) {removes(cool)} ({span(cool)})"
        + (", so by the registered test the cause is (a) *cooling into greediness*." if cool["fall gone"] else ".")
        + f" At the end of training {percent(base['share greedy at the end'])} of the rows the defaults updated "
        "are below MinTemp (notebook 09 reads them as the states the team visits most, which the trace does not "
        "record). "
        f"Applying every negative update (θ = 10⁻⁶, no leniency) {removes(lenient)} ({span(lenient)}). With "
        f"ω = 0.02 (the Boltzmann scale at the rewards') success is {span(scale)} (fall {effect(scale['fall'])}): "
        f"it {removes(scale)}" + (", a documented fix (`lenient_selection = 0.02`)" if scale["fall gone"] else
                                   " (the setting is documented as `lenient_selection = 0.02`)")
        + f". {early} Figure: "
        "`figures/lenient_diagnosis.png`.")


FRAGMENTS["lenient"] = findings_lenient


def findings_compute(res: Results) -> str:
    """What the confirmatory trainings' records hold: each training's simulated steps and share
    of rounds at the cap (its log in the cache), and the shipped tables' size (``data/pretrained``)."""
    t = res.trainings.set_index("training")

    def steps(label: str) -> str:
        return f"{count(t.loc[label, 'steps'] / 1e6)} million"

    def at_cap(label: str) -> str:
        return percent(t.loc[label, "at cap"])

    shipped = t[t["shipped bytes"] > 0]
    left = [label for label in t.index if label not in shipped.index]
    first = t.iloc[0]
    return (
        f"**Compute.** The {count(len(t))} trainings ({count(first['seeds'])} seeds × {count(first['rounds'])} "
        f"rounds each) simulate {count(t['steps'].sum() / 1e6)} million steps in all, by their training logs: "
        f"Team Q R1 and R3 {steps('R1')} and {steps('R3')} ({at_cap('R1')} and {at_cap('R3')} of their training "
        f"rounds end at the step cap), their remedies {steps('R1 remedy')} and {steps('R3 remedy')}, R2 "
        f"{steps('R2')} ({at_cap('R2')} at the cap) and its remedy {steps('R2 remedy')}, single-agent Q "
        f"{steps('single')}. The shipped tables (`boxpush.pretrained`, `data/pretrained`, "
        f"{count(shipped['shipped bytes'].sum() / 1e6)} MB) hold {count(len(shipped))} of the trainings"
        + (f"; not shipped: {', '.join(left)} (the 100 MB budget of `data/`)." if left else "."))


FRAGMENTS["compute"] = findings_compute
