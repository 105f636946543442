"""The companion's studies, in order: what each notebook's figures are computed from.

`STUDIES` is the one ordered list of the companion's studies (each a `declaration.Study`
declared in its own module); `run_all(scale)` computes what each lacks, one after the
other, and `missing(scale)` names what the results cache lacks. ``python -m
boxpush.study.companion`` (``make reproduce``) runs them; the notebooks only read the cache.

Scales:

* ``paper``: the paper's protocol, 10 seeds per condition, 10,000 training rounds of at
  most 5,000 steps, then 50 test rounds per seed on the 11-obstacle map. The Figs. 6-7
  study tests before and after training; the sensitivity study runs every decision that
  could change the verdict, one at a time, at this same scale, its baseline being the
  Figs. 6-7 study itself (the same jobs, so the same cache entries). A study may declare a
  reduced paper scale of its own (the mechanism study's, `why.SCALES`).
* ``quick``: everything at a toy scale (3 seeds, 20 rounds, 3 test rounds) so that all
  notebooks execute in minutes (``make reproduce QUICK=1``, and the notebook tests).

Adding a study: declare a `Study` in its module and add it to `STUDIES` (CONTRIBUTING.md,
"Adding a study").
"""

from __future__ import annotations

import sys

from ..io.cache import ResultCache, default_cache
from ..io.tablestore import usable_tables_dir
from ..safeio import clip
from . import confirmatory, contest, experiments, lenient, multiverse, rerank, why
from .declaration import Study

STUDIES: dict[str, Study] = {s.name: s for s in (
    experiments.SWEEPS,
    multiverse.STUDY,  # test rounds into the results cache
    confirmatory.STUDY,  # the version-2 verdict's held-out study
    why.STUDY,
    contest.SQKF_VERDICT,  # SQKF at its defaults on the held-out family
    contest.TUNING,
    lenient.DIAGNOSIS,
    contest.CONTEST,
    rerank.STUDY,  # the contest's second round: frozen-greedy, 20 seeds (version 2 on)
)}
"""Every study of the companion by name, in the order `run_all` runs them. Each starts when the
one before has ended, so a rebuild's wall time is the sum of its studies' (benchmarks/rebuild.py
times them one by one). A study reuses the tables earlier ones kept in the table store: the
multiverse, the confirmatory study and the mechanism study's paper-scale points test trainings
of the sweeps (the study's trainings are the multiverse's baseline) and of the multiverse."""


def chosen(names=None, *, multiverse: bool = True) -> list[Study]:
    """The studies named (all by default; the sweeps alone when not `multiverse`), in run order,
    whatever order they were asked in; an unknown name is one clear error."""
    names = list(names) if names is not None else [n for n, s in STUDIES.items() if multiverse or s.core]
    unknown = [n for n in names if n not in STUDIES]
    if unknown:
        raise ValueError(f"unknown phase(s) {unknown}: the phases are {list(STUDIES)}")
    return [s for n, s in STUDIES.items() if n in names]


def missing(scale: str = "paper", *, cache=None, multiverse: bool = True) -> list[str]:
    """What `run_all(scale)` would compute: every study's results not in the cache, one line each."""
    cache = ResultCache(cache or default_cache(scale)) if not isinstance(cache, ResultCache) else cache
    return [gap for study in chosen(multiverse=multiverse) for gap in study.missing(scale, cache)]


def run_all(scale: str = "paper", *, workers: int | None = None, scheduler: str | None = None,
            cache=None, stream=None, multiverse: bool = True, phases=None) -> float:
    """Compute every study of the companion at `scale`: the `STUDIES` (or those named in
    `phases`), in their order, each computing what the cache lacks.

    Progress goes to `stream` (default stderr): the plan with its estimated compute, then
    one line per job (cached, or run with its time against its estimate) with a running
    ETA, and at the end the tail (first worker idle to last job end). Returns the sweeps'
    tail in seconds (0 when they do not run).

    Unless `multiverse` is False (then only the sweeps), the sweeps are followed by the
    pre-registered multiverse (`boxpush.study.multiverse`, notebooks 05-08), the
    confirmatory study of the verdict's version 2 (`confirmatory`, notebook 07), the
    mechanism study (`why`, notebook 10), SQKF's training for its verdict, the contest's
    tuning trials, Lenient Q's diagnosis (`lenient`) and the contest of the tuned learners
    (`contest`, notebook 09). The dynamic world's study and its reduced sweep
    (`boxpush.study.dynamic.STUDY` and ``SWEEP``, after the contest, since its best two
    learners are the contest's) join this list with their results and notebook 11: until
    then `missing("paper")` stays empty for the committed cache and ``make reproduce`` does
    not start hours of training a reader did not ask for.
    """
    cache = cache or default_cache(scale)
    usable_tables_dir()  # where every study keeps its trainings: refused now, not by each job
    tail = 0.0
    for study in chosen(phases, multiverse=multiverse):
        progress = study.run(scale, workers=workers, scheduler=scheduler, cache=cache, stream=stream)
        if study.core and progress is not None:
            tail = progress.tail_seconds
    return tail


def main(argv=None) -> int:
    """``python -m boxpush.study.companion [--scale paper|quick] [--workers N] [--scheduler ADDR]``:
    compute every experiment of the companion at a scale into the results cache.

    A mistake (a flag, an unusable scheduler or table store, jobs that failed twice) is one
    line on stderr and exit status 2, as on the command line (`boxpush.cli.app`)."""
    from ..arguments import OneLineParser, parse_workers
    from ..io.runfolder import FolderError
    from .executors import ClusterError, check_address
    from .runner import SweepError

    p = OneLineParser(prog="python -m boxpush.study.companion", description=main.__doc__.splitlines()[0])
    p.add_argument("--scale", choices=["paper", "quick"], default="paper",
                   help="paper: 10 seeds x 10,000 rounds (3-5 hours on 2 cores when nothing is cached); "
                   "quick: a smoke test of every experiment (default paper)")
    p.add_argument("--workers", type=parse_workers, default=None, metavar="W",
                   help="local processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="a Dask scheduler instead")
    p.add_argument("--no-multiverse", action="store_true",
                   help="skip the pre-registered multiverse of map families x test protocols x decisions that "
                   "notebooks 05-08 read (boxpush.study.multiverse; the longest part at paper scale)")
    p.add_argument("--cached-only", action="store_true",
                   help="compute nothing: exit 0 if every result is in the cache, else 2 naming what is missing "
                   "(make test's check of the committed notebooks)")
    a = p.parse_args(argv)

    def error(text) -> int:
        print(f"{p.prog}: error: {clip(text, 2000)}", file=sys.stderr)
        return 2

    if a.cached_only:
        gaps = missing(a.scale, multiverse=not a.no_multiverse)
        if gaps:
            return error(f"{len(gaps)} result(s) at {a.scale} scale are not in {default_cache(a.scale)}, e.g. "
                         f"{gaps[0]}; compute them with `python -m boxpush.study.companion --scale {a.scale}`")
        print(f"every result at {a.scale} scale is in {default_cache(a.scale)}", file=sys.stderr)
        return 0
    if a.scheduler:
        try:
            check_address(a.scheduler)
        except ClusterError as e:
            return error(f"--scheduler {e}")
    try:
        run_all(a.scale, workers=a.workers, scheduler=a.scheduler, multiverse=not a.no_multiverse)
    except SweepError as e:
        return error(f"{e.summary()}; the finished jobs are in {default_cache(a.scale)}")
    except (ClusterError, FolderError, ValueError) as e:
        return error(e)
    except KeyboardInterrupt:
        print(f"{p.prog}: interrupted; the finished jobs are in {default_cache(a.scale)}", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
