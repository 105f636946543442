"""The confirmatory study of the verdict's version 2 (docs/decisions.md, "Verdict rules,
version 2 (pre-registered)"): the trainings behind its co-primary comparisons, tested on the
held-out family.

Trainings (`TRAININGS`, one `sweep.Job` each, 10 seeds x 10,000 rounds at paper scale):
single-agent Q as in version 1; Team Q under the three readings of the paper's unstated
exploration schedule, "the GLIE policy" (Sec. III):

* R1: ε = c/n(s) per robot, the textbook GLIE example (Singh et al. 2000);
* R2: ε = c/n(s)^(1/3) per robot, version 1's baseline (GLIE over joint actions);
* R3: ε = c/n(s) drawn once per step for the whole team, which then plays a uniform joint
  action (`Config.team_exploration` = "team"), ε-greedy over joint actions;

and, per reading, the paper's remedy "increase the probability of random actions" (Sec. V)
as the GLIE power halved (R1, R3: p = 1/2; R2: p = 1/6). The paper's other remedy, "increase
the training numbers" (3x the rounds), is judged on the exploratory families only, where
version 1's multiverse trained it for R2 (`judge.tables.dashboard`; docs/decisions.md).

Test units (`multiverse.TestUnit`): each training's tables and, for the four baselines, zero
tables, under the `restart` protocol (τ restarting, Team Q's GLIE from the saved visits), with
learning on and with learning off in the test rounds: `ROUNDS_PER_MAP` rounds on every map of
the family (``heldout`` for the headline; the study runs on any family, so its code was
tested on the exploratory ones before any round ran on ``heldout``). Training jobs whose
overrides equal a version-1 decision's (R1, R2 and its remedy) are that decision's jobs,
so they share its stored tables and cached units.

A third protocol, learning switched off entirely (`FROZEN_GREEDY`: frozen tables, greedy
actions, each robot's ties broken at random from its own test stream; docs/decisions.md,
"The second referee round"), is planned under results version 2 (the version it is
registered for), for the same trainings and zero tables: `test_conditions` lists what a
version plans, and `coprimary_by_protocol` judges every co-primary comparison under each,
the third column beside learning on and off, never pooled.

`run(scale, family)` computes what is missing through `multiverse.run_plan` and returns one
test log whose ``decision`` column is the training's label (``protocol`` and ``learn`` say
under which condition a row was tested).
"""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from ..config import Config
from ..engine import RESULTS_VERSION
from ..io.cache import ResultCache, default_cache
from ..io.tablestore import TableStore
from ..judge.tables import TEST_MODES
from .declaration import Study, scale_of
from .maps import HELDOUT
from .multiverse import TestUnit, run_plan
from .schedule import Progress
from .sweep import Job

READINGS = {
    "R1": {"glie_exponent": 1.0},
    "R2": {},
    "R3": {"glie_exponent": 1.0, "team_exploration": "team"},
}
"""Team Q under the three readings of "the GLIE policy" (Config overrides)."""

REMEDY_POWER = {"R1": 0.5, "R2": 1 / 6, "R3": 0.5}
"""Per reading, the GLIE power of the paper's remedy "increase the probability of random
actions": the reading's own power halved (R2's is 1/3 with three robots)."""

SINGLE = "single"
"""The label of single-agent Q's training (version 1's baseline: τ restarting each round)."""

TRAININGS: dict[str, tuple[str, dict, int]] = {
    SINGLE: ("single", {}, 1),
    **{r: ("team", over, 1) for r, over in READINGS.items()},
    **{f"{r} remedy": ("team", {**READINGS[r], "glie_exponent": p}, 1) for r, p in REMEDY_POWER.items()},
}
"""The trainings by label, each (algorithm, Config overrides, training rounds factor)."""

BASELINES = (SINGLE, *READINGS)
"""The trainings tested with zero tables too (the "before" of the improvement claims)."""

PROTOCOL = "restart"
"""The test protocol of every unit: the algorithm run as in training (`multiverse.PROTOCOLS`)."""

CONDITIONS = TEST_MODES
"""The test conditions of the co-primary table, by the name of their column: (protocol, learn),
the judge's own `judge.tables.TEST_MODES` (one definition: the judge reads the rows the study
plans; tests/study/test_confirmatory.py pins that they name the study's protocols)."""

SECOND_ROUND = 2
"""The results version from which the frozen-greedy condition is planned (registered for
version 2 only: version 1's plan, and so its cache, stay as they were)."""


def test_conditions(version: int = RESULTS_VERSION, learn: Sequence[bool] = (True, False)) -> list[tuple[str, bool]]:
    """The (protocol, learn) conditions the study plans under results `version`: the restart
    protocol with each of `learn`, and from `SECOND_ROUND` on the frozen-greedy one."""
    conditions = [(PROTOCOL, lrn) for lrn in learn]
    return conditions + ([CONDITIONS["frozen-greedy"]] if version >= SECOND_ROUND else [])


ROUNDS_PER_MAP = 5
"""Test rounds per map and seed at paper scale: 200 rounds per seed on the 40 held-out maps
(random11's 5 of version 1)."""

SCALES = {
    "paper": {"seeds": tuple(range(10)), "rounds": 10_000, "rounds_per_map": ROUNDS_PER_MAP, "maps": None},
    "quick": {"seeds": tuple(range(3)), "rounds": 20, "rounds_per_map": 1, "maps": (0, 1)},
}
"""Per scale: training seeds and rounds, test rounds per map, which maps (None: all; quick:
the family's first two, a blocked and an open map in random11 and heldout)."""


def training_job(label: str, scale: str = "paper") -> Job:
    """The training job of `label` (`TRAININGS`) at `scale`."""
    if label not in TRAININGS:
        raise ValueError(f"training {label!r} is unknown: choose one of {list(TRAININGS)}")
    s = scale_of(SCALES, scale)
    algo, overrides, factor = TRAININGS[label]
    return Job(algo, s["seeds"], s["rounds"] * factor, tuple(sorted(overrides.items())), label=label)


def plan(scale: str = "paper", family: str = HELDOUT, *, trainings: Sequence[str] | None = None,
         learn: Sequence[bool] = (True, False), version: int = RESULTS_VERSION) -> tuple[list[Job], list[TestUnit]]:
    """The training jobs and test units of the study on `family` at `scale`: per training,
    its tables (and, for `BASELINES`, zero tables) tested with learning on and off, and
    under results `version` 2 with the frozen-greedy protocol (`test_conditions`) and, when
    every training is planned, R2's "3x training" (`three_times_plan`)."""
    s = scale_of(SCALES, scale)
    jobs = [training_job(label, scale) for label in (trainings or TRAININGS)]
    units = [TestUnit(job, after, family, protocol, lrn, s["rounds_per_map"], s["maps"])
             for job in jobs for protocol, lrn in test_conditions(version, learn)
             for after in ((False, True) if job.label in BASELINES else (True,))]
    if trainings is None and version >= SECOND_ROUND:
        more_jobs, more_units = three_times_plan(scale, family, learn)
        jobs, units = jobs + more_jobs, units + more_units
    return jobs, units


THREE_TIMES = "R2 3x"
"""The label of R2's "3x training" (`multiverse.DECISIONS`' "3x training": the same job, so the
same stored tables), tested on the held-out family as registered in version 2."""


def three_times_plan(scale: str = "paper", family: str = HELDOUT,
                     learn: Sequence[bool] = (True, False)) -> tuple[list[Job], list[TestUnit]]:
    """R2's "3x training" (Team Q, 3x the rounds) and its test units on `family`, with each of
    `learn`: the paper's other remedy, judged against R2 by `judge.tables.coprimary` (not
    co-primary). Part of `plan` from results version `SECOND_ROUND` on (registered there);
    version 1's plan, and so its cache, stay without it."""
    s = scale_of(SCALES, scale)
    job = Job("team", s["seeds"], s["rounds"] * 3, (), label=THREE_TIMES)
    units = [TestUnit(job, True, family, PROTOCOL, lrn, s["rounds_per_map"], s["maps"]) for lrn in learn]
    return [job], units


def coprimary_by_protocol(log: pd.DataFrame, max_steps: int, metrics: tuple[str, ...] = ("steps",)) -> pd.DataFrame:
    """Every co-primary comparison (`judge.tables.coprimary`) under each test condition the
    log holds (`CONDITIONS`: learning on, learning off, frozen-greedy), with the same margins
    and outcome words; column ``condition`` names it. Never pooled across conditions."""
    from ..judge import tables as T

    table = T.coprimary(log, max_steps, metrics)
    return table.assign(condition=table["test"]) if len(table) else table


def outcome_columns(table: pd.DataFrame, metric: str = "steps") -> pd.DataFrame:
    """The verdicts of a `coprimary_by_protocol` table for `metric` (C2 on its level rule's
    own metric), one row per co-primary comparison (label, reading), one column per
    condition in `CONDITIONS` order."""
    co = table[table["co_primary"] & ((table["metric"] == metric) | (table["claim"] == "team flat"))]
    wide = co.pivot_table(index=["label", "reading"], columns="condition", values="verdict", aggfunc="first")
    return wide[[c for c in CONDITIONS if c in wide.columns]].reset_index()


def run(scale: str = "paper", family: str = HELDOUT, *, base: Config | None = None,
        store: TableStore | None = None, cache: ResultCache | str | None = None, workers: int | None = None,
        scheduler: str | None = None, on_done=None, progress: Progress | None = None,
        **plan_kw) -> pd.DataFrame:
    """Compute what is missing of the study on `family` at `scale` (trainings into the table
    store, test units into the results cache) and return its test log (`multiverse.run_plan`)."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    jobs, units = plan(scale, family, **plan_kw)
    return run_plan(jobs, units, base=base, store=store, cache=cache, workers=workers, scheduler=scheduler,
                    on_done=on_done, progress=progress)


def missing(scale: str = "paper", family: str = HELDOUT, *, base: Config | None = None,
            cache: ResultCache | str | None = None, **plan_kw) -> list[TestUnit]:
    """The test units of the study on `family` at `scale` not (validly) in the results cache."""
    from .multiverse import unit_schema

    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    base = base or Config()
    return [u for u in plan(scale, family, **plan_kw)[1] if not cache.is_valid(u.key(base), unit_schema(u, base))]


def _missing(scale: str, cache: ResultCache) -> list[str]:
    from .multiverse import describe_piece

    return [f"the confirmatory {describe_piece(('test', u))} unit" for u in missing(scale, cache=cache)]


STUDY = Study("confirmatory", SCALES, run, _missing, lambda scale, base=None, cache=None: {"confirmatory": plan(scale)},
              run, what="confirmatory")
"""The confirmatory study of version 2 on the held-out family."""
