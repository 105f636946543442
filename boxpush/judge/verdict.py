"""Verdict rules that can abstain (issue 9), pre-registered before any paper-scale result.

Outcomes: **reproduced**, **partly**, **not reproduced**, and **inconclusive** when the
evidence cannot carry a verdict: a floor or ceiling effect (more than 90% of the rounds of
both compared conditions at the same bound of the scale) or an interval too wide to tell.

What is compared. Every test claim of Secs. V-VI is judged on test rounds of one *world*
(a map family, a test protocol, learning on or off in test rounds, and the training
decisions), against the zero-table "before training" baseline tested in the same world
(never against the first 10% of training, whose scenes differ from the test maps).

Metrics, per test round, each on a scale where 0..1 is the natural range:

* ``steps``: steps / max_steps (1 = the round hit the step cap);
* ``success``: 1 if the box reached the goal;
* ``distance``: final distance to the goal / start–goal distance of the map (0 = at the
  goal, 1 = no progress; does not hit a floor when every round hits the step cap);
* ``contact``: the fraction of steps the box touched an obstacle (reported, judged by no rule).

Per seed (the unit), rounds within a map and then maps are averaged (`stats.seed_means`);
an effect is a difference of per-seed means oriented so that positive is "better"
(fewer steps, more success, less distance): paired by seed for before/after, unpaired
(`stats.bootstrap_diff_ci`) between algorithms. Intervals are 95% percentile bootstrap
intervals over seeds.

The primary metric of the headline is ``steps`` (the paper's Figs. 6-7 measure); the
others are judged by the same rules and shown beside it. The thresholds are the fields of
`Rules`, each with its reason; they were committed before any paper-scale result existed
(docs/decisions.md, "Verdict rules (pre-registered)").

The rules of this companion's first version (`VerdictRules`, `verdict_table`,
`sensitivity_table`; they cannot abstain) are kept below unchanged: notebook 07 still
judges the two claims outside the test multiverse with them (Fig. 5's simple environment
and the convergence of state 5's Q values), and notebook 08 shows its sensitivity table by
them beside the multiverse's counts.

Size (~430 lines): version 1's rules and the first version's tables are kept unchanged
here, so that their verdicts stay reproducible beside version 2's (`verdict_v2`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .effects import judge_improvement, paired_effect, unpaired_effect
from .stats import CONFIDENCE, bootstrap_ci, bootstrap_diff_ci, per_seed, relative_drop, training_drop

OUTCOMES = ("reproduced", "partly", "not reproduced", "inconclusive")
METRICS = ("steps", "success", "distance", "contact")
JUDGED = ("steps", "success", "distance")
@dataclass(frozen=True)
class Rules:
    """The pre-registered thresholds of the verdict (issue 9). Scales are the metrics' 0..1
    scales (module docstring): 0.1 of ``steps`` is 500 steps at the paper's cap of 5,000."""

    confidence: float = CONFIDENCE
    """Coverage of every interval: the conventional 95%."""
    bound_share: float = 0.9
    """Floor/ceiling: when more than this share of the rounds of *both* compared conditions
    fail (the step cap: steps and success cannot move) or succeed (success and distance
    cannot move), the metric is inconclusive. 90% leaves at most one round in ten to carry
    a difference, too few to tell a learner from its baseline."""
    improve_margin: float = 0.4
    """The size of the claimed improvement of single-agent Q (Fig. 6: ~5,000 -> ~1,000
    steps, 0.8 of the scale): half of it, 0.4, counts as the paper's effect. Reproduced when
    the whole interval of the improvement is at least this; partly when the interval is
    above 0 but not all above this; not reproduced when it is all below this and reaches 0."""
    flat_margin: float = 0.1
    """"Team Q does not improve" (Fig. 7): an improvement below a tenth of the scale (500
    steps, 10 points of success, a tenth of the start–goal distance) is "no improvement",
    a quarter of `improve_margin` so that "flat" and "improves" stay apart. Also the margin
    of the remedy claims (does a remedy make Team Q improve beyond this?)."""
    better_margin: float = 0.2
    """"Single-agent Q does better than Team Q after training" (Figs. 6d vs 7c): single must
    be ahead by at least a fifth of the scale (1,000 steps, 20 points of success) for the
    paper's clear separation; judged like an improvement."""
    primary: str = "steps"
    """The metric of the headline verdict: the paper's own measure (steps per round)."""
    headline_family: str = "random11"
    """The family of the headline: 24 random 11-obstacle maps like fig6 (start–goal ~690),
    half blocked, half open; fig6 alone is one invented point (issue 9) and is a world of
    the multiverse like the others."""
    headline_protocol: str = "restart"
    """The test protocol of the headline: τ restarts at τ0 each test round (Team Q: GLIE
    from the saved visits), i.e. the algorithm run exactly as in training. Chosen a priori
    because the paper describes no other mode; "floor" and "greedy" are shown beside it."""
    headline_learn: bool = True
    """Robots go on learning in test rounds, as the paper's robots always do."""


def improvement_v1(effect: dict, margin: float) -> str:
    """Version 1's verdict on an improvement of at least `margin` (`effects.judge_improvement`,
    one "partly"): inconclusive at a floor/ceiling or without an estimate."""
    if effect["bound"] or not np.isfinite(effect["estimate"]):
        return "inconclusive"
    return judge_improvement(effect["ci_low"], effect["ci_high"], margin, one_partly=True)


def judge_flat(estimate: float, low: float, high: float, margin: float, bounded: bool = False) -> str:
    """A claim that an effect stays below `margin` ("does not improve"): reproduced when
    high < margin and low <= 0; partly when high < margin but low > 0 (it improves, by less
    than the margin); not reproduced when low >= margin; inconclusive when the interval
    straddles the margin, at a floor/ceiling, or without an estimate."""
    if bounded or not (np.isfinite(estimate) and np.isfinite(low) and np.isfinite(high)):
        return "inconclusive"
    if high < margin:
        return "reproduced" if low <= 0 else "partly"
    if low >= margin:
        return "not reproduced"
    return "inconclusive"


CLAIMS = {
    "single improves": "Single-agent Q improves with training (Fig. 6: ~5,000 -> ~1,000 steps)",
    "team flat": "Team Q does not improve with training (Fig. 7: near 5,000 before and after)",
    "single better": "Single-agent Q does better than Team Q after training (Figs. 6d vs 7c)",
    "team improves": "A remedy of Sec. V makes Team Q improve (more exploration; more training)",
}
"""The test claims of Secs. V-VI judged in every world, and the remedy question of Sec. V."""


def _seeds(rules: Rules) -> dict:
    """Version 1's design of an effect (`effects.paired_effect`), with its rules' thresholds."""
    return {"design": "seeds", "confidence": rules.confidence, "bound_share": rules.bound_share}


def judge_world(test: pd.DataFrame, rules: Rules = Rules(), claims: Sequence[str] = ("single improves",
                "team flat", "single better"), metrics: Sequence[str] = JUDGED) -> pd.DataFrame:
    """Every claim x metric judged on the test log of one world (passed through `normalise`;
    columns algo, after, seed, map, round and the metric columns). Columns: claim, metric, estimate,
    ci_low, ci_high, bound, seeds, verdict."""
    rows = []
    for claim in claims:
        for metric in metrics:
            if claim == "single better":
                after = test[test["after"]]
                e = unpaired_effect(after[after["algo"] == "single"], after[after["algo"] == "team"], metric,
                                    **_seeds(rules))
                v = improvement_v1(e, rules.better_margin)
            else:
                algo = "single" if claim == "single improves" else "team"
                part = test[test["algo"] == algo]
                e = paired_effect(part[~part["after"]], part[part["after"]], metric, **_seeds(rules))
                if claim == "team flat":
                    v = judge_flat(e["estimate"], e["ci_low"], e["ci_high"], rules.flat_margin, bool(e["bound"]))
                else:
                    margin = rules.improve_margin if claim == "single improves" else rules.flat_margin
                    v = improvement_v1(e, margin)
            rows.append({"claim": claim, "metric": metric, **e, "verdict": v})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- notebooks 07-08 (until rewritten)

_ALGOS = ("single", "team")  # the paper's two algorithms, which its claims are about


@dataclass(frozen=True)
class VerdictRules:
    """The thresholds that turn measurements into reproduced / partly / not reproduced.

    Every interval is a 95% bootstrap interval over seeds. Effects are relative drops in
    mean steps per round, (before - after) / before, computed per seed.
    """

    simple_success: float = 0.5
    """Fig. 5 claim: an algorithm is effective in a simple environment when more than this
    share of untrained teams reach the goal within one round."""
    single_drop: float = 0.5
    """Single-Q claim (5,000 → ~1,000 steps, a drop of ~80%): the drop must exclude 0 and
    reach this share to count as the paper's effect."""
    team_margin: float = 0.2
    """Team Q claim (no improvement): a drop below this share is "no improvement"."""
    settle: float = 1.0
    """Q-convergence claim: the settle ratio (late over early update size) must be below this."""
    confidence: float = CONFIDENCE


def judge_above(estimate: float, low: float, high: float, threshold: float) -> str:
    """A claim that a quantity exceeds `threshold`: reproduced when the whole interval does,
    partly when only the estimate does, not reproduced when the estimate does not."""
    if not np.isfinite(estimate):
        return "not reproduced"
    if estimate > threshold:
        return "reproduced" if low > threshold else "partly"
    return "not reproduced"


def judge_below(estimate: float, low: float, high: float, threshold: float) -> str:
    """The mirror of `judge_above`: a claim that a quantity stays below `threshold`."""
    return judge_above(-estimate, -high, -low, -threshold)


def judge_effect(estimate: float, low: float, high: float, magnitude: float) -> str:
    """A claimed effect of a given size: reproduced when the interval excludes 0 and the
    estimate reaches `magnitude`; partly when only one of the two holds; not otherwise."""
    if not np.isfinite(estimate):
        return "not reproduced"
    hits = int(low > 0) + int(estimate >= magnitude)
    return OUTCOMES[2 - hits]


def combine(verdicts: Sequence[str]) -> str:
    """A claim about both algorithms: reproduced if both parts are, not reproduced if neither
    part is even partly, partly otherwise."""
    verdicts = list(verdicts)
    if all(v == "reproduced" for v in verdicts):
        return "reproduced"
    if all(v == "not reproduced" for v in verdicts):
        return "not reproduced"
    return "partly"


def _fmt(est: float, ci: tuple[float, float], pct: bool = False) -> str:
    if pct:
        return f"{est:+.0%} [{ci[0]:+.0%}, {ci[1]:+.0%}]"
    return f"{est:,.2f} [{ci[0]:,.2f}, {ci[1]:,.2f}]"


def _mean_ci(values) -> tuple[float, tuple[float, float]]:
    v = np.asarray(values, dtype=float)
    v = v[~np.isnan(v)]
    return (float(v.mean()) if len(v) else math.nan), bootstrap_ci(v)


def claim_after_training(test: pd.DataFrame, rules: VerdictRules = VerdictRules()) -> dict:
    """Single-Q better than Team Q after training: difference of mean steps (team - single), per seed."""
    after = test[test["after"]]
    single = per_seed(after[after["algo"] == "single"], "steps")["steps"].to_numpy(dtype=float)
    team = per_seed(after[after["algo"] == "team"], "steps")["steps"].to_numpy(dtype=float)
    est = float(team.mean() - single.mean()) if len(single) and len(team) else math.nan
    lo, hi = bootstrap_diff_ci(team, single, confidence=rules.confidence)
    return {"estimate": est, "ci_low": lo, "ci_high": hi,
            "measured": f"Team Q - single-Q steps after training: {est:+,.0f} [{lo:+,.0f}, {hi:+,.0f}] "
                        f"(single {single.mean():,.0f}, Team Q {team.mean():,.0f})",
            "rule": "reproduced if the interval of (Team Q - single) lies above 0; partly if only the "
                    "estimate does; else not reproduced",
            "verdict": judge_above(est, lo, hi, 0.0)}


def claim_single_improves(drops: np.ndarray, rules: VerdictRules = VerdictRules(), what: str = "test") -> dict:
    """Single-Q improves with training: relative drop in steps, per seed."""
    est, (lo, hi) = _mean_ci(drops)
    return {"estimate": est, "ci_low": lo, "ci_high": hi,
            "measured": f"drop in steps ({what}): {_fmt(est, (lo, hi), pct=True)}",
            "rule": f"reproduced if the drop's interval excludes 0 and the drop is >= {rules.single_drop:.0%}; "
                    "partly if only one holds; else not reproduced",
            "verdict": judge_effect(est, lo, hi, rules.single_drop)}


def claim_team_flat(drops: np.ndarray, rules: VerdictRules = VerdictRules(), what: str = "test") -> dict:
    """Team Q does not improve with training: relative drop in steps, per seed."""
    est, (lo, hi) = _mean_ci(drops)
    return {"estimate": est, "ci_low": lo, "ci_high": hi,
            "measured": f"drop in steps ({what}): {_fmt(est, (lo, hi), pct=True)}",
            "rule": f"reproduced if the whole interval of the drop is below {rules.team_margin:.0%}; "
                    "partly if only the estimate is; else not reproduced",
            "verdict": judge_below(est, lo, hi, rules.team_margin)}


def verdict_table(test: pd.DataFrame, fig5: pd.DataFrame, rules: VerdictRules = VerdictRules()) -> pd.DataFrame:
    """The paper's claims (Secs. V-VI), one per row, each judged from the data by its rule.

    Parameters
    ----------
    test : DataFrame
        The study's test log: algo, after, seed, round, steps, success (`experiments.run("study")["test"]`).
    fig5 : DataFrame
        `fig5_summary` of the untrained Fig. 5 runs: algo, seed, success, settle_ratio.
    rules : VerdictRules
        The thresholds.

    Returns
    -------
    DataFrame
        Columns claim, paper, measured, rule, verdict, estimate, ci_low, ci_high (the numbers
        behind the verdict; for two-algorithm claims, those of the weaker algorithm).
    """
    from ..learners.registry import get_learner

    rows = []

    def per_algo(values: dict[str, np.ndarray], judge, threshold, fmt) -> dict:
        parts, verdicts, worst = [], [], None
        for algo in _ALGOS:
            est, (lo, hi) = _mean_ci(values.get(algo, []))
            v = judge(est, lo, hi, threshold)
            verdicts.append(v)
            parts.append(f"{get_learner(algo).label} {fmt(est, lo, hi)} -> {v}")
            if worst is None or OUTCOMES.index(v) > OUTCOMES.index(worst[3]):
                worst = (est, lo, hi, v)
        return {"estimate": worst[0], "ci_low": worst[1], "ci_high": worst[2], "measured": "; ".join(parts),
                "verdict": combine(verdicts)}

    success = {a: fig5.loc[fig5["algo"] == a, "success"].to_numpy(dtype=float) for a in _ALGOS}
    r = per_algo(success, judge_above, rules.simple_success, lambda e, lo, hi: f"{e:.0%} [{lo:.0%}, {hi:.0%}]")
    rows.append({"claim": "Both algorithms are effective in a simple environment",
                 "paper": "Fig. 5 (a): untrained robots push the box to the goal with either algorithm (one run each)",
                 **r, "measured": "success in one untrained round: " + r["measured"],
                 "rule": f"per algorithm: reproduced if the success rate's interval lies above "
                         f"{rules.simple_success:.0%}, partly if only the estimate does; the claim is reproduced "
                         "if both are, not reproduced if neither is even partly, partly otherwise"})
    before, after = test[~test["after"]], test[test["after"]]
    drops = {a: relative_drop(before[before["algo"] == a], after[after["algo"] == a]) for a in _ALGOS}
    rows.append({"claim": "Single-agent Q improves with training on the 11-obstacle map",
                 "paper": "Fig. 6: steps per round fall from ~5,000 to ~1,000 after 10,000 training rounds",
                 **claim_single_improves(drops["single"], rules, "before -> after, per seed")})
    rows.append({"claim": "Team Q does not improve with training",
                 "paper": "Fig. 7: steps per round stay near 5,000 before and after training",
                 **claim_team_flat(drops["team"], rules, "before -> after, per seed")})
    rows.append({"claim": "Single-agent Q does better than Team Q after training",
                 "paper": "Figs. 6 d vs 7 c: single-Q's density sits at fewer steps",
                 **claim_after_training(test, rules)})
    ratios = {a: np.log(np.clip(fig5.loc[fig5["algo"] == a, "settle_ratio"].to_numpy(dtype=float), 1e-9, None))
              for a in _ALGOS}
    r = per_algo(ratios, judge_below, math.log(rules.settle),
                 lambda e, lo, hi: f"{math.exp(e):.2f} [{math.exp(lo):.2f}, {math.exp(hi):.2f}]"
                 if np.isfinite(e) and np.isfinite(lo) else "n/a")
    rows.append({"claim": "The Q values converge",
                 "paper": "Fig. 5 (b): the Q values of state 5 settle to fixed values within one round",
                 **r, "estimate": math.exp(r["estimate"]) if np.isfinite(r["estimate"]) else math.nan,
                 "ci_low": math.exp(r["ci_low"]) if np.isfinite(r["ci_low"]) else math.nan,
                 "ci_high": math.exp(r["ci_high"]) if np.isfinite(r["ci_high"]) else math.nan,
                 "measured": "settle ratio of state 5 (late / early update size, geometric mean over seeds): "
                             + r["measured"],
                 "rule": f"per algorithm: reproduced if the ratio's interval lies below {rules.settle:g}, partly if "
                         "only the estimate does; combined as for Fig. 5 (a)"})
    cols = ["claim", "paper", "measured", "rule", "verdict", "estimate", "ci_low", "ci_high"]
    return pd.DataFrame(rows)[cols]


def sensitivity_table(sens: dict[str, pd.DataFrame], rules: VerdictRules = VerdictRules(),
                      baseline: str = "baseline") -> pd.DataFrame:
    """For every decision of the sensitivity study, the two verdicts that matter.

    For label L, an algorithm L does not concern is taken from the baseline. Measured:
    single-Q better than Team Q after training (mean steps of the test rounds, Team Q -
    single); improvement with training (relative drop in mean steps from the first to the
    last 10% of training rounds, the same measure for every decision, since only the
    baseline also tests before training). Columns:
    label, algos (which the decision concerns), after_training (measured), after_verdict,
    single_improves, single_verdict, team_improves, team_verdict, changes (which verdicts
    differ from the baseline's).
    """
    train, test = sens["train"], sens["test"]
    test = test[test["after"].astype(bool)]  # the baseline (the Figs. 6-7 study) also tests before
    labels = list(dict.fromkeys(train["label"]))
    rows = []
    for label in labels:
        own = set(train.loc[train["label"] == label, "algo"])

        def pick(df, algo, label=label, own=own):
            return df[(df["label"] == (label if algo in own else baseline)) & (df["algo"] == algo)]

        t = pd.concat([pick(test, a) for a in _ALGOS]).assign(after=True)
        after = claim_after_training(t, rules)
        single = claim_single_improves(training_drop(pick(train, "single")), rules, "training, first -> last 10%")
        team = claim_team_flat(training_drop(pick(train, "team")), rules, "training, first -> last 10%")
        rows.append({"label": label, "algos": ", ".join(a for a in _ALGOS if a in own),
                     "after_training": after["measured"].split(": ", 1)[1], "after_verdict": after["verdict"],
                     "single_improves": single["measured"].split(": ", 1)[1], "single_verdict": single["verdict"],
                     "team_improves": team["measured"].split(": ", 1)[1], "team_verdict": team["verdict"]})
    out = pd.DataFrame(rows)
    base = out[out["label"] == baseline]
    names = {"after_verdict": "single vs Team Q", "single_verdict": "single improves", "team_verdict": "Team Q flat"}
    if len(base):
        b = base.iloc[0]
        out["changes"] = [", ".join(n for c, n in names.items() if r[c] != b[c]) or "no"
                          for _, r in out.iterrows()]
    return out

