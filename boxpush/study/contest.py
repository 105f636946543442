"""The contest of the learners and the SQKF verdict (notebook 09; docs/decisions.md, "The
contest and the SQKF verdict (pre-registered)").

* `sqkf_plan` / `run_sqkf`: SQKF (Wang & de Silva 2010, `learners.sqkf`) at its documented
  defaults, trained 10 seeds x 10,000 rounds and tested on the held-out family with the
  confirmatory protocol (`confirmatory.PROTOCOL`, `confirmatory.ROUNDS_PER_MAP`, learning on
  and off), cached like every other result.
* `sqkf_verdict`: the claim "SQKF performs better than single-agent Q and Team Q" judged as
  version 2 judges C3 (`verdict_v2.judge_claim("single better")`, margin `BETTER_MARGIN`),
  against the confirmatory study's single-agent Q and Team Q under R1 and R2.
"""

from __future__ import annotations

import pandas as pd

from ..config import Config
from ..io.cache import ResultCache, default_cache
from ..io.tablestore import TableStore
from . import confirmatory
from .maps import HELDOUT
from .multiverse import TestUnit, run_plan, unit_schema
from .sweep import Job

SQKF = "sqkf"
"""The label of SQKF's training at its defaults."""
AGAINST = ("single", "R1", "R2")
"""The confirmatory trainings SQKF is compared with (the primary comparisons)."""


def sqkf_job(scale: str = "paper") -> Job:
    """SQKF at its defaults, with the confirmatory study's seeds and rounds at `scale`."""
    s = confirmatory.SCALES[scale]
    return Job("sqkf", s["seeds"], s["rounds"], (), label=SQKF)


def sqkf_plan(scale: str = "paper", family: str = HELDOUT) -> tuple[list[Job], list[TestUnit]]:
    """SQKF's training and its test units on `family`, learning on and off, as the
    confirmatory study tests its trainings."""
    s = confirmatory.SCALES[scale]
    job = sqkf_job(scale)
    units = [TestUnit(job, True, family, confirmatory.PROTOCOL, learn, s["rounds_per_map"], s["maps"])
             for learn in (True, False)]
    return [job], units


def run_sqkf(scale: str = "paper", family: str = HELDOUT, *, base: Config | None = None,
             store: TableStore | None = None, cache: ResultCache | str | None = None, workers: int | None = None,
             scheduler: str | None = None, on_done=None, progress=None) -> pd.DataFrame:
    """SQKF's test log on `family` (``decision`` = "sqkf"), computing what is missing."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    jobs, units = sqkf_plan(scale, family)
    return run_plan(jobs, units, base=base, store=store, cache=cache, workers=workers, scheduler=scheduler,
                    on_done=on_done, progress=progress)


def missing(scale: str = "paper", family: str = HELDOUT, *, base: Config | None = None,
            cache: ResultCache | str | None = None) -> list[TestUnit]:
    """SQKF's test units on `family` not (validly) in the results cache."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    base = base or Config()
    return [u for u in sqkf_plan(scale, family)[1] if not cache.is_valid(u.key(base), unit_schema(u))]


def sqkf_verdict(held: pd.DataFrame, sqkf: pd.DataFrame, max_steps: int, metrics=("steps", "success"),
                 against=AGAINST) -> pd.DataFrame:
    """The SQKF claim against each of `against` (trainings of the confirmatory log `held`),
    with learning on and off: one row per (against, learn, metric) with the effect (SQKF
    minus the other, positive = SQKF better), its seeds x maps interval, the margin and the
    version-2 outcome (`verdict_v2.judge_claim("single better")`)."""
    from .verdict import normalise
    from .verdict_v2 import judge_claim

    held, sqkf = normalise(held, max_steps), normalise(sqkf, max_steps)
    rows = []
    for learn in (True, False):
        mine = sqkf[(sqkf["learn"] == learn) & sqkf["after"]]
        for other in against:
            theirs = held[(held["decision"] == other) & (held["learn"] == learn) & held["after"]]
            if not len(mine) or not len(theirs):
                continue
            for metric in metrics:
                r = judge_claim("single better", {"single after": mine, "team after": theirs}, metric)
                rows.append({"claim": "SQKF better", "against": other, "learn": learn, **r})
    return pd.DataFrame(rows)
