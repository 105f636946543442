"""The multiverse: every claim of Secs. V-VI judged in every world that could flip it.

A *world* is a map family (`maps.test_maps`) x a test protocol (`PROTOCOLS`) x
learning on/off in test rounds x a training *decision* (`DECISIONS`: the baseline, τ never
restarting, GLIE c/n(s), Team Q's random common tie-break, l = 30, and the paper's two
remedies for Team Q, more exploration and 3x the training rounds). In each world the test
rounds of the trained teams are judged against the zero-table "before" baseline tested in
the same world (`verdicts`, version 1's rules: `judge.worlds`), and
`judge.worlds.robustness_table` says per claim in how many worlds it holds and which
decisions it hinges on.

The work is two kinds of units:

* training jobs (`sweep.Job`, one per algorithm x decision): their tables are kept in a
  local store outside git (`TableStore`; ``$BOXPUSH_TABLES``, default
  ``~/.cache/boxpush/tables``; paper-scale Team Q tables are ~140 MB per job, too large
  for ``data/``); `study_tables` returns them, training only when missing;
* test units (`TestUnit`: tables, family, protocol, learn): one ``evaluate`` per map of the
  family, cached in the results cache like every other result, so testing on new maps
  never retrains.

`run_multiverse(scale)` computes what is missing (processes of all cores, or in-process
with ``workers=0``) and returns one test log over every world.

This module holds the plan of the grid (decisions, scales) and `run_plan`, which hands the
pieces of this study and of every other test-unit study (`confirmatory`, `why`, `contest`) to
the one runner (`runner.run_pieces`), with their cache keys and logs; a test unit itself (its
key, schema and rounds: `TestUnit`, `unit_schema`, `run_unit`, the test `PROTOCOLS`) is
`boxpush.study.units`', all importable from here too. `STUDY` declares it.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import pandas as pd

from ..config import Config
from ..engine import RESULTS_VERSION
from ..io.archives import FileFormatError
from ..io.cache import ResultCache, default_cache
from ..io.tablestore import TABLES_ENV, TableStore, tables_dir, tables_key  # noqa: F401
from ..judge import worlds
from ..judge.verdict import Rules
from ..judge.worlds import BASELINE, WORLD  # noqa: F401 - the multiverse's baseline decision and world
from ..learners.registry import field_names
from ..training import Tables, train
from . import schedule
from .declaration import Study, scale_of
from .executors import make_executor
from .maps import FAMILY_NAMES, test_maps
from .runner import describe_piece, run_pieces
from .sweep import Job, merge_training, record_training, split_job
from .units import (  # noqa: F401 - the test units, importable from here as before
    FROZEN_GREEDY,
    PROTOCOL,
    PROTOCOLS,
    TEST_PROTOCOLS,
    UNIT_BATCH,
    UNIT_LOG,
    TestUnit,
    run_unit,
    unit_maps,
    unit_schema,
)

DECISIONS = {
    # label: (algorithms it concerns, Config overrides, training rounds factor, remedy?)
    BASELINE: (("single", "team"), {}, 1, False),
    "tau never restarts": (("single",), {"tau_reset_each_round": False}, 1, False),
    "GLIE c/n(s) (p = 1)": (("team",), {"glie_exponent": 1.0}, 1, False),
    "tie-break random": (("team",), {"team_tie_break": "random"}, 1, False),
    "l = 30": (("single", "team"), {"l": 30.0}, 1, False),
    "more exploration": (("team",), {"glie_exponent": 1 / 6}, 1, True),
    "3x training": (("team",), {}, 3, True),
}
"""Training decisions that can flip a claim. "more exploration" halves the GLIE power
(c/n(s)^(1/6) instead of c/n(s)^(1/3) with three robots; glie_c is already 1, its maximum):
the paper's "increase the probability of random actions". "3x training" is its "increase
the training numbers". A decision whose overrides the Config does not know is planned but
not run (`available_decisions`)."""

SCALES = {
    "paper": {"seeds": tuple(range(10)), "rounds": 10_000,
              "rounds_per_map": {"fig6": 50, "ladder": 10, "random11": 5, "obstacles": 2}, "maps": None},
    "quick": {"seeds": tuple(range(3)), "rounds": 20,
              "rounds_per_map": {"fig6": 1, "ladder": 1, "random11": 1, "obstacles": 1},
              "maps": {"fig6": (0,), "ladder": (0, 11), "random11": (0, 1), "obstacles": (0, 10, 20, 30, 40)}},
}
"""Per scale: training seeds and rounds, test rounds per map of each family, and which maps
(None: all). Paper scale gives each seed 50-120 test rounds per family; quick scale one
round on a few maps (fig6; fig6 and the easiest rung; one blocked and one open random map;
one map per obstacle count)."""


def available_decisions(config: Config | None = None) -> dict[str, tuple]:
    """The decisions whose overrides the Config knows (the others wait for their field)."""
    fields = field_names()
    return {k: v for k, v in DECISIONS.items() if set(v[1]) <= fields}


def training_job(algo: str, decision: str, scale: str = "paper", seeds: Sequence[int] | None = None) -> Job:
    """The training job of `algo` under `decision` at `scale` (no test rounds: tests are units)."""
    s = scale_of(SCALES, scale)
    if decision not in DECISIONS:
        raise ValueError(f"decision {decision!r} is unknown: choose one of {sorted(DECISIONS)}")
    algos, overrides, factor, _ = DECISIONS[decision]
    if decision not in available_decisions():
        raise ValueError(f"decision {decision!r} needs Config fields {sorted(overrides)} (not in this version)")
    if algo not in algos:
        raise ValueError(f"decision {decision!r} concerns {algos}, not {algo!r}")
    seeds = tuple(s["seeds"] if seeds is None else seeds)
    return Job(algo, seeds, s["rounds"] * factor, tuple(sorted(overrides.items())), label=decision)


def trained_tables(job: Job, base: Config | None = None, store: TableStore | None = None,
                   cache: ResultCache | None = None) -> Tables:
    """The tables of `job`, from the store or trained now (and stored). When it trains and a
    results `cache` is given, the training log goes there too (under `sweep.train_key`), so a
    study job with the same training (the sensitivity study's) finds it done."""
    store = store or TableStore()
    key = tables_key(job, base)
    tables = store.get(key, job, base)
    if tables is None:
        res = train(job.algo, job.seeds, job.rounds, job.config(base))
        tables = res.tables
        store.put(key, tables)
        if cache is not None:
            record_training(cache, job, base, res.log)
    return tables


def study_tables(algo: str, scale: str = "paper", variant: str = "baseline", *, base: Config | None = None,
                 store: TableStore | None = None) -> Tables:
    """The trained `Tables` of the study job of `algo` under decision `variant` at `scale`,
    computed only when missing from the store."""
    return trained_tables(training_job(algo, variant, scale), base, store)


def plan(scale: str = "paper", *, seeds: Sequence[int] | None = None, config: Config | None = None,
         families: Sequence[str] = FAMILY_NAMES, protocols: Sequence[str] = tuple(PROTOCOLS),
         learn: Sequence[bool] = (True, False), decisions: Sequence[str] | None = None
         ) -> tuple[list[Job], list[TestUnit]]:
    """Every training job and test unit of the multiverse at `scale`, decision by decision in
    the order of `DECISIONS` (or of `decisions`, a subset; decisions the Config cannot
    express yet are left out, `available_decisions`)."""
    s = scale_of(SCALES, scale)
    known = available_decisions(config)
    for d in decisions or ():
        if d not in DECISIONS:
            raise ValueError(f"decision {d!r} is unknown: choose among {sorted(DECISIONS)}")
    chosen = [d for d in (decisions or known) if d in known]
    jobs = [training_job(a, d, scale, seeds) for d in chosen for a in known[d][0]]
    units = []
    for job in jobs:
        for fam in families:
            picks = None if s["maps"] is None else s["maps"][fam]
            for protocol in protocols:
                for lrn in learn:
                    for after in (False, True):
                        units.append(TestUnit(job, after, fam, protocol, lrn, s["rounds_per_map"][fam], picks))
    return jobs, units


def _train_worker(job: Job, base: Config | None, folder: str, cache_folder: str) -> str:
    trained_tables(job, base, TableStore(folder), ResultCache(cache_folder))
    return job.label


@functools.lru_cache(maxsize=2)  # units come grouped by job: each process reads a job's tables once
def _stored_tables(job: Job, base: Config | None, folder: str) -> Tables:
    return trained_tables(job, base, TableStore(folder))


def _test_worker(unit: TestUnit, base: Config | None, folder: str, cache_folder: str) -> pd.DataFrame:
    tables = _stored_tables(unit.job, base, folder) if unit.after else None
    return run_unit(unit, tables, base)


def piece_cost(piece: tuple, base: Config | None = None, steps: schedule.StepsPerRound | None = None) -> float:
    """Estimated seconds of one core for a piece of the multiverse: ("train", job) as
    `schedule.job_cost` says; ("test", unit): its rounds at `schedule.TEST_STEP_FRACTION` of
    the step limit each, in batches of `UNIT_BATCH` (`Progress` rescales by what it measures)."""
    kind, item = piece
    if kind == "train":
        return schedule.job_cost(item, base, steps)
    config = item.test_config(base)
    n_maps = len(item.maps) if item.maps is not None else len(test_maps()[item.family])
    worlds = len(item.job.seeds) * n_maps * item.rounds_per_map
    return schedule.world_step_seconds(item.job.algo, config.n_robots,
                                       worlds * schedule.TEST_STEP_FRACTION * config.max_steps,
                                       min(UNIT_BATCH, worlds))


def run_multiverse(scale: str = "paper", *, base: Config | None = None, seeds: Sequence[int] | None = None,
                   store: TableStore | None = None, cache: ResultCache | None = None, workers: int | None = None,
                   scheduler: str | None = None, on_done=None, progress: schedule.Progress | None = None,
                   **plan_kw) -> pd.DataFrame:
    """Compute what is missing of the multiverse at `scale`; return every world's test log.

    Columns: decision, algo, family, protocol, learn, after, map, seed, round, steps,
    success, final_distance, contact_steps, start_distance. ``workers=0`` runs in this
    process; `scheduler` (``tcp://HOST:PORT``) runs on a Dask cluster whose workers see the
    same table store and results cache folders. `on_done(kind, label)` reports each piece
    computed; a `schedule.Progress` is told the plan (pieces cached and to run, the
    estimated compute), each piece with its timing and a running ETA, and the tail at the
    end. Work goes decision by
    decision (`plan`'s order): a free worker takes the first piece that can run (a training,
    or a test unit whose tables exist), so a run stopped early leaves whole decisions behind.
    """
    base = base or Config()
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    jobs, units = plan(scale, seeds=seeds, config=base, **plan_kw)
    return run_plan(jobs, units, base=base, store=store, cache=cache, workers=workers, scheduler=scheduler,
                    on_done=on_done, progress=progress)


def run_plan(jobs: Sequence[Job], units: Sequence[TestUnit], *, base: Config | None = None,
             store: TableStore | None = None, cache: ResultCache, workers: int | None = None,
             scheduler: str | None = None, on_done=None, progress: schedule.Progress | None = None,
             split: bool | None = None) -> pd.DataFrame:
    """Compute what is missing of training `jobs` and test `units` (as `run_multiverse`
    describes: a free worker takes the first piece that can run, job by job in order) and
    return the units' test logs, one row per round with the unit's decision, algo, family,
    protocol, learn and after. The confirmatory study (`boxpush.study.confirmatory`) runs its
    own plan through it. `split`: train each job as one piece per seed, merged into the job's
    tables and log once all are kept (`sweep.merge_training`); None (the default) splits when
    there are more worker slots than trainings to run, under results version 2 only."""
    base = base or Config()
    store = store or TableStore()
    keys = {u: u.key(base) for u in units}
    owner: dict = {}  # a unit shared by two jobs (the same "before") runs with the first, in plan order
    for u in units:
        owner.setdefault(keys[u], u)
    todo_units = [u for k, u in owner.items() if not cache.is_valid(k, unit_schema(u, base))]
    needed = {u.job for u in todo_units if u.after}  # tables only for tests still to run
    untrained = {j for j in jobs if j in needed and not store.has(tables_key(j, base))}
    folders = (str(store.folder), str(cache.folder))
    pool = None if workers == 0 and not scheduler else make_executor(scheduler, workers)
    slots = pool.slots if pool is not None else 1
    if split is None:
        split = RESULTS_VERSION >= 2 and slots > len(untrained)
    whole_of = {p: j for j in jobs if split and j in untrained and len(j.seeds) > 1 for p in split_job(j)}
    work = []
    for j in jobs:  # in plan order: a job's training (or its pieces), then its test units
        if j in untrained and j in whole_of.values():
            work += [("train", p) for p in split_job(j) if not store.has(tables_key(p, base))]
            if not any(whole_of.get(item) == j for _, item in work):  # every piece kept already
                merge_training(cache, j, base, store)
        elif j in untrained:
            work.append(("train", j))
        work += [("test", u) for u in todo_units if u.job == j]
    if progress is not None:
        steps = schedule.StepsPerRound.from_cache(cache.folder)
        pieces = [("train", j) for j in jobs if j not in whole_of.values()] + [("train", p) for p in whole_of]
        pieces += [("test", u) for u in owner.values()]
        costs = {p: piece_cost(p, base, steps) for p in pieces}
        progress.plan(pieces, work, costs, slots, what="pieces", order="decision by decision")

    def run(piece: tuple) -> tuple:
        return (_train_worker if piece[0] == "train" else _test_worker), (piece[1], base, *folders)

    unfinished = {item for kind, item in work if kind == "train" and item in whole_of}

    def store_piece(piece: tuple, out) -> None:
        kind, item = piece
        if kind == "test":
            cache.put(keys[item], {"test": out}, {"unit": keys[item]}, item.test_config(base).to_dict())
        elif item in whole_of:
            # merged when its job's last piece has ended, not when the pieces' tables exist: a piece
            # still running may have written its tables and not yet its log
            unfinished.discard(item)
            if not unfinished & set(split_job(whole_of[item])):
                merge_training(cache, whole_of[item], base, store)  # the job's tables and log

    def report(piece: tuple, how: str, timing: dict | None) -> None:
        if progress is not None:
            progress.done(piece, how, timing)
        if on_done and how != "failed":
            kind, item = piece
            if kind == "train":
                on_done("trained", f"{item.algo} {item.label}")
            else:
                on_done("tested", describe_piece(piece).removeprefix("test "))

    interrupted = True
    try:
        run_pieces(work, run, store_piece, pool=pool, report=report, window=slots, describe=describe_piece,
                   gives=lambda p: whole_of.get(p[1], p[1]) if p[0] == "train" else None,
                   waits_for=lambda p: p[1].job if p[0] == "test" and p[1].after and p[1].job in untrained else None)
        interrupted = False
    finally:
        if pool is not None:
            pool.close(interrupted)
    if progress is not None:
        progress.finish()
    parts = []
    for u in units:
        got = cache.get(keys[u], unit_schema(u, base))
        if got is None:  # removed or changed since it was computed or found valid
            raise FileFormatError(f"results cache {cache.folder}: the {describe_piece(('test', u))} unit is "
                                  "missing or not valid; run again to recompute it (verdict: --compute)")
        df = got["test"]
        for k, v in (("decision", u.job.label), ("algo", u.job.algo), ("family", u.family),
                     ("protocol", u.protocol), ("learn", u.learn), ("after", u.after)):
            df.insert(0, k, v)
        parts.append(df)
    return pd.concat(parts, ignore_index=True)


def cached_decisions(scale: str = "paper", *, base: Config | None = None, cache: ResultCache | None = None,
                     **plan_kw) -> list[str]:
    """The decisions (in `DECISIONS` order) whose every test unit at `scale` is in the cache:
    what `run_multiverse(scale, decisions=...)` can return without computing."""
    base = base or Config()
    cache = cache or ResultCache(default_cache(scale))
    _, units = plan(scale, config=base, **plan_kw)
    missing = {u.job.label for u in units if not cache.is_valid(u.key(base), unit_schema(u, base))}
    return [d for d in available_decisions(base) if d in {u.job.label for u in units} and d not in missing]


def verdicts(log: pd.DataFrame, rules: Rules | None = None, max_steps: int | None = None) -> pd.DataFrame:
    """Every claim x metric judged in every world of a `run_multiverse` log by version 1's rules
    (`judge.worlds.verdicts` over `DECISIONS`)."""
    return worlds.verdicts(log, DECISIONS, rules, max_steps)


def _missing(scale: str, cache: ResultCache) -> list[str]:
    done = set(cached_decisions(scale, cache=cache))
    return [f"the multiverse decision {d!r}" for d in available_decisions() if d not in done]


def _plans(scale: str, base: Config | None = None, cache: ResultCache | None = None) -> dict:
    return {"multiverse": plan(scale, config=base or Config())}


STUDY = Study("multiverse", SCALES, run_multiverse, _missing, _plans, run_multiverse, what="multiverse")
"""Version 1's multiverse: every decision's trainings and their test units in every world."""
