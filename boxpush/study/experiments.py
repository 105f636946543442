"""The companion's sweeps: the experiments, each a list of jobs (`sweep.Job`: Figs. 6-7, the
sensitivity study, the n-robot study, notebook 09's learners), declared as one study.

Every experiment is a list of jobs (`sweep.Job`) at a named scale; `run(name, scale)` computes
the missing ones through `sweep.run_sweep` (all cores, or a Dask cluster) into the results
cache and returns the combined logs. Notebooks call `run` and plot; `make reproduce` runs
``python -m boxpush study`` first so the notebooks only read the cache. `SWEEPS` declares
them together, the first study `companion.run_all` runs.

Scales:

* ``paper``: the paper's protocol, 10 seeds per condition, 10,000 training rounds of at
  most 5,000 steps, then 50 test rounds per seed on the 11-obstacle map. The Figs. 6-7
  study tests before and after training; the sensitivity study runs every decision that
  could change the verdict, one at a time, at this same scale, its baseline being the
  Figs. 6-7 study itself (the same jobs, so the same cache entries).
* ``quick``: everything at a toy scale (3 seeds, 20 rounds, 3 test rounds) so that all
  notebooks execute in minutes (``make reproduce QUICK=1``, and the notebook tests).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import pandas as pd

from ..config import Config
from ..io.cache import default_cache
from .declaration import Study, scale_of
from .sweep import Job, make_jobs, run_sweep, uncached

SCALES = {
    "paper": {"seeds": tuple(range(10)), "rounds": 10_000, "test_rounds": 50},
    "quick": {"seeds": tuple(range(3)), "rounds": 20, "test_rounds": 3},
}

SENSITIVITY = {
    # label: (algorithms it concerns, config overrides, test_learn)
    "baseline": (("single", "team"), {}, True),
    "tau floor 0.1": (("single",), {"tau_min": 0.1}, True),
    "tau never restarts": (("single",), {"tau_reset_each_round": False}, True),
    "GLIE c/n(s) (p = 1)": (("team",), {"glie_exponent": 1.0}, True),
    "GLIE c = 0.5": (("team",), {"glie_c": 0.5}, True),
    "friction c_f = 0.25": (("single", "team"), {"c_f": 0.25}, True),
    "turning offset l = 30": (("single", "team"), {"l": 30.0}, True),
    "frozen test rounds": (("single", "team"), {}, False),
}
"""The decisions whose effect on the verdict the sensitivity study measures."""


def study_jobs(scale: str = "paper") -> list[Job]:
    """Figs. 6-7: both algorithms, trained then tested before and after, one job per algorithm."""
    s = scale_of(SCALES, scale)
    return make_jobs(["single", "team"], s["seeds"], s["rounds"], seeds_per_job=len(s["seeds"]),
                     test_rounds=s["test_rounds"], test_before=True)


def sensitivity_jobs(scale: str = "paper") -> list[Job]:
    """One job per (decision, algorithm) at `scale`; the baseline is the Figs. 6-7 study."""
    s = scale_of(SCALES, scale)
    jobs = []
    for label, (algos, overrides, learn) in SENSITIVITY.items():
        if not overrides and learn:  # the baseline: the study's own jobs, relabelled
            jobs += [dataclasses.replace(j, label=label) for j in study_jobs(scale) if j.algo in algos]
            continue
        for algo in algos:
            (job,) = make_jobs([algo], s["seeds"], s["rounds"], {k: [v] for k, v in overrides.items()},
                               seeds_per_job=len(s["seeds"]), test_rounds=s["test_rounds"], test_before=False,
                               test_learn=learn)
            jobs.append(dataclasses.replace(job, label=label))
    return jobs


ROBOTS = {"paper": {"n": (2, 3, 4, 5), "seeds": tuple(range(3)), "rounds": 200},
          "quick": {"n": (2, 3, 4, 5), "seeds": (0,), "rounds": 3}}
"""The n-robot study: both algorithms with n = 2..5 robots, trained on random scenes."""


def robots_jobs(scale: str = "paper") -> list[Job]:
    """Training runs with n = 2..5 robots, for rounds-to-success (issue: Team Q with more robots)."""
    s = ROBOTS["quick" if scale == "quick" else "paper"]
    return make_jobs(["single", "team"], s["seeds"], s["rounds"], {"n_robots": list(s["n"])},
                     seeds_per_job=len(s["seeds"]))


BEYOND_OBSTACLES = 11
"""Notebook 09 tests every learner on random scenes with this many obstacles (until the
verdict issue's map families exist)."""


BEYOND_LEARNERS = ("single", "team", "distributed", "hysteretic", "lenient")
"""The learners of notebook 09, whose paper-scale results data/cache holds. A learner
registered later (`sqkf`) is not added by registering it, which would leave the experiment
uncached; it joins when its results are computed with the notebook that shows them."""


def beyond_jobs(scale: str = "paper") -> list[Job]:
    """Notebook 09: the paper's two learners and the later ones (`BEYOND_LEARNERS`), trained on
    random scenes, then tested on random scenes with `BEYOND_OBSTACLES` obstacles."""
    s = scale_of(SCALES, scale)
    return make_jobs(list(BEYOND_LEARNERS), s["seeds"], s["rounds"], seeds_per_job=len(s["seeds"]),
                     test_rounds=s["test_rounds"], test_obstacles=BEYOND_OBSTACLES)


EXPERIMENTS: dict[str, Callable[[str], list[Job]]] = {
    "study": study_jobs, "sensitivity": sensitivity_jobs, "robots": robots_jobs, "beyond": beyond_jobs}


def run(name: str, scale: str = "paper", *, base: Config | None = None, **sweep_kw) -> dict[str, pd.DataFrame]:
    """Compute what is missing of experiment `name` at `scale` and return its logs.

    Rows carry the job's algorithm, its label (the sensitivity study's decision) and its
    override values.
    """
    sweep_kw.setdefault("cache", default_cache(scale))
    return run_sweep(EXPERIMENTS[name](scale), base=base, **sweep_kw)


def all_jobs(scale: str) -> list[Job]:
    """Every sweep job of the companion's experiments at `scale`, each once."""
    return list(dict.fromkeys(job for make in EXPERIMENTS.values() for job in make(scale)))


def missing(scale: str = "paper", cache=None) -> list[str]:
    """The sweep jobs at `scale` whose results are not all in the cache, one line each."""
    return [f"{j.algo} {j.label or 'study'} (seeds {list(j.seeds)}, overrides {dict(j.overrides)})"
            for j in uncached(all_jobs(scale), cache=cache or default_cache(scale))]


def compute(scale: str = "paper", *, cache=None, progress=None, **pool) -> dict[str, pd.DataFrame]:
    """Every sweep job at `scale` not in the cache, run; every trained job keeps its tables in the
    table store, so the later studies reuse the study's and the sensitivity study's training."""
    from ..io.tablestore import tables_dir

    return run_sweep(all_jobs(scale), cache=cache or default_cache(scale), progress=progress,
                     tables=str(tables_dir()), **pool)


def plans(scale: str = "paper", base=None, cache=None) -> dict:
    """The sweep jobs at `scale` (each trains and tests in one piece: no test units)."""
    return {"sweeps": (all_jobs(scale), [])}


SWEEPS = Study("sweeps", SCALES, compute, missing, plans, run, rule="longest first", core=True)
"""The sweeps, run first: longest first, each job training and then testing its tables."""
