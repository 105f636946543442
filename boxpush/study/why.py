"""The mechanism study (notebook 10): why Team Q fails under GLIE ε = c/n(s) and learns under
c/n(s)^(1/3), tested against the predictions registered in docs/decisions.md ("Predictions
for the mechanism").

Every experiment is a set of trainings (`sweep.Job`) and their test units
(`multiverse.TestUnit`: the ``random11`` family, the ``restart`` protocol, learning on, with
zero tables for the "before"), computed through `multiverse.run_plan` and cached like every
other result:

* ``sweep``: Team Q for n = 2, 3, 4 robots and GLIE powers p = 1, 2/3, 1/2, 1/3, 1/4
  (prediction 1). The learner is ``team_counted`` (Team Q to the bit, plus the count of every
  (state, joint action) executed), so the same trainings answer prediction 2.
* ``reward``: single-agent Q and Team Q (p = 1 and 1/3) with the shifted reward R' =
  R + `AT_REST_SHIFT` (`Config.reward_offset`), so a box at rest earns at most 0
  (prediction 3); their references are ``single_probed`` and the sweep's n = 3 trainings.
* ``controls``: single-agent Q with 2 and 4 robots (added after the sweep's first results:
  whether a team of that size can learn the task at all).
* ``noise``: single-agent Q whose robots share one random stream (``single_shared``), and
  Team Q (p = 1) with each robot's action replaced by a uniform one at single-agent Q's
  measured non-greedy rate (``team_noisy``; the rate is `measured_noise`, read from the
  ``single_probed`` training, so this training is planned only once that rate is in the
  results cache, where `run` puts it after that training).

Under results version 2 (`SECOND_ROUND`; docs/decisions.md, "The second referee round",
registered for that version only, so version 1's plan and cache stay as they were):

* ``controls`` also holds the optimism-matched control (`optimism_jobs`: the paper's R with
  every Q entry at `optimistic_start` = 0.255/(1 - β), `Config.q_init`) and the
  correlated-noise control (`shifted_job`, ``single_shifted``); `mechanism.control_outcomes`
  judges them;
* the ablations, the new controls and their references (`FROZEN_TESTED`) are tested under
  the frozen-greedy protocol too (learning off, greedy actions, ties at random);
* the paper-scale points add Team Q at n = 4 with p = 1/2 and 2/3 and single-agent Q at
  n = 2 (`SECOND_ROUND_POINTS`), for `mechanism.judge_team_size`.

Scale (declared): `SCALES` "paper" is the study's reduced scale, 8 seeds x 2,000 rounds, with
2 test rounds per map and seed on the 24 maps of random11; its results go to ``data/cache``
as every committed result does. Paper-scale points (10 seeds x 10,000 rounds, 5 test rounds
per map) come from `paper_points`: at n = 3 version 1's multiverse trainings of p = 1 and
p = 1/3 (the same jobs, so the same cache entries), at n = 2 and 4 one training each at the
predicted boundary p = 1/n.

The trainings themselves (`SCALES`, `sweep_jobs`, `probe_job`, ..., `AT_REST_SHIFT`,
`optimistic_start`) are `boxpush.study.why_jobs`', all importable from here too; this module
plans their test units, runs them and keeps the analyses of their tables (`derived`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from ..config import Config
from ..engine import RESULTS_VERSION
from ..io import invariants as inv
from ..io.cache import Frame, ResultCache, Schema, default_cache, entry_key
from ..io.tablestore import TableStore
from .declaration import Study, scale_of
from .mechanism import power_label
from .multiverse import FROZEN_GREEDY, TestUnit, run_plan, training_job, unit_schema
from .sweep import Job
from .why_jobs import (  # noqa: F401 - the trainings, importable from here as before
    AT_REST_SHIFT,
    FAMILY,
    FROZEN_TESTED,
    PAPER_ROBOTS,
    PAPER_SCALE,
    POWERS,
    PROTOCOL,
    ROBOTS,
    SCALES,
    SECOND_ROUND,
    SECOND_ROUND_POINTS,
    TRACED,
    at_rest_reward,
    control_jobs,
    noisy_job,
    optimism_jobs,
    optimistic_start,
    probe_job,
    reward_jobs,
    shared_job,
    shifted_job,
    sweep_jobs,
)


def _derived(kind: str, job: Job, compute, store: TableStore, cache: ResultCache, base: Config | None,
             *, needed: bool = True) -> pd.DataFrame | None:
    """A result computed from `job`'s stored tables by ``compute(tables)`` (a DataFrame), kept
    in the results cache under the tables' key, so that a fresh clone reads it without the
    tables: from the cache, else from the store (then cached), else None (or, when `needed`,
    the tables are trained first)."""
    from .multiverse import tables_key, trained_tables

    key, what = _derived_key(kind, job, base)
    got = cache.get(key, derived_schema(kind, job, base))
    if got is not None:
        return _labelled(got[kind], job.label)
    tables = store.get(tables_key(job, base), job, base)
    if tables is None:
        if not needed:
            return None
        tables = trained_tables(job, base, store)
    frame = compute(tables).drop(columns=["training"], errors="ignore")  # (the cache holds numbers only)
    cache.put(key, {kind: frame}, what, job.config(base).to_dict())
    return _labelled(frame, job.label)


def _labelled(frame: pd.DataFrame, label: str) -> pd.DataFrame:
    return frame.assign(training=label)[["training", *[c for c in frame.columns if c != "training"]]]


def _derived_key(kind: str, job: Job, base: Config | None) -> tuple[str, dict]:
    from .multiverse import tables_key

    what = {"kind": f"why-{kind}", "tables": tables_key(job, base)}
    return entry_key(what, job.config(base).to_dict()), what


def probe_key(scale: str = "paper", base: Config | None = None) -> str:
    """The cache key of the probe of `probe_job(scale)`'s tables (its actions and non-greedy
    actions per seed, from which `measured_noise` gives Team Q's noise)."""
    return _derived_key("probe", probe_job(scale), base)[0]


SHARES = ("all tried >= 1", "all tried >= 2", "all tried >= 5", "pairs never tried", "steps with eps < 0.01",
          "... at states with an untried pair")
"""The columns of `mechanism.coverage` (at its defaults) that are shares, each in [0, 1]."""
TRIES_EDGES = (0.0, 1.0, 2.0, 10.0, 100.0, 1000.0)
"""The bins' lower ends of `mechanism.tries_histogram` at its defaults (the last bin open)."""


STILL = {"seed": "int64", "map": "int64", "success": "bool", "steps": "int64", "at rest": "int64",
         "at rest touching": "int64", "longest spell": "int64"}
"""The columns of `mechanism.stillness` for every learner (Team Q's add its ε: `EPSILONS`)."""
EPSILONS = {"eps (mean)": "float64", "eps < 0.01 (share)": "float64"}
STILLNESS_MAPS = 6
"""The stillness trace plays the first this many maps of `FAMILY`."""


def derived_schema(kind: str, job: Job, base: Config | None = None) -> Schema:
    """What the cache entry of analysis `kind` of `job`'s tables holds, its values' invariants
    included: ``probe``, ``coverage`` one row per seed of the job, ``tries`` one row per bin,
    ``stillness`` one row per seed and map (ε's columns for a learner that counts visits)."""
    seeds = [inv.key_seeds(job.seeds), inv.once(("seed",))]
    if kind == "probe":
        return {kind: Frame({"seed": "int64", "actions": "int64", "non_greedy": "int64"}, len(job.seeds),
                            inv.keyed(("seed",), [*seeds, inv.in_range("non_greedy", 0, np.inf),
                                                  inv.at_most("non_greedy", "actions")]))}
    if kind == "coverage":
        columns = {"seed": "int64", "visited states": "int64", **dict.fromkeys(SHARES[:3], "float64"),
                   "tries per pair (median)": "float64", **dict.fromkeys(SHARES[3:], "float64")}
        checks = [*seeds, inv.in_range("visited states", 1, np.inf), inv.finite("tries per pair (median)", 0.0),
                  *(inv.in_range(c, 0.0, 1.0) for c in SHARES), inv.at_most(SHARES[-1], SHARES[-2])]
        return {kind: Frame(columns, len(job.seeds), inv.keyed(("seed",), checks))}
    if kind == "tries":
        ends = dict(zip(TRIES_EDGES, (*TRIES_EDGES[1:], np.inf)))
        checks = [inv.among("from", TRIES_EDGES, "the bins' lower ends"), inv.once(("from",)),
                  inv.looked_up("to", "from", ends, "the end of its bin"), inv.in_range("share of pairs", 0.0, 1.0)]
        return {kind: Frame(dict.fromkeys(("from", "to", "share of pairs"), "float64"), len(TRIES_EDGES), checks)}
    if kind != "stillness":
        raise ValueError(f"no analysis {kind!r}")
    from ..learners.registry import get_learner

    config = job.config(base)
    team = "visits" in get_learner(job.algo).array_specs(config, 1)  # `mechanism.epsilon_recorder`'s test
    cap = config.max_steps
    checks = [*seeds[:1], inv.among("map", range(STILLNESS_MAPS), f"the first {STILLNESS_MAPS} maps of {FAMILY}"),
              inv.once(("seed", "map")), inv.in_range("steps", 1, cap),
              inv.Check(f"a round that failed ran to the step limit ({cap:,})", reads=("success", "steps"),
                        broken=lambda f: ~f["success"].to_numpy() & (f["steps"].to_numpy() != cap)),
              inv.at_most("at rest", "steps"), inv.at_most("at rest touching", "at rest"),
              inv.at_most("longest spell", "at rest touching"), inv.in_range("longest spell", 0, cap)]
    checks += [inv.finite("eps (mean)", 0.0), inv.in_range("eps < 0.01 (share)", 0.0, 1.0)] if team else []
    return {kind: Frame(STILL | (EPSILONS if team else {}), len(job.seeds) * STILLNESS_MAPS,
                        inv.keyed(("seed", "map"), checks))}


def _derived_kinds(job: Job) -> tuple[str, ...]:
    """The analyses `derived` keeps of `job`'s tables."""
    kinds = ("coverage", "tries") if job.algo in ("team_counted", "team_noisy") else ()
    return kinds + (("stillness",) if job.label in TRACED else ()) + (("probe",) if job.label == "single" else ())


def _probe_frame(tables) -> pd.DataFrame:
    probe = np.asarray(tables.arrays["probe"])
    return pd.DataFrame({"seed": np.asarray(tables.seeds, np.int64), "actions": probe[:, 0], "non_greedy": probe[:, 1]})


def probe_counts(store: TableStore | None = None, cache: ResultCache | None = None, scale: str = "paper",
                 base: Config | None = None, *, cached_only: bool = False) -> pd.DataFrame | None:
    """Per seed of single-agent Q's training (`probe_job`): the actions its robots took and how
    many were not greedy (Q(s, a) below the row's maximum); None while neither the results
    cache nor (unless `cached_only`) the table store holds it."""
    cache = cache or ResultCache(default_cache(scale))
    if cached_only:
        job = probe_job(scale)
        got = cache.get(_derived_key("probe", job, base)[0], derived_schema("probe", job, base))
        return None if got is None else _labelled(got["probe"], probe_job(scale).label)
    return _derived("probe", probe_job(scale), _probe_frame, store or TableStore(), cache, base, needed=False)


def measured_noise(store: TableStore | None = None, cache: ResultCache | None = None, scale: str = "paper",
                   base: Config | None = None, *, cached_only: bool = False) -> float | None:
    """Single-agent Q's non-greedy share over its whole training, all seeds pooled
    (`probe_counts`), or None while it is not known."""
    counts = probe_counts(store, cache, scale, base, cached_only=cached_only)
    return None if counts is None else float(counts["non_greedy"].sum() / counts["actions"].sum())


def plan(scale: str = "paper", *, store: TableStore | None = None, cache: ResultCache | None = None,
         base: Config | None = None, parts: Sequence[str] = ("sweep", "reward", "noise", "controls"),
         version: int = RESULTS_VERSION) -> tuple[list[Job], list[TestUnit]]:
    """The trainings and test units of the study's `parts` at `scale`: every job tested after
    training and with zero tables (and, under results `version` 2, the second round's
    controls and the frozen-greedy tests of `FROZEN_TESTED`). The noisy Team Q job is
    included once single-agent Q's rate (`measured_noise`) is in the results cache; planning
    reads nothing else and writes nothing."""
    s = scale_of(SCALES, scale)
    jobs: list[Job] = []
    if "sweep" in parts:
        jobs += sweep_jobs(scale)
    if "reward" in parts or "noise" in parts:
        jobs.append(probe_job(scale))
    if "reward" in parts:
        jobs += reward_jobs(scale)
    if "controls" in parts:
        jobs += control_jobs(scale)
        if version >= SECOND_ROUND:
            jobs += [*optimism_jobs(scale, base), shifted_job(scale)]
    if "noise" in parts:
        jobs.append(shared_job(scale))
        noise = measured_noise(None, cache, scale, base, cached_only=True)
        if noise is not None:
            jobs.append(noisy_job(noise, scale))
    units = [TestUnit(j, after, FAMILY, PROTOCOL, True, s["rounds_per_map"], s["maps"])
             for j in jobs for after in (False, True)]
    if version >= SECOND_ROUND:
        units += [TestUnit(j, after, FAMILY, FROZEN_GREEDY, False, s["rounds_per_map"], s["maps"])
                  for j in jobs if j.label in FROZEN_TESTED for after in (False, True)]
    return jobs, units


def paper_points(scale: str = "paper", version: int = RESULTS_VERSION) -> tuple[list[Job], list[TestUnit]]:
    """The paper-scale points on the sweep's curves (10 seeds x 10,000 rounds, tested on
    random11 with 5 rounds per map, restart, learning on, before and after): version 1's
    multiverse trainings of Team Q at n = 3 under p = 1 and p = 1/3, and Team Q
    (``team_counted``) at n = 2 and 4 under p = 1/n (`PAPER_ROBOTS`), and under results
    `version` 2 `SECOND_ROUND_POINTS` ("n=4 p=1/2", "n=4 p=2/3", "single n=2"); at another
    scale, that scale's version-1 jobs and the same points at `PAPER_SCALE`'s."""
    from .multiverse import SCALES as V1

    v1 = V1[scale]
    maps = v1["maps"][FAMILY] if v1["maps"] else None
    jobs = [training_job("team", "GLIE c/n(s) (p = 1)", scale), training_job("team", "baseline", scale)]
    units = [TestUnit(j, after, FAMILY, PROTOCOL, True, v1["rounds_per_map"][FAMILY], maps)
             for j in jobs for after in (False, True)]
    s = PAPER_SCALE[scale]
    for n in PAPER_ROBOTS:
        job = Job("team_counted", s["seeds"], s["rounds"], (("glie_exponent", 1 / n), ("n_robots", n)),
                  label=f"n={n} p=1/{n}")
        jobs.append(job)
        units += [TestUnit(job, after, FAMILY, PROTOCOL, True, s["rounds_per_map"], maps) for after in (False, True)]
    for algo, n, p in SECOND_ROUND_POINTS if version >= SECOND_ROUND else ():
        over = (("n_robots", n),) if p is None else (("glie_exponent", p), ("n_robots", n))
        job = Job(algo, s["seeds"], s["rounds"], over,
                  label=f"single n={n}" if p is None else f"n={n} p={power_label(p)}")
        jobs.append(job)
        units += [TestUnit(job, after, FAMILY, PROTOCOL, True, s["rounds_per_map"], maps) for after in (False, True)]
    return jobs, units


def run_paper_points(scale: str = "paper", *, cache: ResultCache | str | None = None, **kw) -> pd.DataFrame:
    """The test log of `paper_points` (``decision`` "n=N p=P"), computing what is missing."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    jobs, units = paper_points(scale)
    log = run_plan(jobs, units, cache=cache, **kw)
    names = {"GLIE c/n(s) (p = 1)": "n=3 p=1", "baseline": "n=3 p=1/3"}
    return log.assign(decision=log["decision"].replace(names))


def run(scale: str = "paper", *, base: Config | None = None, store: TableStore | None = None,
        cache: ResultCache | str | None = None, workers: int | None = None, scheduler: str | None = None,
        parts: Sequence[str] = ("sweep", "reward", "noise", "controls"), on_done=None,
        progress=None) -> pd.DataFrame:
    """Compute what is missing of the study at `scale` and return its test log (one row per
    round, ``decision`` = the training's label). The noisy Team Q job runs in a second pass,
    once single-agent Q's training has given its rate."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    store = store or TableStore()
    kw = {"base": base, "store": store, "cache": cache, "workers": workers, "scheduler": scheduler,
          "on_done": on_done, "progress": progress}
    jobs, units = plan(scale, store=store, cache=cache, base=base, parts=parts)
    log = run_plan(jobs, units, **kw)
    if "noise" in parts and not any(j.algo == "team_noisy" for j in jobs):
        probe_counts(store, cache, scale, base)  # single-agent Q's stored training gives the rate (then cached)
        jobs, units = plan(scale, store=store, cache=cache, base=base, parts=parts)
        log = run_plan(jobs, units, **kw)
    if tuple(parts) == ("sweep", "reward", "noise", "controls"):
        derived(scale, base=base, store=store, cache=cache)
        run_paper_points(scale, **kw)
    return log


def missing(scale: str = "paper", *, base: Config | None = None, store: TableStore | None = None,
            cache: ResultCache | str | None = None) -> list[str]:
    """What of the study at `scale` is not (validly) in the results cache: test units and the
    analyses of `derived`, one line each (the noisy Team Q job's only once its rate is known;
    before, the probe's analysis is missing)."""
    from .multiverse import describe_piece

    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    base = base or Config()
    jobs, units = plan(scale, store=store, cache=cache, base=base)
    gaps = [describe_piece(("test", u)) for u in units if not cache.is_valid(u.key(base), unit_schema(u, base))]
    gaps += [f"the {kind} of {job.label}" for job in jobs for kind in _derived_kinds(job)
             if not cache.is_valid(_derived_key(kind, job, base)[0], derived_schema(kind, job, base))]
    gaps += [f"paper-scale point {describe_piece(('test', u))}" for u in paper_points(scale)[1]
             if not cache.is_valid(u.key(base), unit_schema(u, base))]
    return gaps


def derived(scale: str = "paper", *, base: Config | None = None, store: TableStore | None = None,
            cache: ResultCache | str | None = None, needed: bool = True) -> dict[str, pd.DataFrame]:
    """The analyses of the study's tables, each cached beside the test rounds: ``coverage``
    and ``tries`` (`mechanism.coverage`, `mechanism.tries_histogram`) of every counted Team Q
    training, ``stillness`` (`mechanism.stillness`: one round per seed on each of the first
    six random11 maps) of `TRACED`, and ``probe`` (single-agent Q's non-greedy counts). With
    ``needed=False`` an analysis whose tables are neither cached nor stored is left out."""
    from . import mechanism
    from .maps import test_maps

    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    store = store or TableStore()
    jobs = plan(scale, store=store, cache=cache, base=base)[0]
    scenes = test_maps()[FAMILY][:STILLNESS_MAPS]
    analyses = {"coverage": mechanism.coverage, "tries": mechanism.tries_histogram,
                "stillness": lambda tables, label: mechanism.stillness(tables, scenes, label=label)}
    parts: dict[str, list] = {kind: [] for kind in analyses}
    for job in jobs:
        for kind in _derived_kinds(job):  # the same kinds `missing` and `analysis_keys` look for
            if kind in analyses:
                got = _derived(kind, job, lambda t, fn=analyses[kind], j=job: fn(t, j.label), store, cache, base,
                               needed=needed)
                parts[kind] += [got] if got is not None else []
    out = {k: pd.concat(v, ignore_index=True) if v else pd.DataFrame() for k, v in parts.items()}
    probe = probe_counts(store, cache, scale, base)
    out["probe"] = probe if probe is not None else pd.DataFrame()
    return out


def analysis_keys(scale: str = "paper", *, base: Config | None = None, cache: ResultCache | str | None = None
                  ) -> dict[str, Schema | None]:
    """The results-cache keys of the analyses `derived` keeps (probe, coverage, tries,
    stillness), for every job the study plans at `scale`, each with its `derived_schema`."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    jobs = plan(scale, cache=cache, base=base)[0]
    return {_derived_key(kind, job, base)[0]: derived_schema(kind, job, base)
            for job in jobs for kind in _derived_kinds(job)}


def _missing(scale: str, cache: ResultCache) -> list[str]:
    return [f"the mechanism study's {gap}" for gap in missing(scale, cache=cache)]


def _plans(scale: str, base: Config | None = None, cache: ResultCache | None = None) -> dict:
    """The study's plan (as `cache` knows it: the noisy Team Q job once its rate is known) and
    its paper-scale points, run last by `run`."""
    cache = cache or ResultCache(default_cache(scale))
    return {"mechanism": plan(scale, cache=cache, base=base or Config()), "mechanism paper points": paper_points(scale)}


STUDY = Study("mechanism", SCALES, run, _missing, _plans, run, what="mechanism")
"""The mechanism study of notebook 10 at its declared scale, with its paper-scale points."""
