"""Sweeps: a grid of (algorithm × seeds × config overrides) run as jobs on an executor.

Each job trains one batch of seeds (so the engine's batching still pays), then runs test
rounds on the fixed 11-obstacle map (Figs. 6-7) from the trained tables, and returns the
two logs. The jobs to run are submitted all at once, longest first by their estimated
cost (`schedule.job_cost`), so no worker idles while work remains. Jobs run on any
`concurrent.futures.Executor`: a local process pool over all cores by default, or a Dask
cluster (``scheduler="tcp://HOST:PORT"``, via ``distributed.Client(...).get_executor()``;
workers need only boxpush installed). Results
go into the `cache.ResultCache` the notebooks read, so a rerun skips finished jobs. A job
that fails is retried once; if it fails again the sweep reports it with its error
(`SweepError`) after every other job has finished and been stored (`runner.run_pieces`, the
runner every study shares).

A job itself (`Job`, its keys and the schemas of its logs, its split into per-seed pieces and
their merge) is `boxpush.study.jobs`', all importable from here too; this module runs jobs
(`run_job`, `run_sweep`) and reads their results back from the cache (`collect`).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
from collections.abc import Callable, Sequence

import pandas as pd

from ..config import Config
from ..engine import RESULTS_VERSION
from ..evaluation import evaluate
from ..io.cache import DEFAULT_CACHE, ResultCache, entry_key
from ..io.tablestore import TableStore
from ..training import Tables, train
from . import schedule
from .executors import Pool, make_executor
from .jobs import (  # noqa: F401 - a job, its keys and schemas: importable from here as before
    PROTOCOL,
    TEST_LOG,
    TRAIN_LOG,
    Job,
    describe_job,
    job_schema,
    make_jobs,
    merge_pieces,
    merge_training,
    record_training,
    split_job,
    train_key,
    train_schema,
)
from .runner import SweepError, run_pieces


def run_job(job: Job, base: Config | None = None, keep_tables: str | None = None,
            trained: bool = False) -> dict[str, pd.DataFrame]:
    """Run one job (in a worker): its training log and, if asked, its test log.

    With `keep_tables` (a folder) the trained tables are kept there (`tablestore.TableStore`)
    and, when `trained` (the job's training log is cached already), taken from there instead of
    training again; the result then holds no training log. Without stored tables the job trains
    (bit-identical to the first time)."""
    config = job.config(base)
    store = TableStore(keep_tables) if keep_tables is not None else None
    key = train_key(job, base)
    tables = store.get(key, job, base) if store is not None and trained and job.test_rounds else None
    out = {}
    if tables is None and not (trained and not job.test_rounds):
        res = train(job.algo, job.seeds, job.rounds, config)
        tables = res.tables
        out["train"] = res.log
        if store is not None:
            store.put(key, tables)
    if job.test_rounds:
        phases = [("after", tables)]
        if job.test_before:
            zeros = dataclasses.replace(Tables.zeros(job.algo, config, len(job.seeds)), seeds=job.seeds)
            phases.insert(0, ("before", zeros))
        parts = []
        for phase, t in phases:
            if job.test_obstacles is None:
                ev = evaluate(t, None, job.test_rounds, config.replace(map=None), learn=job.test_learn)
            else:
                k = job.test_obstacles
                ev = evaluate(t, "random", job.test_rounds,
                              config.replace(map=None, n_obstacles_train=(k, k)), learn=job.test_learn)
            ev.insert(0, "after", phase == "after")
            parts.append(ev)
        out["test"] = pd.concat(parts, ignore_index=True)
    return out


def merge_into(cache: ResultCache, job: Job, base: Config | None, tables: str | None) -> None:
    """Cache `job`'s results merged from those of its `split_job` pieces (all cached), and keep
    its tables, merged from the pieces' (where the store `tables` holds them all)."""
    pieces = split_job(job)
    results = []
    for p in pieces:
        key = entry_key(p.to_dict(), p.config(base).to_dict())
        train_log, test = _parts(cache, p, key, train_key(p, base), base)
        results.append({"train": train_log, "test": test})
    store = TableStore(tables) if tables is not None else None
    kept = [store.get(train_key(p, base), p, base) for p in pieces] if store is not None else []
    merged, merged_tables = merge_pieces(job, results, kept if all(t is not None for t in kept) else [])
    record_training(cache, job, base, merged["train"])
    cache.put(entry_key(job.to_dict(), job.config(base).to_dict()), {k: v for k, v in merged.items() if k != "train"},
              job.to_dict(), job.config(base).to_dict())
    if merged_tables is not None:
        store.put(train_key(job, base), merged_tables)


_NO_TEST = pd.DataFrame()  # the own entry of a job without test rounds


def _parts(cache: ResultCache, job: Job, key: str, tkey: str, base: Config | None = None
           ) -> tuple[pd.DataFrame | None, pd.DataFrame | None]:
    """The cached training log and test log of a job (None where missing): the training log is
    kept once per training (under `train_key`), the job's own entry holds its test log."""
    own = cache.get(key, job_schema(job, base))
    train_log = (cache.get(tkey, train_schema(job, base)) or {}).get("train")
    return train_log, None if own is None else own.get("test", _NO_TEST)


def job_done(cache: ResultCache, job: Job, key: str, tkey: str, base: Config | None = None) -> tuple[bool, bool]:
    """(training log cached, job complete: its own entry exists too): what a sweep still has to
    compute for a job under entry key `key` and training key `tkey`."""
    train_log, test = _parts(cache, job, key, tkey, base)
    return train_log is not None, train_log is not None and test is not None


def _cache_state(jobs: Sequence[Job], base: Config, cache: ResultCache) -> tuple[dict, dict, dict]:
    """Each job's entry key, training key and `job_done` state (equal jobs once, in order)."""
    keys = {j: entry_key(j.to_dict(), j.config(base).to_dict()) for j in jobs}
    tkeys = {j: train_key(j, base) for j in jobs}
    return keys, tkeys, {j: job_done(cache, j, keys[j], tkeys[j], base) for j in dict.fromkeys(jobs)}


def uncached(jobs: Sequence[Job], *, base: Config | None = None,
             cache: ResultCache | str | None = None) -> list[Job]:
    """The jobs (each once, in order) whose results are not all in the cache: what `run_sweep` would run."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or DEFAULT_CACHE)
    _, _, state = _cache_state(jobs, base or Config(), cache)
    return [j for j, (_, complete) in state.items() if not complete]


def run_sweep(jobs: Sequence[Job], *, base: Config | None = None, cache: ResultCache | str | None = None,
              executor: cf.Executor | None = None, scheduler: str | None = None, workers: int | None = None,
              on_done: Callable[[Job, str], None] | None = None,
              progress: schedule.Progress | None = None, tables: str | None = None,
              split: bool | None = None) -> dict[str, pd.DataFrame]:
    """Run the jobs not yet in the cache, store their results, return all results combined.

    Returns ``{"train": ..., "test": ...}``: the logs of every job, each row labelled with the
    job's algorithm and override values. `on_done(job, how)` is told "cached", "ran",
    "retried" or "failed" per job (progress reporting); a `schedule.Progress` is told the
    plan, each job with its timing, and the end (it prints the ETA and the tail).

    Jobs that share their training (`train_key`: they differ only in their test rounds) train
    once: the first runs, the others wait for it and then test the tables it kept in `tables`
    (a `TableStore` folder; without one, they train again and must get the same log).

    `split`: train each job as one piece per seed (`split_job`), each cached as it finishes,
    and merge them into the job's own results and tables (`merge_pieces`) once all are in.
    None (the default) splits when there are more worker slots than trainings to run, under
    results version 2 only (where the merge is exact; a run stopped midway keeps its pieces).
    """
    base = base or Config()
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or DEFAULT_CACHE)
    keys, tkeys, state = _cache_state(jobs, base, cache)
    todo = [j for j, (_, complete) in state.items() if not complete]  # equal jobs run once
    steps = schedule.StepsPerRound.from_cache(cache.folder) if todo else None
    costs = {j: schedule.job_cost(j, base, steps) for j in todo}
    todo = schedule.longest_first(todo, costs)
    if executor is None and todo:
        pool = make_executor(scheduler, workers)
    else:  # a caller's executor (it closes it) or nothing to run
        pool = Pool(executor, int(getattr(executor, "_max_workers", 0) or workers or 1), lambda interrupted: None)
    # one leader per training; the others wait for it, then test the tables it kept
    leaders: dict[str, Job] = {}
    for j in todo:
        leaders.setdefault(tkeys[j], j)
    training = [j for j in leaders.values() if not state[j][0] and len(j.seeds) > 1]
    if split is None:
        split = RESULTS_VERSION >= 2 and pool.slots > len(training)
    training = training if split else []  # the jobs trained as pieces
    whole_of: dict[Job, Job] = {}  # a piece: the job it is part of
    merged_at_once: list[Job] = []
    if split and training:
        for j in training:
            whole_of.update((p, j) for p in split_job(j))
        pkeys, ptkeys, pstate = _cache_state(list(whole_of), base, cache)
        keys, tkeys, state = {**keys, **pkeys}, {**tkeys, **ptkeys}, {**state, **pstate}
        pieces = [p for p in whole_of if not state[p][1]]
        costs |= {p: schedule.job_cost(p, base, steps) for p in pieces}
        todo = schedule.longest_first(pieces, costs) + [j for j in todo if j not in training]
        for p in whole_of:
            leaders.setdefault(tkeys[p], p)
        for j in training:
            if all(state[p][1] for p in split_job(j)):  # every piece cached: merge at once
                merge_into(cache, j, base, tables)
                merged_at_once.append(j)

    def report(job: Job, how: str, timing: dict | None = None) -> None:
        if on_done and job not in whole_of:  # a piece is the progress's; its job is told once merged
            on_done(job, how)
        if progress is not None:
            progress.done(job, how, timing)

    def work(job: Job) -> tuple:
        trained = state[job][0] or leaders[tkeys[job]] != job  # a follower's leader has trained
        return run_job, (job, base, tables, trained)

    def store(job: Job, result: dict[str, pd.DataFrame]) -> None:
        if result.get("train") is not None:
            record_training(cache, job, base, result["train"])
        own_part = {k: v for k, v in result.items() if k != "train"}
        cache.put(keys[job], own_part, job.to_dict(), job.config(base).to_dict())
        whole = whole_of.get(job)
        if whole is not None and all(job_done(cache, p, keys[p], tkeys[p], base)[1] for p in split_job(whole)):
            merge_into(cache, whole, base, tables)
            if on_done:
                on_done(whole, "ran")

    def gives(job: Job):
        whole = whole_of.get(job)
        if whole is not None:
            return tkeys[whole]  # every piece gives its whole's training: followers wait for the last
        return tkeys[job] if leaders[tkeys[job]] == job else None

    def waits_for(job: Job):
        return None if job in whole_of or leaders[tkeys[job]] == job else tkeys[job]

    failed = None
    interrupted = True
    try:
        if progress is not None:
            progress.plan([j for j in jobs if j not in training] + list(whole_of), todo, costs, pool.slots)
        for j in [*jobs, *whole_of]:
            if j in merged_at_once and on_done:  # not the progress's: it counts the pieces
                on_done(j, "cached")
            elif j not in todo and j not in training:
                report(j, "cached")
        try:
            run_pieces(todo, work, store, pool=pool, report=report, describe=describe_job, gives=gives,
                       waits_for=waits_for)
        except SweepError as e:  # every other job has finished and is stored
            failed = e
        interrupted = False
    finally:
        pool.close(interrupted)
    if progress is not None:
        progress.finish()
    if failed is not None:
        raise failed
    return collect(jobs, base=base, cache=cache)


def collect(jobs: Sequence[Job], *, base: Config | None = None, cache: ResultCache | None = None
            ) -> dict[str, pd.DataFrame]:
    """The cached results of `jobs`, combined and labelled (algo, label and each override as columns;
    a job without an override has NaN there)."""
    base = base or Config()
    cache = cache or ResultCache()
    out: dict[str, list[pd.DataFrame]] = {}
    for j in jobs:
        train_log, test = _parts(cache, j, entry_key(j.to_dict(), j.config(base).to_dict()), train_key(j, base), base)
        if train_log is None or test is None:
            raise KeyError(f"no valid cached result for {j.algo} seeds {list(j.seeds)} {dict(j.overrides)}")
        res = {"train": train_log} | ({"test": test} if j.test_rounds else {})
        for name, df in res.items():
            df = df.copy()
            df.insert(0, "algo", j.algo)
            df.insert(1, "label", j.label)
            for k, v in j.overrides:
                df[k] = [v] * len(df) if isinstance(v, (tuple, list)) else v
            out.setdefault(name, []).append(df)
    return {name: pd.concat(dfs, ignore_index=True) for name, dfs in out.items()}
