"""docs/findings.md's findings of version 1's verdict over its worlds (`boxpush.study.answer`
writes and checks them with the others): what each training decision of the multiverse does
to the learners' success in the headline protocol and to version 1's verdicts, one bullet
each. Levels and their intervals are version 1's own (`judge.stats.summarise`: 95% over
seeds), verdicts the words of version 1's rules (`multiverse.verdicts`)."""

from __future__ import annotations

import pandas as pd

from .findings_v1 import GLIE, THREE_X
from .numbers import Results, count, effect, interval, percent

TIE_BREAK, TAU, OFFSET, MORE = "tie-break random", "tau never restarts", "l = 30", "more exploration"
"""The multiverse's training decisions the bullets speak of (`multiverse.DECISIONS`)."""
PROTOCOL_NAMES = {"restart": "τ restarting", "floor": "τ at its floor", "greedy": "greedy"}
"""How the prose names a test protocol of the multiverse."""
OBSTACLES = "obstacles"
"""The family of maps with 0-15 obstacles."""
LEARNERS = {"single": "single-agent Q", "team": "Team Q"}


class Worlds:
    """Version 1's numbers the bullets quote, from `Results`: success and distance levels in
    the headline protocol (`level`), verdicts on steps (`verdicts`) and in the headline world
    (`headline`)."""

    def __init__(self, res: Results):
        from ..config import Config
        from ..judge import stats
        from ..judge.effects import normalise
        from ..judge.verdict import Rules

        self.rules = rules = Rules()
        log = res.multiverse
        self.protocol = log[(log["protocol"] == rules.headline_protocol) & (log["learn"] == rules.headline_learn)]
        self.levels = stats.summarise(normalise(self.protocol, Config().max_steps), ["success_frac", "distance_frac"],
                                      by=["family", "decision", "algo", "after"])
        self.judged = res.judged_v1
        self.steps = res.judged_v1[res.judged_v1["metric"] == "steps"]

    def level(self, decision: str, algo: str, after: bool, family: str | None = None,
              what: str = "success_frac") -> pd.Series:
        """The level row (mean and interval of `what`) of one training in the headline protocol."""
        t = self.levels
        r = t[(t["family"] == (family or self.rules.headline_family)) & (t["decision"] == decision)
              & (t["algo"] == algo) & (t["after"] == after)].iloc[0]
        return pd.Series({"mean": r[what], "low": r[f"{what}_low"], "high": r[f"{what}_high"]})

    def success(self, decision: str, algo: str, after: bool = True, family: str | None = None) -> str:
        return percent(self.level(decision, algo, after, family)["mean"])

    def verdicts(self, claim: str, decision: str) -> pd.Series:
        """Outcome -> number of worlds of `claim` under `decision`, on steps."""
        t = self.steps
        return t[(t["claim"] == claim) & (t["decision"] == decision)]["verdict"].value_counts()

    def headline(self, claim: str, decision: str, metric: str = "steps") -> pd.Series:
        """Version 1's verdict row of `claim` in the headline world under `decision`."""
        t, r = self.judged, self.rules
        return t[(t["claim"] == claim) & (t["decision"] == decision) & (t["metric"] == metric)
                 & (t["family"] == r.headline_family) & (t["protocol"] == r.headline_protocol)
                 & (t["learn"] == r.headline_learn)].iloc[0]


def _said(r: pd.Series) -> str:
    return f"{effect(r['estimate'])} {interval(r['ci_low'], r['ci_high'])}"


def _in(counts: pd.Series, outcome: str) -> int:
    return int(counts.get(outcome, 0))


def _n(counts: pd.Series, outcome: str) -> str:
    """How many worlds have `outcome`, in words: '7', or 'none'."""
    return count(_in(counts, outcome)) if _in(counts, outcome) else "none"


def _team_ahead(w: Worlds) -> str:
    """The bullet on the baseline's learners: who succeeds more, per family and per obstacle count."""
    from .maps import test_maps

    after = w.levels[(w.levels["decision"] == "baseline") & w.levels["after"]]
    by = after.pivot(index="family", columns="algo", values="success_frac")
    live = by[by.max(axis=1) >= 0.05]
    trapped = [f for f in by.index if f not in live.index]
    obstacles = [len(m.obstacles) for m in test_maps()[OBSTACLES]]
    part = w.protocol[(w.protocol["family"] == OBSTACLES) & (w.protocol["decision"] == "baseline")
                      & w.protocol["after"]]
    per = part.assign(n=part["map"].map(lambda i: obstacles[int(i)])).groupby(["n", "algo"])["success"].mean()
    per = per.unstack()
    easy = [n for n in per.index if (per.loc[:n].min(axis=1) >= 0.99).all()]
    ahead = [n for n in per.index if (per.loc[n:, "team"] > per.loc[n:, "single"]).all()]
    most = per.index.max()
    better = _in(w.verdicts("single better", "baseline"), "reproduced")
    head = ("**Team Q is the better learner here**, on every family but " + " and ".join(trapped) + " (where both fail)"
            if (live["team"] > live["single"]).all() else "**Neither learner leads on every family**")
    easy_said = f"both succeed in ≥ 99% of rounds with 0-{count(max(easy))} obstacles, " if easy else ""
    return (
        f"{head}. After training Team Q succeeds in {w.success('baseline', 'team')} of the random 11-obstacle "
        f"rounds against {w.success('baseline', 'single')} for single-agent Q; in the `obstacles` family "
        + easy_said + (f"from {count(min(ahead))} obstacles on Team Q is ahead, " if ahead else "")
        + f"with {count(most)} obstacles {percent(per.loc[most, 'team'])} against "
        f"{percent(per.loc[most, 'single'])} (`figures/verdict_obstacles.png`). Under the baseline decisions "
        f"\"single-agent Q does better\" is reproduced in {count(better) if better else 'none'} of the "
        f"{count(w.verdicts('single better', 'baseline').sum())} worlds"
        + (" (it is under the textbook exploration schedule, below)." if _in(w.verdicts("single better", GLIE),
                                                                           "reproduced") else "."))


def _untrained(w: Worlds) -> str:
    """The bullet on zero tables and the random tie-break."""
    tie = w.level(TIE_BREAK, "team", False)
    flat, better = ({d: _in(w.verdicts(c, d), "not reproduced") for d in ("baseline", TIE_BREAK)}
                    for c in ("team flat", "single better"))
    return (
        "**Untrained Team Q is strong, and not because of its tie-break.** With zero tables it already succeeds "
        f"in {w.success('baseline', 'team', False)} of random11 rounds (single-agent Q: "
        f"{w.success('baseline', 'single', False)}), learning within the test round. The worry was that ties going "
        "to the lowest index (a full push along the box's long axis) flatter it; the multiverse's second computed "
        "decision, a random tie-break common to the team (`Config.team_tie_break = \"random\"`, trained and "
        f"tested), gives {percent(tie['mean'])} {interval(tie['low'], tie['high'], percent)} before training, "
        f"{w.success(TIE_BREAK, 'team')} after, and verdicts like the baseline's (\"Team Q does not improve\" not "
        f"reproduced in {count(flat[TIE_BREAK])} of its {count(w.verdicts('team flat', TIE_BREAK).sum())} worlds, "
        f"the baseline's {count(flat['baseline'])}; \"single-agent Q better\" in {count(better[TIE_BREAK])}, the "
        f"baseline's {count(better['baseline'])}).")


def _glie(w: Worlds) -> str:
    """The bullet on the textbook GLIE schedule, ε = c/n(s)."""
    better, flat = w.verdicts("single better", GLIE), w.verdicts("team flat", GLIE)
    head, success = w.headline("single better", GLIE), w.headline("single better", GLIE, "success")
    floors = w.steps[(w.steps["claim"] == "team flat") & (w.steps["decision"] == GLIE)
                     & (w.steps["verdict"] == "inconclusive")]["bound"].eq("floor").sum()
    others = w.steps[w.steps["claim"].isin(["single better", "team flat"]) & (w.steps["decision"] != GLIE)]
    elsewhere = _in(others["verdict"].value_counts(), "reproduced")
    only_glie = elsewhere == 0 and _in(better, "reproduced") > 0
    return (
        ("**The paper's finding appears under one decision: the textbook GLIE schedule.**" if only_glie
           else "**The textbook GLIE schedule.**")
        + " With ε = c/n(s) (GLIE "
        f"power p = 1 instead of our 1/3; trained and tested so) Team Q reaches the goal in "
        f"{w.success(GLIE, 'team', False)} of random11 rounds untrained and {w.success(GLIE, 'team')} after "
        f"training (box left at {percent(w.level(GLIE, 'team', True, what='distance_frac')['mean'])} of its start "
        f"distance). \"Single-agent Q better than Team Q\" is {head['verdict']} in the headline world "
        f"({_said(head)} of the step cap; success {effect(success['estimate'])}) and in "
        f"{_n(better, 'reproduced')} of the {count(better.sum())} GLIE worlds (partly in "
        f"{_n(better, 'partly')}, inconclusive in {_n(better, 'inconclusive')}, not reproduced in "
        f"{_n(better, 'not reproduced')}); \"Team Q does not improve\" is reproduced in "
        f"{_n(flat, 'reproduced')} and inconclusive in {_n(flat, 'inconclusive')} ({count(floors)} "
        f"of them at the floor: more than {percent(w.rules.bound_share)} of rounds failing before and after). "
        f"Under the other decisions the two claims are reproduced in {count(elsewhere) if elsewhere else 'none'} "
        "of their worlds. So the claim hinges on the exploration schedule, which the paper does not state "
        "(`docs/decisions.md`).")


def _tau(w: Worlds) -> str:
    """The bullet on τ never restarting."""
    improves = w.verdicts("single improves", TAU)
    floors = w.steps[(w.steps["claim"] == "single improves") & (w.steps["decision"] == TAU)
                     & (w.steps["bound"] == "floor")]
    distance = w.headline("single improves", TAU, "distance")
    return (
        ("**τ must restart each round, or single-agent Q unlearns.**"
           if w.level(TAU, "single", True)["mean"] < w.level(TAU, "single", False)["mean"]
           else "**τ restarting each round.**")
        + " With \"τ never restarts\" (trained and tested "
        f"so), trained single-agent Q reaches the goal in {w.success(TAU, 'single')} of random11 rounds "
        f"({w.success(TAU, 'single', False)} untrained) and leaves the box at "
        f"{percent(w.level(TAU, 'single', True, what='distance_frac')['mean'])} of its start distance: τ decays to "
        "its floor within the first round and the greedy policy stalls. \"Single-agent Q improves\" is "
        f"inconclusive at the floor in {count(len(floors))} of {count(improves.sum())} worlds and "
        f"{distance['verdict']} on distance in the headline world ({_said(distance)}); \"single-agent Q better\" "
        f"is not reproduced in {_n(w.verdicts('single better', TAU), 'not reproduced')}.")


def _offset(w: Worlds) -> str:
    """The bullet on the turning offset l = 30."""
    head = w.headline("single improves", OFFSET)
    hits = w.steps[(w.steps["claim"] == "single improves") & (w.steps["verdict"] == "reproduced")]
    other = hits[~((hits["family"] == w.rules.headline_family) & (hits["protocol"] == w.rules.headline_protocol)
                   & (hits["learn"] == w.rules.headline_learn))]
    where = ", ".join(f"{r['family']} ({PROTOCOL_NAMES[r['protocol']]})" for _, r in other.iterrows())
    only = set(hits["decision"]) == {OFFSET}
    flat, better = w.verdicts("team flat", OFFSET), w.verdicts("single better", OFFSET)
    return (
        f"**A wider turning offset, l = 30 instead of the paper's 10** (the long-face pushes farther from the "
        f"centre; trained and tested so): trained single-agent Q reaches the goal in {w.success(OFFSET, 'single')} "
        f"of random11 rounds ({w.success('baseline', 'single')} with l = 10) and Team Q in "
        f"{w.success(OFFSET, 'team')} ({w.success('baseline', 'team')}). Single-agent Q's gain in the headline "
        f"world, {_said(head)} of the step cap (success {w.success(OFFSET, 'single', False)} → "
        f"{w.success(OFFSET, 'single')}), makes \"single-agent Q improves\" {head['verdict']} there"
        + (f" and in {count(len(other))} other worlds: {where}" if len(other) else "")
        + ("; these are its only reproductions in any world" if only else "")
        + f". \"Team Q does not improve\" is not reproduced in {_n(flat, 'not reproduced')} of its "
        f"{count(flat.sum())} l = 30 worlds, \"single-agent Q better\" not reproduced in "
        f"{_n(better, 'not reproduced')}, inconclusive in {_n(better, 'inconclusive')}.")


def _remedies(w: Worlds) -> str:
    """The bullet on the paper's remedies, judged by version 1 against zero tables."""
    more, three = w.level(MORE, "team", True), w.level(THREE_X, "team", True)
    counts = w.steps[w.steps["claim"] == "team improves"]["verdict"].value_counts()
    return (
        "**The paper's remedies for Team Q.** Team Q already improves with the baseline decisions (above). With "
        f"the GLIE power halved (\"more exploration\") it succeeds in {percent(more['mean'])} "
        f"{interval(more['low'], more['high'], percent)} of random11 rounds after training "
        f"({w.success(MORE, 'team', False)} untrained: the zero tables explore more too), with 3× the training "
        f"rounds in {percent(three['mean'])} {interval(three['low'], three['high'], percent)} "
        f"({w.success('baseline', 'team')} with 1×). The remedy claim (\"a remedy makes Team Q improve\", margin "
        f"{w.rules.flat_margin} of the scale, against zero tables) is reproduced in {_n(counts, 'reproduced')} "
        f"of their {count(counts.sum())} worlds, partly in {_n(counts, 'partly')}, inconclusive in "
        f"{_n(counts, 'inconclusive')}, not reproduced in {_n(counts, 'not reproduced')}.")


def _fig6(w: Worlds) -> str:
    """The bullet on fig6, in the headline protocol under the baseline decisions."""
    part = w.protocol[(w.protocol["family"] == "fig6") & (w.protocol["decision"] == "baseline")]
    got = part.groupby(["algo", "after"])["success"].agg(["sum", "count"])
    each = "; ".join(f"{LEARNERS[a]} {count(got.loc[(a, False), 'sum'])} and {count(got.loc[(a, True), 'sum'])} of "
                     f"{count(got.loc[(a, True), 'count'])}" for a in LEARNERS)
    said = w.steps[(w.steps["family"] == "fig6") & (w.steps["protocol"] == w.rules.headline_protocol)
                   & (w.steps["learn"] == w.rules.headline_learn) & (w.steps["decision"] == "baseline")]
    words = sorted({r["verdict"] + (f" ({r['bound']})" if r["bound"] else "") for _, r in said.iterrows()})
    return (
        "**fig6 traps everyone.** On our stand-in for Fig. 6a the test rounds that reach the goal, before and "
        f"after training: {each}. The verdict on fig6 alone is " + ", ".join(f'"{v}"' for v in words)
        + (" for every claim" if len(words) == 1 else "") + ", which is why it is one world among many.")


LAST_ROUNDS = 2_000
"""The training rounds at the end of a training whose success the sensitivity bullet quotes."""


def _drop(train: pd.DataFrame, label: str, algo: str) -> dict:
    """The relative drop in mean steps from the first to the last 10% of a sensitivity
    training's rounds, per seed, with its interval over seeds (version 1's measure)."""
    from ..judge.stats import training_drop
    from ..judge.verdict import claim_single_improves

    return claim_single_improves(training_drop(train[(train["label"] == label) & (train["algo"] == algo)]))


def findings_v1_sensitivity(res: Results) -> str:
    """The sensitivity study's two decisions that decide whether a learner learns: τ never
    restarting and the textbook GLIE schedule, on training-round measures (a list item)."""
    train = res.sensitivity["train"]
    base, tau, glie = _drop(train, "baseline", "single"), _drop(train, TAU, "single"), _drop(train, GLIE, "team")
    team = train[(train["label"] == GLIE) & (train["algo"] == "team")]
    late = team[team["round"] >= team["round"].max() + 1 - LAST_ROUNDS]["success"].mean()

    def said(d: dict) -> str:
        return f"{effect(d['estimate'])} {interval(d['ci_low'], d['ci_high'])}"

    def learns(d: dict) -> str:
        return "does not improve with training" if d["ci_high"] <= 0 else "still improves"

    return (
        "- **The sensitivity study** (notebook 08, training-round measures and fig6 tests; the relative drop in mean "
        "steps from the first to the last 10% of training, per seed, 95% over seeds): without τ restarting each "
        f"round single-agent Q {learns(tau)} ({said(tau)}, against {said(base)} with it), and with the textbook "
        f"GLIE ε = c/n(s) Team Q {learns(glie)} ({said(glie)}) and succeeds in {percent(late)} of its last "
        f"{count(LAST_ROUNDS)} training rounds, the paper's Team Q finding produced by an exploration schedule. The "
        "multiverse's test maps agree (above).")


def findings_v1_beyond(res: Results) -> str:
    """Notebook 09's learners at their defaults after training, on random 11-obstacle scenes (a list item)."""
    from ..learners.registry import get_learner
    from .numbers import megabytes

    t = res.beyond.sort_values("success", ascending=False, kind="stable")
    first = [f"{label} {percent(r['success'])} {interval(r['success_low'], r['success_high'], percent)}"
             for label, r in t.iloc[:2].iterrows()]
    rest = [f"{label} {percent(r['success'])}" for label, r in t.iloc[2:].iterrows()]
    fewest, single = t["steps"].idxmin(), get_learner("single").label
    team = get_learner("team").label
    others = t.drop(index=team)["table_mb"]
    return (
        "- **Beyond the paper, at the learners' defaults** (notebook 09's first table; tested on random 11-obstacle "
        f"scenes, 95% over seeds): after training, {', '.join(first)} of rounds, then {', '.join(rest)}; {fewest} "
        f"takes the fewest steps ({count(t.loc[fewest, 'steps'])}"
        + (f" against {single}'s {count(t.loc[single, 'steps'])})" if fewest != single else ")")
        + f"; {team}'s table is {megabytes(t.loc[team, 'table_mb'])} MB per team, the others' "
        f"{megabytes(others.min())}-{megabytes(others.max())} MB. The contest of the tuned learners on the "
        "held-out family (above) replaces this comparison.")


def findings_v1_worlds(res: Results) -> str:
    """Version 1's findings per training decision, one bullet each."""
    w = Worlds(res)
    return "\n".join("- " + bullet(w) for bullet in (_team_ahead, _untrained, _glie, _tau, _offset, _remedies, _fig6))


FRAGMENTS = {"v1worlds": findings_v1_worlds, "v1sensitivity": findings_v1_sensitivity, "v1beyond": findings_v1_beyond}
"""docs/findings.md's bullets on version 1's worlds, by name (`answer.FRAGMENTS` adds them)."""
