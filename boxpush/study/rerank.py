"""The contest again (docs/decisions.md, "The second referee round", "The contest, again"):
the registered ranking rule (`contest.best_learner`, unchanged) applied under every test
mode, and the four best learners trained at 20 seeds.

* `rankings`: `contest.best_learner` on the held-out family under each test mode a contest
  log holds (`judge.tables.TEST_MODES`: learning on; learning off, exploring as in training;
  frozen-greedy once its units exist, `frozen_greedy_plan`).
* `TOP_FOUR`, `more_seeds_plan`, `twenty_seeds`: the four best learners of the learning-on
  ranking, trained again with seeds 10–19 at their tuned settings (the committed 0–9 and 10
  more: seeds are independent, so 0–9 are the contest's own) and ranked by the same rule.
* `plan`, `run`, `missing`, `STUDY`: both parts as the companion's "contest again" study,
  planned under results version 2 only; `full_contest` joins the frozen-greedy rounds to
  the contest's log.

Disclosed beside the contest (`DISCLOSURE`): Team Q's default GLIE power was chosen on
version-1 results, before the contest.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..config import Config
from ..engine import RESULTS_VERSION
from ..io.cache import ResultCache, default_cache
from ..io.tablestore import TableStore
from ..judge.stats import cell_means
from ..judge.tables import TEST_MODES, in_mode
from . import confirmatory, contest
from .declaration import Study
from .maps import HELDOUT
from .multiverse import FROZEN_GREEDY, TestUnit, run_plan, unit_schema
from .runner import describe_piece
from .sweep import Job

DISCLOSURE = ("Team Q's default GLIE power p = 1/3 was chosen on version-1 multiverse results (docs/decisions.md, "
              "decision 4), before the contest.")
"""The disclosure registered to stand beside the contest."""

TOP_FOUR = ("hysteretic", "team", "single", "sqkf")
"""The four learners with the highest held-out success in results version 2's learning-on contest, best first,
as `top(contest.run_contest("paper"))` gives them from the cached contest (a test checks the
two agree); written down so the 20-seed plan does not depend on what the cache holds."""

MORE_SEEDS = {"paper": tuple(range(10, 20)), "quick": (3, 4)}
"""Per scale, the seeds added to the contest's (paper: 0–9 and these, 20 in all)."""



def means(log: pd.DataFrame, mode: str = "learning on", family: str = HELDOUT) -> pd.Series:
    """Each learner's mean success over its (seed, map) cells on `family` under `mode` (the
    quantity `contest.best_learner` ranks by), highest first."""
    d = in_mode(log[log["family"] == family], mode)
    out = {a.removeprefix("tuned "): float(np.nanmean(cell_means(g.assign(s=g["success"].astype(float)), "s")))
           for a, g in d.groupby("decision", sort=False)}
    return pd.Series(out, name="success").sort_values(ascending=False, kind="stable")


def top(log: pd.DataFrame, n: int = 4) -> tuple[str, ...]:
    """The `n` learners with the highest held-out success with learning on, best first."""
    return tuple(means(log).index[:n])


def rankings(log: pd.DataFrame, max_steps: int, family: str = HELDOUT) -> pd.DataFrame:
    """`contest.best_learner` on `family` under every test mode `log` holds (column ``test``):
    the best learner by mean success and its success gain against each other learner."""
    parts = []
    for mode in TEST_MODES:
        if len(in_mode(log[log["family"] == family], mode)):
            parts.append(contest.best_learner(log, max_steps, family, mode).assign(test=mode))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def more_seeds_plan(scale: str = "paper", learners=TOP_FOUR) -> tuple[list[Job], list[TestUnit]]:
    """The four best learners at their tuned settings (`contest.TUNED`), trained with the seeds of
    `MORE_SEEDS` as the contest trains (label "tuned LEARNER"), tested on the held-out family as
    the contest tests, learning on and off."""
    s = confirmatory.SCALES[scale]
    jobs = [Job(a, MORE_SEEDS[scale], s["rounds"], contest.overrides(contest.TUNED[a]), label=contest.tuned_label(a))
            for a in learners]
    units = [TestUnit(j, True, HELDOUT, confirmatory.PROTOCOL, learn, s["rounds_per_map"], s["maps"])
             for j in jobs for learn in (True, False)]
    return jobs, units


def frozen_greedy_plan(scale: str = "paper", learners=contest.LEARNERS) -> tuple[list[Job], list[TestUnit]]:
    """Every tuned learner's contest tables tested on the held-out family with the frozen-greedy
    protocol (`multiverse.FROZEN_GREEDY`)."""
    s = confirmatory.SCALES[scale]
    jobs = [contest.contest_job(a, scale) for a in learners]
    return jobs, [TestUnit(j, True, HELDOUT, FROZEN_GREEDY, False, s["rounds_per_map"], s["maps"]) for j in jobs]


def plan(scale: str = "paper", version: int = RESULTS_VERSION) -> tuple[list[Job], list[TestUnit]]:
    """The contest's second-round pieces, registered for results version 2 on (nothing under
    version 1, whose cache stays as it was): every tuned learner frozen-greedy
    (`frozen_greedy_plan`, the contest's own tables), then the four best at seeds 10-19
    (`more_seeds_plan`)."""
    if version < confirmatory.SECOND_ROUND:
        return [], []
    (greedy_jobs, greedy_units), (more_jobs, more_units) = frozen_greedy_plan(scale), more_seeds_plan(scale)
    return greedy_jobs + more_jobs, greedy_units + more_units


def run(scale: str = "paper", *, base: Config | None = None, store: TableStore | None = None,
        cache: ResultCache | str | None = None, workers: int | None = None, **run_kw) -> pd.DataFrame:
    """The test log of `plan` (frozen-greedy rounds of the contest's tables, and the added
    seeds' rounds), computing what is missing (`multiverse.run_plan`); empty under results
    version 1, which plans none."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    jobs, units = plan(scale)
    if not units:
        return pd.DataFrame()
    return run_plan(jobs, units, base=base, store=store, cache=cache, workers=workers, **run_kw)


def missing(scale: str = "paper", cache: ResultCache | str | None = None, base: Config | None = None) -> list[str]:
    """`plan`'s test units not (validly) in the results cache, one line each."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    base = base or Config()
    return [f"the contest's second-round {describe_piece(('test', u))} unit" for u in plan(scale)[1]
            if not cache.is_valid(u.key(base), unit_schema(u, base))]


def full_contest(contest_log: pd.DataFrame, again: pd.DataFrame) -> pd.DataFrame:
    """The contest's log with the frozen-greedy rounds of its own tables (`run`'s log, the
    added seeds left out): what `rankings` and `contest.contest_table` read under every mode."""
    if not len(again):
        return contest_log
    seeds = set(contest_log["seed"])
    return pd.concat([contest_log, again[(again["protocol"] == FROZEN_GREEDY) & again["seed"].isin(seeds)]],
                     ignore_index=True)


STUDY = Study("contest again", confirmatory.SCALES, run, lambda scale, cache: missing(scale, cache),
              lambda scale, base=None, cache=None: {"contest again": plan(scale)}, run, what="contest again")
"""The contest's second round (docs/decisions.md, "The contest, again"): frozen-greedy rounds
and 20 seeds for the four best; results version 2 only."""


def twenty_seeds(contest_log: pd.DataFrame, more: pd.DataFrame, max_steps: int, learners=TOP_FOUR) -> pd.DataFrame:
    """The registered ranking rule on the held-out family over the contest's seeds and the added
    ones together, for `learners`, under each test mode (`rankings`): the restart protocol's
    modes, which the added seeds are tested under (`more` may hold `run`'s whole log)."""
    labels = {contest.tuned_label(a) for a in learners}
    if not len(more):
        return pd.DataFrame()
    more = more[~more["seed"].isin(set(contest_log["seed"])) & (more["protocol"] != FROZEN_GREEDY)]
    both = pd.concat([contest_log[contest_log["family"] == HELDOUT], more], ignore_index=True)
    return rankings(both[both["decision"].isin(labels)], max_steps)
