"""The companion's experiments: what each notebook's figures are computed from.

Every experiment is a list of `sweep.Job`s at a named scale; `run(name, scale)` computes
the missing ones through `sweep.run_sweep` (all cores, or a Dask cluster) into the results
cache and returns the combined logs. Notebooks call `run` and plot; `make reproduce` runs
``python -m boxpush study`` first so the notebooks only read the cache.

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
import sys
from collections.abc import Callable

import pandas as pd

from ..config import Config
from ..io.cache import ResultCache, default_cache
from . import confirmatory, contest, lenient, multiverse, why
from .schedule import Progress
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


def _scale(scale: str) -> dict:
    if scale not in SCALES:
        raise ValueError(f"scale {scale!r} is unknown: choose one of {sorted(SCALES)}")
    return SCALES[scale]


def study_jobs(scale: str = "paper") -> list[Job]:
    """Figs. 6-7: both algorithms, trained then tested before and after, one job per algorithm."""
    s = _scale(scale)
    return make_jobs(["single", "team"], s["seeds"], s["rounds"], seeds_per_job=len(s["seeds"]),
                     test_rounds=s["test_rounds"], test_before=True)


def sensitivity_jobs(scale: str = "paper") -> list[Job]:
    """One job per (decision, algorithm) at `scale`; the baseline is the Figs. 6-7 study."""
    s = _scale(scale)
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
    s = _scale(scale)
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


def main(argv=None) -> int:
    """``python -m boxpush.study.companion [--scale paper|quick] [--workers N] [--scheduler ADDR]``:
    compute every experiment of the companion at a scale into the results cache."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m boxpush.study.companion", description=main.__doc__.splitlines()[0])
    p.add_argument("--scale", choices=["paper", "quick"], default="paper",
                   help="paper: 10 seeds x 10,000 rounds (3-5 hours on 2 cores when nothing is cached); "
                   "quick: a smoke test of every experiment (default paper)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    p.add_argument("--scheduler", default=None, help="a Dask scheduler address, tcp://HOST:PORT")
    p.add_argument("--no-multiverse", action="store_true",
                   help="skip the pre-registered multiverse of map families x test protocols x decisions that "
                   "notebooks 05-08 read (boxpush.study.multiverse; the longest part at paper scale)")
    p.add_argument("--cached-only", action="store_true",
                   help="compute nothing: exit 0 if every result is in the cache, else 2 naming what is missing "
                   "(make test's check of the committed notebooks)")
    a = p.parse_args(argv)
    if a.cached_only:
        gaps = missing(a.scale, multiverse=not a.no_multiverse)
        if gaps:
            print(f"{p.prog}: error: {len(gaps)} result(s) at {a.scale} scale are not in {default_cache(a.scale)}, "
                  f"e.g. {gaps[0]}; compute them with `python -m boxpush.study.companion --scale {a.scale}`",
                  file=sys.stderr)
            return 2
        print(f"every result at {a.scale} scale is in {default_cache(a.scale)}", file=sys.stderr)
        return 0
    run_all(a.scale, workers=a.workers, scheduler=a.scheduler, multiverse=not a.no_multiverse)
    return 0


def all_jobs(scale: str) -> list[Job]:
    """Every sweep job of the companion's experiments at `scale`, each once."""
    return list(dict.fromkeys(job for make in EXPERIMENTS.values() for job in make(scale)))


def missing(scale: str = "paper", *, cache=None, multiverse: bool = True) -> list[str]:
    """What `run_all(scale)` would compute: its sweep jobs and multiverse decisions not in the cache."""
    from .multiverse import available_decisions, cached_decisions

    cache = cache or default_cache(scale)
    gaps = [f"{j.algo} {j.label or 'study'} (seeds {list(j.seeds)}, overrides {dict(j.overrides)})"
            for j in uncached(all_jobs(scale), cache=cache)]
    if multiverse:
        from .confirmatory import missing as confirmatory_missing
        from .multiverse import describe_piece

        done = set(cached_decisions(scale, cache=ResultCache(cache)))
        gaps += [f"the multiverse decision {d!r}" for d in available_decisions() if d not in done]
        gaps += [f"the confirmatory {describe_piece(('test', u))} unit"
                 for u in confirmatory_missing(scale, cache=ResultCache(cache))]
        from .why import missing as why_missing

        gaps += [f"the mechanism study's {gap}" for gap in why_missing(scale, cache=ResultCache(cache))]
        from .contest import missing as sqkf_missing
        from .contest import tuning_missing

        gaps += [f"the SQKF verdict's {describe_piece(('test', u))} unit"
                 for u in sqkf_missing(scale, cache=ResultCache(cache))]
        gaps += [f"the contest's tuning trial {u.job.label!r}" for u in tuning_missing(scale, cache=ResultCache(cache))]
        from .lenient import LENIENT_PROBES, lenient_key

        gaps += [f"Lenient Q's diagnosis trace {label!r}" for label, setting in LENIENT_PROBES.items()
                 if not ResultCache(cache).is_valid(lenient_key(setting, scale)[0])]
        from .contest import contest_missing

        gaps += [f"the contest's {describe_piece(('test', u))} unit"
                 for u in contest_missing(scale, cache=ResultCache(cache))]
    return gaps


def _named(stream, what: str) -> Progress:
    return Progress(stream, describe=lambda piece: f"{what} {multiverse.describe_piece(piece)}")


def _sweeps(scale, *, cache, stream, **pool):
    from ..io.tablestore import tables_dir

    # every trained job keeps its tables in the store (issue 9), so the multiverse reuses the
    # study's and the sensitivity study's training instead of repeating it
    progress = Progress(stream)
    run_sweep(all_jobs(scale), cache=cache, progress=progress, tables=str(tables_dir()), **pool)
    return progress


def _study(module, function: str, what: str) -> Callable:
    """The phase that runs the study ``module.function`` (looked up when it runs), its
    progress lines named `what`."""
    def phase(scale, *, cache, stream, **pool):
        progress = _named(stream, what)
        getattr(module, function)(scale, cache=cache, progress=progress, **pool)
        return progress
    return phase


def _lenient(scale, *, cache, stream, **pool):
    lenient.run_lenient_diagnosis(scale, cache=cache)  # four traces, in this process
    return None


PHASES: dict[str, Callable] = {
    "sweeps": _sweeps,
    "multiverse": _study(multiverse, "run_multiverse", "multiverse"),  # test rounds into the results cache
    "confirmatory": _study(confirmatory, "run", "confirmatory"),  # the version-2 verdict's held-out study
    "mechanism": _study(why, "run", "mechanism"),
    "SQKF verdict": _study(contest, "run_sqkf", "SQKF"),  # SQKF at its defaults on the held-out family
    "tuning": _study(contest, "run_tuning", "tuning"),
    "Lenient Q's diagnosis": _lenient,
    "contest": _study(contest, "run_contest", "contest"),
}
"""`run_all`'s phases in the order it runs them, each ``phase(scale, *, cache, stream,
workers, scheduler)`` computing what its experiment lacks into the results cache (returning its
`Progress`, or None in process). Each starts when the one before has ended, so a rebuild's
wall time is the sum of its phases' (benchmarks/rebuild.py times them one by one). A phase
reuses the tables earlier ones kept in the table store: the multiverse, the confirmatory
study and the mechanism study's paper-scale points test trainings of the sweeps (the study's
trainings are the multiverse's baseline) and of the multiverse."""


def run_all(scale: str = "paper", *, workers: int | None = None, scheduler: str | None = None,
            cache=None, stream=None, multiverse: bool = True, phases=None) -> float:
    """Compute every experiment of the companion at `scale`: the `PHASES` (or those named
    in `phases`), in their order, each computing what the cache lacks.

    Progress goes to `stream` (default stderr): the plan with its estimated compute, then
    one line per job (cached, or run with its time against its estimate) with a running
    ETA, and at the end the tail (first worker idle to last job end). Returns the sweeps'
    tail in seconds (0 when they do not run).

    Unless `multiverse` is False (then only the sweeps), the sweeps are followed by the
    pre-registered multiverse (`boxpush.study.multiverse`, notebooks 05-08), the
    confirmatory study of the verdict's version 2 (`confirmatory`, notebook 07), the
    mechanism study (`why`, notebook 10), SQKF's training for its verdict, the contest's
    tuning trials, Lenient Q's diagnosis (`lenient`) and the contest of the tuned learners
    (`contest`, notebook 09).
    """
    cache = cache or default_cache(scale)
    names = list(phases) if phases is not None else (list(PHASES) if multiverse else ["sweeps"])
    unknown = [n for n in names if n not in PHASES]
    if unknown:
        raise ValueError(f"unknown phase(s) {unknown}: the phases are {list(PHASES)}")
    tail = 0.0
    for name in [n for n in PHASES if n in names]:  # in run order, whatever order was asked
        progress = PHASES[name](scale, workers=workers, scheduler=scheduler, cache=cache, stream=stream)
        if name == "sweeps":
            tail = progress.tail_seconds
    return tail


if __name__ == "__main__":
    raise SystemExit(main())
