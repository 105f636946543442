"""The contest again (docs/decisions.md, "The second referee round", "The contest, again"):
the registered ranking rule (`contest.best_learner`, unchanged) applied under every test
mode, and the four best learners trained at 20 seeds.

* `rankings`: `contest.best_learner` on the held-out family under each test mode a contest
  log holds (`judge.tables.TEST_MODES`: learning on; learning off, exploring as in training;
  frozen-greedy once its units exist, `frozen_greedy_plan`).
* `TOP_FOUR`, `more_seeds_plan`, `twenty_seeds`: the four best learners of the learning-on
  ranking, trained again with seeds 10–19 at their tuned settings (the committed 0–9 and 10
  more: seeds are independent, so 0–9 are the contest's own) and ranked by the same rule.

Disclosed beside the contest (`DISCLOSURE`): Team Q's default GLIE power was chosen on
version-1 results, before the contest.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..config import Config
from ..io.cache import ResultCache, default_cache
from ..io.tablestore import TableStore
from ..judge.stats import cell_means
from ..judge.tables import TEST_MODES
from . import confirmatory, contest
from .maps import HELDOUT
from .multiverse import PROTOCOLS, TestUnit, run_plan
from .sweep import Job

DISCLOSURE = ("Team Q's default GLIE power p = 1/3 was chosen on version-1 multiverse results (docs/decisions.md, "
              "decision 4), before the contest.")
"""The disclosure registered to stand beside the contest."""

TOP_FOUR = ("team", "single", "sqkf", "hysteretic")
"""The four learners with the highest held-out success in the learning-on contest, best first,
as `top(contest.run_contest("paper"))` gives them from the cached contest (a test checks the
two agree); written down so the 20-seed plan does not depend on what the cache holds."""

MORE_SEEDS = {"paper": tuple(range(10, 20)), "quick": (3, 4)}
"""Per scale, the seeds added to the contest's (paper: 0–9 and these, 20 in all)."""

FROZEN_GREEDY = "frozen-greedy"
"""The protocol of test rounds with learning off entirely (`TEST_MODES`)."""


def _mode(log: pd.DataFrame, mode: str) -> pd.DataFrame:
    """The rows of `log` under the test mode `mode` (`TEST_MODES`)."""
    protocol, learn = TEST_MODES[mode]
    keep = log["learn"] == learn
    if "protocol" in log.columns:
        keep &= log["protocol"] == protocol
    return log[keep]


def means(log: pd.DataFrame, mode: str = "learning on", family: str = HELDOUT) -> pd.Series:
    """Each learner's mean success over its (seed, map) cells on `family` under `mode` (the
    quantity `contest.best_learner` ranks by), highest first."""
    d = _mode(log[log["family"] == family], mode)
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
        d = _mode(log, mode)
        if len(d[d["family"] == family]):
            parts.append(contest.best_learner(d, max_steps, family, TEST_MODES[mode][1]).assign(test=mode))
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
    protocol; ValueError while the protocol is not in `multiverse.PROTOCOLS`."""
    if FROZEN_GREEDY not in PROTOCOLS:
        raise ValueError(f"the {FROZEN_GREEDY!r} protocol does not exist yet: choose one of {list(PROTOCOLS)}")
    s = confirmatory.SCALES[scale]
    jobs = [contest.contest_job(a, scale) for a in learners]
    return jobs, [TestUnit(j, True, HELDOUT, FROZEN_GREEDY, False, s["rounds_per_map"], s["maps"]) for j in jobs]


def run_more_seeds(scale: str = "paper", *, base: Config | None = None, store: TableStore | None = None,
                   cache: ResultCache | str | None = None, workers: int | None = None, **run_kw) -> pd.DataFrame:
    """The test log of `more_seeds_plan`, computing what is missing (`multiverse.run_plan`)."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    return run_plan(*more_seeds_plan(scale), base=base, store=store, cache=cache, workers=workers, **run_kw)


def twenty_seeds(contest_log: pd.DataFrame, more: pd.DataFrame, max_steps: int, learners=TOP_FOUR) -> pd.DataFrame:
    """The registered ranking rule on the held-out family over the contest's seeds and the added
    ones together, for `learners`, under each test mode (`rankings`)."""
    labels = {contest.tuned_label(a) for a in learners}
    both = pd.concat([contest_log[contest_log["family"] == HELDOUT], more], ignore_index=True)
    return rankings(both[both["decision"].isin(labels)], max_steps)
