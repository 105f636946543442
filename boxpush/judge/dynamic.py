"""The dynamic world's six registered predictions judged (docs/decisions.md, "The dynamic world:
its process and predictions (registered before its results)"), on the study's test log
(`boxpush.study.dynamic.run`: one row per round with learner, trained and tested rates, after).

Two layers: the effects, computed from the log by the verdict's version-2 rules unchanged
(`verdict_v2.judge_claim` for C1 and C3 with their margins; success intervals over seeds ×
maps, `effects.paired_effect` for trained against zero tables, `effects.unpaired_effect`
between trainings), one small table per prediction; and one judging function per prediction,
from such a table (so each can be checked on synthetic effects) to its registered outcome
word, `OUTCOMES`: *supported* when every part of the prediction holds, *refuted* when its
registered refutation is met, *neither* otherwise (the words of the mechanism's predictions).

How the registered text is read, where it needs a reading: "within 0.1" holds when the
difference's interval lies inside [−0.1, 0.1] and fails when it lies wholly outside it;
"keep their order" holds when the first's mean success exceeds the second's and fails when
the difference's interval lies below 0; "falls below its zero-table success" is a success
gain whose interval lies below 0.
"""

from __future__ import annotations

import pandas as pd

from .effects import normalise, paired_effect, unpaired_effect
from .verdict_v2 import LEVEL_SUCCESS, OUTCOMES, judge_claim, level, summarise_crossed

WORDS = ("supported", "refuted", "neither")
"""The outcome words of a prediction."""
SLOW = 1 / 500
"""The registered predictions' "λ ≤ 1/500"."""
FAST = 1 / 100
"""Their "λ = 1/100", the fastest rate."""
WITHIN = 0.1
"""Their "within 0.1" (success)."""
COPE_LEVEL = 0.5
"""Prediction 6: trained success at λ = 1/100 at least 0.5 ..."""
COPE_GAIN = 0.1
"""... and above the zero-table success by at least 0.1."""
FAILING = ("R1", "R3")
"""Prediction 2: the readings under which Team Q fails at every λ."""
RESOLVED = OUTCOMES[:3]
"""C1's "size unresolved or better": reproduced, smaller than claimed, size unresolved."""
EPS = 1e-12


def _slow(t: pd.DataFrame, *, static: bool = True) -> pd.DataFrame:
    """The rows at λ ≤ 1/500 (without λ = 0 unless `static`)."""
    keep = t["rate"] <= SLOW + EPS
    return t[keep if static else keep & (t["rate"] > 0)]


def _fast(t: pd.DataFrame) -> pd.DataFrame:
    return t[(t["rate"] - FAST).abs() < EPS]


def inside(t: pd.DataFrame, width: float = WITHIN) -> pd.Series:
    """Whether each row's interval lies inside [−width, width]."""
    return (t["ci_low"] >= -width) & (t["ci_high"] <= width)


def outside(t: pd.DataFrame, width: float = WITHIN) -> pd.Series:
    """Whether each row's interval lies wholly outside [−width, width]."""
    return (t["ci_low"] > width) | (t["ci_high"] < -width)


def word(refuted: bool, supported: bool) -> str:
    """The outcome word: refuted first (a met refutation stands), then supported, else neither."""
    return "refuted" if refuted else "supported" if supported else "neither"


# --------------------------------------------------------------------------- judging, one per prediction

def judge_training_helps(c1: pd.DataFrame) -> str:
    """Prediction 1 from single-agent Q's C1 per rate (columns rate, verdict, estimate, ci_low,
    ci_high): refuted when C1 is "not reproduced" or "inconclusive" at some λ ≤ 1/500; supported
    when it is "size unresolved" or better at every λ ≤ 1/500 with an effect that does not grow
    with λ, and its interval lies above 0 at λ = 1/100."""
    slow, fast = _slow(c1).sort_values("rate"), _fast(c1)
    refuted = slow["verdict"].isin(["not reproduced", "inconclusive"]).any()
    shrinks = bool((slow["estimate"].diff().dropna() <= EPS).all())
    supported = (slow["verdict"].isin(RESOLVED).all() and shrinks and len(fast) == 1
                 and float(fast["ci_low"].iloc[0]) > 0)
    return word(refuted, supported)


def judge_team_as_static(levels: pd.DataFrame, drift: pd.DataFrame) -> str:
    """Prediction 2 from Team Q's trained success per reading and rate (`levels`: learner, rate,
    success_low, success_high) and R2's success at each rate > 0 minus its static success
    (`drift`: rate, ci_low, ci_high): R1 and R3 at most `LEVEL_SUCCESS` at every rate (C2's level;
    refuted when an interval lies above it), R2 within 0.1 of static at λ ≤ 1/500."""
    fail = levels[levels["learner"].isin(FAILING)]
    near = _slow(drift, static=False)
    refuted = (fail["success_low"] > LEVEL_SUCCESS).any() or outside(near).any()
    supported = len(fail) > 0 and (fail["success_high"] <= LEVEL_SUCCESS).all() and len(near) > 0 and inside(near).all()
    return word(bool(refuted), bool(supported))


def judge_comparison_kept(c3: pd.DataFrame) -> str:
    """Prediction 3 from C3 per reading and rate (reading, rate, verdict): supported when each
    reading's C3 outcome at every λ ≤ 1/500 is its static one (λ = 0), refuted otherwise."""
    kept = all((g["verdict"] == g.loc[g["rate"] == 0, "verdict"].iloc[0]).all()
               for _, g in _slow(c3).groupby("reading") if (g["rate"] == 0).any())
    return word(not kept, kept)


def judge_abstract(verdict: str) -> str:
    """The paper's abstract ("single-agent Q does a better job ... in a complicated and unknown
    environment") at one reading and rate, from C3's outcome there: refuted where C3 is "not
    reproduced", supported only where it is "reproduced" or "size unresolved"."""
    return word(verdict == "not reproduced", verdict in ("reproduced", "size unresolved"))


def judge_transfer(transfer: pd.DataFrame, refuting=("single", "R2")) -> str:
    """Prediction 4 from the transfer differences (learner, rate, ci_low, ci_high; each direction
    a row): supported when every interval at 0 < λ ≤ 1/500 lies inside [−0.1, 0.1], refuted when
    one of single-agent Q's or R2's lies wholly outside it."""
    slow = _slow(transfer, static=False)
    refuted = outside(slow[slow["learner"].isin(refuting)]).any()
    return word(bool(refuted), len(slow) > 0 and bool(inside(slow).all()))


def judge_best_two(order: pd.DataFrame) -> str:
    """Prediction 5 from the success difference first minus second of the contest's best two per
    rate (rate, estimate, ci_low, ci_high): supported when it is above 0 at every λ ≤ 1/500 and
    within 0.1 at λ = 1/100; refuted when its interval lies below 0 at some λ ≤ 1/500 or outside
    [−0.1, 0.1] at λ = 1/100."""
    slow, fast = _slow(order), _fast(order)
    refuted = (slow["ci_high"] < 0).any() or outside(fast).any()
    supported = len(slow) > 0 and (slow["estimate"] > 0).all() and len(fast) == 1 and inside(fast).all()
    return word(bool(refuted), bool(supported))


def judge_learning_copes(gains: pd.DataFrame) -> str:
    """Prediction 6 from trained against zero tables per learner and rate (learner, rate, success:
    the trained level; estimate, ci_low, ci_high: the success gain), for single-agent Q and the
    contest's best learner only: supported when, for both, at λ = 1/100 success ≥ 0.5 and the
    gain ≥ 0.1 with its interval above 0; refuted when either's gain lies below 0 at some rate."""
    fast = _fast(gains)
    refuted = (gains["ci_high"] < 0).any()
    supported = (fast["learner"].nunique() == gains["learner"].nunique() and len(fast) > 0
                 and ((fast["success"] >= COPE_LEVEL) & (fast["estimate"] >= COPE_GAIN) & (fast["ci_low"] > 0)).all())
    return word(bool(refuted), bool(supported))


# --------------------------------------------------------------------------- the effects, from the log

def pick(log: pd.DataFrame, learner: str, trained: float, tested: float | None = None, after: bool = True):
    """The rounds of `learner`'s tables trained at `trained` (or zero tables), tested at `tested`
    (default: `trained`)."""
    tested = trained if tested is None else tested
    return log[(log["learner"] == learner) & ((log["trained"] - trained).abs() < EPS)
               & ((log["tested"] - tested).abs() < EPS) & (log["after"] == after)]


def rates(log: pd.DataFrame) -> list[float]:
    """The rates of the log's same-rate tests, ascending."""
    return sorted(set(log.loc[log["trained"] == log["tested"], "trained"]))


def c1_table(log: pd.DataFrame, single: str = "single") -> pd.DataFrame:
    """C1 (single-agent Q improves with training) at each rate, by `judge_claim` on steps."""
    return pd.DataFrame([{"rate": r, **judge_claim("single improves", {
        "single before": pick(log, single, r, after=False), "single after": pick(log, single, r)})}
        for r in rates(log)])


def c3_table(log: pd.DataFrame, readings=("R1", "R2", "R3"), single: str = "single") -> pd.DataFrame:
    """C3 (single-agent Q better than Team Q after training) per reading and rate, on steps, with
    the abstract's word there (`judge_abstract`)."""
    rows = []
    for r in rates(log):
        for reading in readings:
            j = judge_claim("single better", {"single after": pick(log, single, r),
                                              "team after": pick(log, reading, r)})
            rows.append({"reading": reading, "rate": r, **j, "abstract": judge_abstract(j["verdict"])})
    return pd.DataFrame(rows)


def levels_table(log: pd.DataFrame) -> pd.DataFrame:
    """Success per (learner, trained, tested, after) of a study log: the mean over (seed, map)
    cells with its seeds × maps interval (`verdict_v2.summarise_crossed`), and the mean steps."""
    log = log.assign(success=log["success"].astype(float), steps=log["steps"].astype(float))
    return summarise_crossed(log, ("success", "steps"), by=("learner", "trained", "tested", "after"))


def success_levels(log: pd.DataFrame, names) -> pd.DataFrame:
    """Trained success per learner and rate (same-rate tests): the mean over (seed, map) cells and
    its seeds × maps interval."""
    rows = []
    for learner in names:
        for r in rates(log):
            est, lo, hi = level(pick(log, learner, r), "success")
            rows.append({"learner": learner, "rate": r, "success": est, "success_low": lo, "success_high": hi})
    return pd.DataFrame(rows)


def _diff(a: pd.DataFrame, b: pd.DataFrame, paired: bool = False) -> dict:
    """Success of a minus success of b, with its interval."""
    e = paired_effect(b, a, "success") if paired else unpaired_effect(a, b, "success")
    return {k: e[k] for k in ("estimate", "ci_low", "ci_high")}


def drift_table(log: pd.DataFrame, learner: str = "R2") -> pd.DataFrame:
    """`learner`'s trained success at each rate > 0 minus its static success."""
    return pd.DataFrame([{"learner": learner, "rate": r, **_diff(pick(log, learner, r), pick(log, learner, 0.0))}
                         for r in rates(log) if r > 0])


def transfer_table(log: pd.DataFrame, names) -> pd.DataFrame:
    """Per learner and rate > 0, both directions of transfer (success difference, interval):
    "static tables at λ" (static tables tested at λ minus λ's tables at λ) and "λ tables in the
    static world" (λ's tables tested at 0 minus the static tables at 0)."""
    rows = []
    for learner in names:
        for r in rates(log):
            if r == 0:
                continue
            rows.append({"learner": learner, "rate": r, "direction": "static tables at λ",
                         **_diff(pick(log, learner, 0.0, r), pick(log, learner, r, r))})
            rows.append({"learner": learner, "rate": r, "direction": "λ tables in the static world",
                         **_diff(pick(log, learner, r, 0.0), pick(log, learner, 0.0, 0.0))})
    return pd.DataFrame(rows)


def order_table(log: pd.DataFrame, first: str, second: str) -> pd.DataFrame:
    """Per rate, `first`'s trained success minus `second`'s."""
    return pd.DataFrame([{"rate": r, "first": first, "second": second,
                          **_diff(pick(log, first, r), pick(log, second, r))} for r in rates(log)])


def gains_table(log: pd.DataFrame, names) -> pd.DataFrame:
    """Per learner and rate, the trained success and its gain over zero tables (paired by seed)."""
    rows = []
    for learner in names:
        for r in rates(log):
            after = pick(log, learner, r)
            rows.append({"learner": learner, "rate": r, "success": level(after, "success")[0],
                         **_diff(after, pick(log, learner, r, after=False), paired=True)})
    return pd.DataFrame(rows)


PREDICTIONS = {
    1: "Training helps in the dynamic world (single-agent Q's C1)",
    2: "Team Q as in the static world (R1, R3 fail; R2 within 0.1 of static)",
    3: "The paper's comparison (C3) keeps its static outcome per reading",
    4: "Tables transfer between the static and the dynamic world (within 0.1)",
    5: "The contest's best two keep their order",
    6: "Learning teams cope (single-agent Q and the contest's best)",
}
"""The six registered predictions, in short."""


def predictions(log: pd.DataFrame, max_steps: int, best: tuple[str, str], single: str = "single") -> pd.DataFrame:
    """The six predictions judged on a `dynamic.run` log (paper part): one row each with its
    number, what it says (`PREDICTIONS`) and its outcome word. `best` names the contest's best two
    as the log's learners ("tuned team", "tuned single"), best first; `max_steps` is the test
    rounds' step cap."""
    log = normalise(log, max_steps)
    teams = ("R1", "R2", "R3")
    outcome = {
        1: judge_training_helps(c1_table(log, single)),
        2: judge_team_as_static(success_levels(log, teams), drift_table(log, "R2")),
        3: judge_comparison_kept(c3_table(log, teams, single)),
        4: judge_transfer(transfer_table(log, sorted(set(log["learner"])))),
        5: judge_best_two(order_table(log, *best)),
        6: judge_learning_copes(gains_table(log, (single, best[0]))),
    }
    return pd.DataFrame([{"prediction": k, "says": PREDICTIONS[k], "outcome": outcome[k]} for k in PREDICTIONS])
