"""The results the answer quotes (`boxpush.study.answer`), read from the results cache, and the
one function per kind of number that writes them (`percent`, `effect`, `interval`, `share`,
`count`, `power`, `megabytes`, `multiple`): each number is rounded once, half up, from its shortest decimal form."""

from __future__ import annotations

from dataclasses import dataclass, field
from decimal import ROUND_HALF_UP, Decimal

import pandas as pd

from ..config import Config
from ..io.cache import ResultCache, default_cache

# --------------------------------------------------------------------------- formatting, once


def _rounded(x: float, places: str) -> Decimal:
    """`x` rounded half up at `places` from its shortest decimal form (0.6045 -> 0.605, not 0.604)."""
    return Decimal(repr(float(x))).quantize(Decimal(places), rounding=ROUND_HALF_UP)


def percent(x: float) -> str:
    """A success rate (a fraction) as a percentage with one decimal: 0.6045 -> '60.5%'."""
    return f"{_rounded(100 * x, '0.1')}%"


def _signed(x: float, places: str) -> str:
    d = _rounded(x, places)
    return f"{'−' if d.is_signed() and x != 0 else '+'}{abs(d)}"  # −0.000: negative below the last place


def effect(x: float) -> str:
    """An effect (a share of the step cap, or a gain in success) signed, three decimals: '+0.428'."""
    return _signed(x, "0.001")


def multiple(x: float) -> str:
    """A shift in units of a scale, signed, two decimals: '−1.98'."""
    return _signed(x, "0.01")


def interval(low: float, high: float, fmt=None) -> str:
    """A 95% interval in brackets, each end written by `fmt` (default `effect`)."""
    fmt = fmt or effect
    return f"[{fmt(low)}, {fmt(high)}]"


def share(x: float) -> str:
    """A level as a share of the step cap, three decimals, unsigned: '1.000'."""
    return str(_rounded(x, "0.001"))


def count(x: float) -> str:
    """A count or a mean number of steps, whole, with thousands separators: '2,988'."""
    return f"{int(_rounded(x, '1')):,}"


def megabytes(x: float) -> str:
    """A size in MB, one decimal: 2.25 -> '2.3'."""
    return str(_rounded(x, "0.1"))


def power(p: float) -> str:
    """A GLIE power as the fraction it was registered as: 1/6, not 0.166667."""
    from fractions import Fraction

    f = Fraction(p).limit_denominator(12)
    return str(f.numerator) if f.denominator == 1 else f"{f.numerator}/{f.denominator}"


# --------------------------------------------------------------------------- the results


SHIPPED_TEAM = ("R1", "R3", "R2", "R1 remedy", "R3 remedy")
"""The confirmatory Team Q trainings whose tables `data/pretrained` ships (R2's remedy is not)."""


class MissingResults(Exception):
    """A result the answer quotes is not in the results cache."""


@dataclass(frozen=True)
class Results:
    """What the answer quotes, read from the cache: the co-primary table with its Bonferroni
    column (`coprimary`, `judge.secondary.with_multiplicity`), the success level of every
    (training, trained or zero tables, learning) of the confirmatory study and of SQKF at its
    defaults (`levels`), the confirmatory test
    log (`test`), the mechanism's outcomes (`why`), single-agent Q's non-greedy rate (`noise`),
    the contest's table (`contest`) and its ranking (`ranking`); and for docs/findings.md the
    secondary analyses (`secondary`), the ranking per test mode (`rankings`) and with 20 seeds
    for the four best (`twenty`, `rerank.twenty_seeds`; empty under results version 1), the SQKF verdict
    (`sqkf`), the tuning table (`tuning`), the mechanism's paper-scale points (`points`), the
    Fig. 6-7 pattern's shares (`pattern`), the analyses of its tables (`derived`), the
    joint coverage of the shipped Team Q tables (`coverage`, `mechanism.joint_coverage`), the
    version-1 multiverse's test log (`multiverse`) with its worlds judged by version 1's rules
    (`judged_v1`, `multiverse.verdicts`) and by version 2's (`grid`, `judge.tables.judge_grid`;
    identical worlds merged: `board`), Lenient Q's diagnosis (`lenient`,
    `lenient.lenient_falls`), what the confirmatory trainings' records hold (`trainings`,
    from the function of that name), the logs of the sensitivity study's trainings it quotes
    (`sensitivity`: `quoted_sweeps`, `sweep.collect`) and notebook 09's learners at their
    defaults after training (`beyond`, `beyond.after_training`)."""

    coprimary: pd.DataFrame
    levels: pd.DataFrame
    test: pd.DataFrame
    why: pd.DataFrame
    noise: float
    contest: pd.DataFrame
    ranking: pd.DataFrame
    secondary: pd.DataFrame = field(default_factory=pd.DataFrame)
    rankings: pd.DataFrame = field(default_factory=pd.DataFrame)
    twenty: pd.DataFrame = field(default_factory=pd.DataFrame)
    sqkf: pd.DataFrame = field(default_factory=pd.DataFrame)
    tuning: pd.DataFrame = field(default_factory=pd.DataFrame)
    points: pd.DataFrame = field(default_factory=pd.DataFrame)
    pattern: pd.DataFrame = field(default_factory=pd.DataFrame)
    derived: dict = field(default_factory=dict)
    coverage: pd.DataFrame = field(default_factory=pd.DataFrame)
    multiverse: pd.DataFrame = field(default_factory=pd.DataFrame)
    judged_v1: pd.DataFrame = field(default_factory=pd.DataFrame)
    grid: pd.DataFrame = field(default_factory=pd.DataFrame)
    board: pd.DataFrame = field(default_factory=pd.DataFrame)
    lenient: pd.DataFrame = field(default_factory=pd.DataFrame)
    trainings: pd.DataFrame = field(default_factory=pd.DataFrame)
    sensitivity: dict = field(default_factory=dict)
    beyond: pd.DataFrame = field(default_factory=pd.DataFrame)

    def claim(self, claim: str, reading: str = "", test: str = "learning on") -> pd.Series:
        """The co-primary row of `claim` ("single improves", "team flat", "single better",
        "team improves") under `reading` in the test mode `test` (`judge.tables.TEST_MODES`)."""
        t = self.coprimary
        rows = t[(t["claim"] == claim) & (t["reading"] == reading) & (t["test"] == test) & t["co_primary"]
                 & (t["metric"] != "success")]
        return rows.iloc[0]

    def success(self, training: str, after: bool = True, test: str = "learning on") -> float:
        """Mean success over the (seed, map) cells of a confirmatory training's test rounds in
        the test mode `test`."""
        t = self.levels
        return float(t[(t["decision"] == training) & (t["after"] == after) & (t["test"] == test)]["success"].iloc[0])

    def modes(self) -> list[str]:
        """The test modes the co-primary table holds (`judge.tables.TEST_MODES` order)."""
        from ..judge.tables import modes_held

        return modes_held(self.coprimary)

    def mechanism(self, training: str) -> pd.Series:
        """The mechanism study's outcome row of `training` (`mechanism.outcomes`)."""
        return self.why.set_index("training").loc[training]


SENSITIVITY_QUOTED = (("baseline", "single"), ("tau never restarts", "single"), ("GLIE c/n(s) (p = 1)", "team"))
"""The sensitivity study's (decision, learner) trainings docs/findings.md quotes."""


def quoted_sweeps(scale: str = "paper") -> dict:
    """The sweep jobs whose logs the answer reads: the sensitivity study's trainings of
    `SENSITIVITY_QUOTED` and every job of notebook 09's learners at their defaults."""
    from .experiments import beyond_jobs, sensitivity_jobs

    return {"sensitivity": [j for j in sensitivity_jobs(scale) if (j.label, j.algo) in SENSITIVITY_QUOTED],
            "beyond": beyond_jobs(scale)}


def trainings(scale: str = "paper", cache: ResultCache | None = None) -> pd.DataFrame:
    """Per confirmatory training (`confirmatory.TRAININGS`) what its records hold: seeds and
    rounds, the simulated steps of its training log in the results cache and the share of its
    training rounds that end at the step cap, and the bytes of its shipped tables
    (``data/pretrained``; 0 where it is not shipped). A training whose log the cache lacks
    is left out (`missing` names it)."""
    from ..io.shipped import PRETRAINED_DIR, file_name
    from .confirmatory import TRAININGS, training_job
    from .sweep import train_key, train_schema

    cache = cache or ResultCache(default_cache(scale))
    rows = []
    for label in TRAININGS:
        job = training_job(label, scale)
        got = cache.get(train_key(job), train_schema(job))
        if got is None:
            continue
        log, shipped = got["train"], PRETRAINED_DIR / file_name(label)
        rows.append({"training": label, "seeds": len(job.seeds), "rounds": job.rounds,
                     "steps": int(log["steps"].sum()), "at cap": float((log["steps"] >= job.config().max_steps).mean()),
                     "shipped bytes": shipped.stat().st_size if scale == "paper" and shipped.exists() else 0})
    return pd.DataFrame(rows)


def missing(scale: str = "paper", cache: ResultCache | str | None = None) -> list[str]:
    """The results the answer quotes that are not in the cache, one line each."""
    from . import confirmatory, contest, lenient, multiverse, rerank, why
    from .multiverse import describe_piece
    from .sweep import uncached

    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    gaps = [f"the confirmatory {describe_piece(('test', u))} unit" for u in confirmatory.missing(scale, cache=cache)]
    gaps += [f"the mechanism study's {g}" for g in why.missing(scale, cache=cache)]
    gaps += [f"the contest's {describe_piece(('test', u))} unit" for u in contest.contest_missing(scale, cache=cache)]
    gaps += [f"the SQKF verdict's {describe_piece(('test', u))} unit" for u in contest.missing(scale, cache=cache)]
    gaps += [f"the contest's tuning trial {u.job.label!r}" for u in contest.tuning_missing(scale, cache=cache)]
    gaps += rerank.missing(scale, cache)
    gaps += multiverse.STUDY.missing(scale, cache) + lenient.DIAGNOSIS.missing(scale, cache)
    gaps += [f"the sweep job {j.algo} {j.label or 'study'}" for j in uncached(
        [j for jobs in quoted_sweeps(scale).values() for j in jobs], cache=cache)]
    recorded = set(trainings(scale, cache).get("training", ()))
    gaps += [f"the confirmatory training log {t!r}" for t in confirmatory.TRAININGS if t not in recorded]
    return gaps


def load(scale: str = "paper", cache: ResultCache | str | None = None) -> Results:
    """Every result the answer quotes, from the cache; `MissingResults` (naming the first gap)
    when one is missing. Computes nothing."""
    from ..judge import secondary
    from ..judge import tables as T
    from ..judge.verdict_v2 import summarise_crossed
    from . import beyond, confirmatory, contest, lenient, mechanism, multiverse, rerank, why
    from .maps import HELDOUT
    from .pretrained import pretrained
    from .sweep import collect

    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    gaps = missing(scale, cache)
    noise = why.measured_noise(cache=cache, scale=scale, cached_only=True)
    if noise is None:
        gaps.append("the mechanism study's probe of single-agent Q's non-greedy actions")
    if gaps:
        raise MissingResults(f"{len(gaps)} result(s) the answer quotes are not in {cache.folder}, e.g. {gaps[0]}")
    max_steps = Config().max_steps
    test = confirmatory.run(scale, cache=cache, workers=0)
    sqkf_log = contest.run_sqkf(scale, cache=cache, workers=0)
    both = T.with_mode(pd.concat([test, sqkf_log], ignore_index=True))
    levels = summarise_crossed(both.assign(success=both["success"].astype(float)), ("success",),
                               by=("decision", "after", "test"))
    contest_log = contest.run_contest(scale, cache=cache, workers=0)
    again = rerank.run(scale, cache=cache, workers=0)  # nothing under results version 1
    played = rerank.full_contest(contest_log, again)
    held = played[played["family"] == HELDOUT]
    sqkf = pd.concat([contest.sqkf_verdict(test, sqkf_log, max_steps).assign(setting="defaults"),
                      contest.sqkf_verdict(held, held[held["decision"] == "tuned sqkf"], max_steps,
                                           against=("tuned single", "tuned team")).assign(setting="tuned")],
                     ignore_index=True)
    exploratory, sweeps = multiverse.run_multiverse(scale, cache=cache, workers=0), quoted_sweeps(scale)
    grid = T.judge_grid(exploratory, max_steps, decisions=multiverse.DECISIONS)
    return Results(coprimary=secondary.with_multiplicity(test, max_steps), levels=levels, test=test,
                   why=mechanism.outcomes(why.run(scale, cache=cache, workers=0)), noise=noise,
                   contest=contest.contest_table(played), ranking=contest.best_learner(played, max_steps),
                   secondary=secondary.secondary(test, max_steps), rankings=rerank.rankings(played, max_steps),
                   twenty=rerank.twenty_seeds(contest_log, again, max_steps),
                   multiverse=exploratory, judged_v1=multiverse.verdicts(exploratory), grid=grid,
                   board=T.distinct_worlds(grid), lenient=lenient.lenient_falls(lenient.run_lenient_diagnosis(
                       scale, cache=cache)), trainings=trainings(scale, cache),
                   sensitivity=collect(sweeps["sensitivity"], cache=cache),
                   beyond=beyond.after_training(collect(sweeps["beyond"], cache=cache)["test"]),
                   sqkf=sqkf, tuning=contest.tuning_table(contest.run_tuning(scale, cache=cache, workers=0)),
                   points=mechanism.outcomes(why.run_paper_points(scale, cache=cache, workers=0)),
                   pattern=mechanism.pattern_share(test), derived=why.derived(scale, cache=cache, needed=False),
                   coverage=pd.concat([mechanism.joint_coverage(pretrained("team", d, scale=scale, cache=cache), d)
                                       for d in SHIPPED_TEAM], ignore_index=True))
