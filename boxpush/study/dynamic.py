"""The dynamic world's study (notebook 11; docs/decisions.md, "The dynamic world: its process and
predictions (registered before its results)"): obstacles that occur and disappear during a
round (`engine.dynamic`, hazard λ = `Config.obstacle_turnover`), the paper's Sec. IV world.

Trainings (`sweep.Job`) and test units (`multiverse.TestUnit`), computed through
`multiverse.run_plan`, every training kept in the table store and every unit in the results
cache as it completes, so a stopped run resumes where it stopped:

* learners (`learners`): the co-primary trainings of the confirmatory study (single-agent Q;
  Team Q under the readings R1, R2, R3: `confirmatory.TRAININGS`) and the contest's best two
  tuned learners (`best_two`, a lookup: the two highest of version 2's learning-on contest on
  the held-out family once its results are in the cache; until then, and under results
  version 1, the pair registered with the predictions, `VERSION1_BEST_TWO`: tuned Team Q,
  then tuned single-agent Q);
* each trained at every rate of `RATES` (λ = 0, 1/2,000, 1/500, 1/100, as registered) and
  tested at the same rate on the ``dynamic`` family (`maps.DYNAMIC`, held-out-like random
  11-obstacle maps from their own committed seed), with zero tables at the same rate beside
  it (the "before"); training at λ = 0 is the confirmatory study's (or the contest's) own
  job, so the static tables are shared with it;
* transfer (`transfer_units`): the static tables tested at each λ > 0, and each λ's tables
  tested in the static world (λ = 0), a unit whose test config differs from its training's
  (`DynamicUnit`);
* every test with the confirmatory protocol (τ restarting, Team Q's GLIE from the saved
  visits) and learning on (the registered predictions' protocol).

Scales (declared, `SCALES`): "paper" is the paper's, 10 seeds x 10,000 training rounds, 5
test rounds per map and seed on the 20 maps of the family (100 per seed and condition);
beside it the reduced sweep (`SWEEP`, its own phase): the co-primary learners at the finer
rates `SWEEP_RATES`, 3 seeds x 2,000 rounds, 2 test rounds per map, same-rate tests only.
"quick" (``BOXPUSH_SCALE=quick``, tests and nbval): 2 seeds x 2 rounds of at most 200 steps,
one round on two maps (a blocked and an open one) at every registered rate, the sweep on one
seed at two rates.

The registered predictions are judged by `boxpush.judge.dynamic` on `run`'s log.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import pandas as pd

from ..config import Config
from ..engine import RESULTS_VERSION
from ..io.cache import ResultCache, default_cache
from ..io.tablestore import TableStore
from . import confirmatory, contest
from .declaration import Study, scale_of
from .maps import DYNAMIC, HELDOUT
from .multiverse import TestUnit, run_plan, unit_schema
from .runner import describe_piece
from .sweep import Job

RATES = (0.0, 1 / 2000, 1 / 500, 1 / 100)
"""The registered rates λ (per push): static, and mean obstacle lifetimes of 2,000, 500 and 100."""
SWEEP_RATES = (0.0, 1 / 4000, 1 / 2000, 1 / 1000, 1 / 500, 1 / 250, 1 / 100, 1 / 50)
"""The reduced sweep's rates: the registered ones and one on each side of each (exploratory)."""
FAMILY = DYNAMIC
"""The test family of every unit."""
PROTOCOL = confirmatory.PROTOCOL
"""The test protocol (τ restarting; Team Q's GLIE from the saved visits)."""
LEARN = True
"""Learning on in the test rounds, as the predictions were registered."""
COPRIMARY = ("single", "R1", "R2", "R3")
"""The co-primary trainings (`confirmatory.TRAININGS` labels)."""
VERSION1_BEST_TWO = ("team", "single")
"""The contest's best two tuned learners under version 1 (held-out success 89.1% and 85.1%), as
the predictions name them: the lookup's answer while version 2's contest is not in the cache."""

SCALES = {
    "paper": {"seeds": tuple(range(10)), "rounds": 10_000, "rounds_per_map": 5, "maps": None, "overrides": {},
              "sweep": {"seeds": (0, 1, 2), "rounds": 2_000, "rounds_per_map": 2, "rates": SWEEP_RATES}},
    "quick": {"seeds": (0, 1), "rounds": 2, "rounds_per_map": 1, "maps": (0, 1), "overrides": {"max_steps": 200},
              "sweep": {"seeds": (0,), "rounds": 2, "rounds_per_map": 1, "rates": (0.0, 1 / 50)}},
}
"""Per scale: training seeds and rounds, test rounds per map, which maps (None: all 20), Config
overrides of every training and test (quick: rounds of at most 200 steps, so it runs in
seconds), and the reduced sweep's seeds, rounds, test rounds per map and rates (quick: the
static world and the fastest rate only)."""


def rate_text(rate: float) -> str:
    """A rate as the fraction it was registered as: '0', '1/2000'."""
    f = Fraction(rate).limit_denominator(100_000)
    return str(f.numerator) if f.denominator == 1 else f"{f.numerator}/{f.denominator}"


def tuned(learner: str) -> str:
    """The study's name of a contest learner: "tuned LEARNER" (`contest.tuned_label`)."""
    return contest.tuned_label(learner)


def best_two(scale: str = "paper", cache: ResultCache | str | None = None) -> tuple[str, str]:
    """The contest's best two learners, best first (contest names: "team", "single", ...).

    Under results version 2, once the contest's held-out units with learning on are all in the
    cache: its two highest by mean success over (seed, map) cells (the contest's rule,
    `contest.best_learner`; ties: `contest.LEARNERS` order). Otherwise (version 1, or version 2
    before its contest): `VERSION1_BEST_TWO`, tuned Team Q then tuned single-agent Q."""
    if RESULTS_VERSION < 2:
        return VERSION1_BEST_TWO
    from ..judge.stats import cell_means

    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    units = [u for u in contest.contest_plan(scale, families=(HELDOUT,))[1] if u.learn]
    base = Config()
    if any(not cache.is_valid(u.key(base), unit_schema(u, base)) for u in units):
        return VERSION1_BEST_TWO
    log = run_plan([], units, cache=cache, workers=0)
    means = {d.removeprefix("tuned "): float(np.nanmean(cell_means(g.assign(s=g["success"].astype(float)), "s")))
             for d, g in log.groupby("decision", sort=False)}
    ranked = sorted(means, key=lambda a: (-means[a], contest.LEARNERS.index(a)))
    return ranked[0], ranked[1]


def learners(scale: str = "paper", cache=None) -> tuple[str, ...]:
    """The study's learners: `COPRIMARY`, then the contest's best two ("tuned team", ...)."""
    return (*COPRIMARY, *(tuned(a) for a in best_two(scale, cache)))


def training_job(learner: str, rate: float, scale: str = "paper", *, sweep: bool = False) -> Job:
    """`learner` (a `COPRIMARY` label or "tuned LEARNER") trained at `rate` at `scale` (the reduced
    sweep's seeds and rounds when `sweep`). At rate 0 and paper scale it is the confirmatory
    study's or the contest's job, so its tables are theirs."""
    s = scale_of(SCALES, scale)
    part = s["sweep"] if sweep else s
    if learner in COPRIMARY:
        algo, over, _ = confirmatory.TRAININGS[learner]
    elif learner.startswith("tuned ") and learner.removeprefix("tuned ") in contest.TUNED:
        algo = learner.removeprefix("tuned ")
        over = contest.TUNED[algo]
    else:
        raise ValueError(f"learner {learner!r} is unknown: choose one of {list(COPRIMARY)} or 'tuned LEARNER' "
                         f"with LEARNER one of {list(contest.TUNED)}")
    over = {**over, **s["overrides"], **({"obstacle_turnover": rate} if rate else {})}
    return Job(algo, part["seeds"], part["rounds"], tuple(sorted(over.items())), label=label(learner, rate, rate))


def label(learner: str, trained: float, tested: float) -> str:
    """The decision label of a unit: "R2 trained 1/500 tested 0"."""
    return f"{learner} trained {rate_text(trained)} tested {rate_text(tested)}"


@dataclass(frozen=True)
class DynamicUnit(TestUnit):
    """A test unit whose rounds run at another rate than its tables were trained at."""

    tested_at: float = 0.0

    __test__ = False

    def test_config(self, base: Config | None = None) -> Config:
        """The training's config at the test rate."""
        return self.job.config(base).replace(obstacle_turnover=self.tested_at)


def same_rate_units(job: Job, scale: str, *, sweep: bool = False) -> list[TestUnit]:
    """`job`'s tables and zero tables, tested at the rate they were trained at."""
    s = scale_of(SCALES, scale)
    per_map = (s["sweep"] if sweep else s)["rounds_per_map"]
    return [TestUnit(job, after, FAMILY, PROTOCOL, LEARN, per_map, s["maps"]) for after in (True, False)]


def transfer_units(learner: str, rate: float, scale: str = "paper") -> list[DynamicUnit]:
    """The transfer pair at `rate` > 0: the static tables tested at `rate`, and `rate`'s tables
    tested at rate 0 (each unit's job relabelled with what it was trained and tested at)."""
    s = scale_of(SCALES, scale)
    static, moving = training_job(learner, 0.0, scale), training_job(learner, rate, scale)
    return [DynamicUnit(dataclasses.replace(static, label=label(learner, 0.0, rate)), True, FAMILY, PROTOCOL, LEARN,
                        s["rounds_per_map"], s["maps"], tested_at=rate),
            DynamicUnit(dataclasses.replace(moving, label=label(learner, rate, 0.0)), True, FAMILY, PROTOCOL, LEARN,
                        s["rounds_per_map"], s["maps"], tested_at=0.0)]


def plan(scale: str = "paper", *, cache=None, names: Sequence[str] | None = None) -> tuple[list[Job], list[TestUnit]]:
    """The paper-scale part: every learner (or those `names`) at every rate of `RATES` (static
    first), its same-rate units and, at each rate > 0, its transfer pair."""
    names = list(names or learners(scale, cache))
    jobs, units = [], []
    for rate in RATES:
        for learner in names:
            job = training_job(learner, rate, scale)
            jobs.append(job)
            units += same_rate_units(job, scale)
            if rate:
                units += transfer_units(learner, rate, scale)
    return jobs, units


def sweep_plan(scale: str = "paper", *, names: Sequence[str] = COPRIMARY) -> tuple[list[Job], list[TestUnit]]:
    """The reduced sweep: the co-primary learners at every rate of its scale (paper: `SWEEP_RATES`),
    same-rate units."""
    rates = scale_of(SCALES, scale)["sweep"]["rates"]
    jobs = [training_job(learner, rate, scale, sweep=True) for rate in rates for learner in names]
    return jobs, [u for j in jobs for u in same_rate_units(j, scale, sweep=True)]


def _cache(cache, scale: str) -> ResultCache:
    return cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))


def with_rates(log: pd.DataFrame, part: str) -> pd.DataFrame:
    """A `run_plan` log with the study's columns: part ("paper" or "sweep"), learner, trained and
    tested (rates), parsed from each unit's label (`label`)."""
    parsed = log["decision"].str.extract(r"^(?P<learner>.+) trained (?P<trained>\S+) tested (?P<tested>\S+)$")
    to_rate = {t: float(Fraction(t)) for t in set(parsed["trained"]) | set(parsed["tested"])}
    return log.assign(part=part, learner=parsed["learner"], trained=parsed["trained"].map(to_rate),
                      tested=parsed["tested"].map(to_rate))


def run(scale: str = "paper", part: str = "paper", *, base: Config | None = None, store: TableStore | None = None,
        cache: ResultCache | str | None = None, workers: int | None = None, scheduler: str | None = None,
        on_done=None, progress=None) -> pd.DataFrame:
    """The study's test log at `scale`, its `part` ("paper": `plan`; "sweep": `sweep_plan`),
    computing what is missing: one row per round with the unit's decision, algo, family,
    protocol, learn, after, map, seed, round, steps, success, final_distance, contact_steps,
    start_distance, and part, learner, trained, tested (`with_rates`)."""
    cache = _cache(cache, scale)
    jobs, units = plan(scale, cache=cache) if part == "paper" else sweep_plan(scale)
    log = run_plan(jobs, units, base=base, store=store, cache=cache, workers=workers, scheduler=scheduler,
                   on_done=on_done, progress=progress)
    return with_rates(log, part)


def missing(scale: str = "paper", part: str = "paper", *, base: Config | None = None,
            cache: ResultCache | str | None = None) -> list[TestUnit]:
    """The test units of `part` at `scale` not (validly) in the results cache."""
    cache, base = _cache(cache, scale), base or Config()
    units = (plan(scale, cache=cache) if part == "paper" else sweep_plan(scale))[1]
    return [u for u in units if not cache.is_valid(u.key(base), unit_schema(u, base))]


def _study(part: str, name: str) -> Study:
    def compute(scale, *, cache=None, **kw):
        return run(scale, part, cache=cache, **kw)

    def gaps(scale, cache):
        return [f"the {name} {describe_piece(('test', u))} unit" for u in missing(scale, part, cache=cache)]

    def plans(scale, base=None, cache=None):
        return {name: plan(scale, cache=cache) if part == "paper" else sweep_plan(scale)}

    return Study(name, SCALES, compute, gaps, plans, compute, what=name)


STUDY = _study("paper", "dynamic")
"""The dynamic world at the paper's scale: every learner at every registered rate, and transfer."""
SWEEP = _study("sweep", "dynamic sweep")
"""The reduced sweep beside it: the co-primary learners at finer rates."""
