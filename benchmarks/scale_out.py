"""Benchmark (not a test): the companion's rebuild on W Dask workers, predicted, and one
measured point that checks the prediction.

Usage::

    python benchmarks/scale_out.py [--workers 1 2 4 16 64] [--factor F]
    python benchmarks/scale_out.py --check single team [--check-workers 2]
    python benchmarks/scale_out.py --check confirmatory
    BOXPUSH_RESULTS_VERSION=2 python benchmarks/scale_out.py --check split

The first form prints `boxpush.study.scaleout.predict` for an empty results cache: per
phase of `companion.run_all` and worker count, the compute, the wall time and the tail, then
the rebuild's speed-up curve; once with every training whole, once split by seed where a
phase has more workers than trainings (results version 2: each seed's piece priced alone,
a batch of one). `--factor` scales every piece's cost (measured / estimated
seconds, e.g. from a `--check`). The second runs a plan on a Dask LocalCluster of
`--check-workers` processes into an empty temporary cache and table store: the contest's
tuning trials of the given learners (`contest.tuning_plan`, paper scale), or, given
"confirmatory", the confirmatory study (`confirmatory.plan`: 7 paper-scale trainings and
their units, about an hour on 2 workers), or, given "split" (results version 2 only), the
SQKF verdict's plan (one paper-scale training of 10 seeds and its units) with its training
split by seed, then the same training run whole in this process, to check that the merged
tables and log are the whole ones bit for bit. It prints the measured wall time beside the
one `scaleout.simulate` predicts for that plan, and the measured / estimated ratio of the
pieces' own times (the factor).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time


def check(learners: tuple[str, ...], workers: int) -> None:
    """Time one plan on `workers` Dask workers against its prediction (module docstring)."""
    from distributed import LocalCluster

    from boxpush import Config
    from boxpush.io.cache import ResultCache, default_cache
    from boxpush.io.tablestore import TableStore
    from boxpush.study import confirmatory, contest, scaleout, schedule
    from boxpush.study.multiverse import describe_piece, run_plan

    base = Config()
    split = learners == ("split",)
    if learners == ("confirmatory",):
        jobs, units, what = *confirmatory.plan("paper"), "the confirmatory study"
    elif split:
        jobs, units = contest.sqkf_plan("paper")
        what = "the SQKF verdict's plan, its training split by seed"
    else:
        jobs, units = contest.tuning_plan("paper", learners)
        what = f"tuning trials of {', '.join(learners)}"
    committed = ResultCache(default_cache("paper"))
    phase = scaleout.plan_phase("check", jobs, units, set(), base, committed,
                                schedule.StepsPerRound.from_cache(committed.folder))
    if split:
        phase = phase.split()
    predicted = scaleout.simulate(phase, workers)[0]
    with tempfile.TemporaryDirectory() as d, open(os.devnull, "w") as quiet, \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        progress = schedule.Progress(quiet, describe=describe_piece)
        t0 = time.time()
        store = TableStore(os.path.join(d, "tables"))
        run_plan(jobs, units, base=base, cache=ResultCache(os.path.join(d, "cache")),
                 store=store, scheduler=c.scheduler_address, progress=progress, split=split or None)
        wall = time.time() - t0
        if split:
            same = _same_as_whole(jobs, base, store, ResultCache(os.path.join(d, "cache")))
    ran = sum(t["end"] - t["start"] for t in progress.timings)
    estimated = dict(zip(phase.labels, phase.costs))
    for t in progress.timings:
        kind, item = t["job"]
        if kind == "train":
            label = f"train {item.algo} {item.label}" + (f" seed {jobs[0].seeds.index(item.seeds[0])}" if split else "")
            print(f"  {label}: {(t['end'] - t['start']) / 60:.2f} min measured, {estimated[label] / 60:.2f} estimated")
    print(f"{what}: {len(phase.costs)} pieces on {workers} Dask workers")
    print(f"measured wall {wall / 60:.2f} min; predicted {predicted / 60:.2f} min (measured / predicted "
          f"{wall / predicted:.2f}); pieces measured {ran / 60:.2f} CPU-min against {sum(phase.costs) / 60:.2f} "
          f"estimated (factor {ran / sum(phase.costs):.2f})")
    if split:
        print(f"merged tables and training log equal the whole training's, bit for bit: {same}")


def _same_as_whole(jobs, base, store, cache) -> bool:
    """Whether each split training's merged tables and log (in `store` and `cache`) are those of
    the same training run whole, here and now."""
    import numpy as np

    from boxpush import train
    from boxpush.io.tablestore import tables_key
    from boxpush.study.sweep import train_key, train_schema

    for job in jobs:
        whole = train(job.algo, job.seeds, job.rounds, job.config(base))
        merged = store.get(tables_key(job, base), job, base)
        log = (cache.get(train_key(job, base), train_schema(job, base)) or {}).get("train")
        if merged is None or log is None or not log.equals(whole.log) or merged.seeds != whole.tables.seeds:
            return False
        if any(not np.array_equal(merged.arrays[n], whole.tables.arrays[n]) for n in whole.tables.arrays):
            return False
    return True


MAX_MODELLED_WORKERS = 4096
"""Largest worker count the model is asked about (a prediction, so beyond `MAX_WORKERS`)."""


def factor(text: str) -> float:
    """argparse type of --factor: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}")
    return v


def main(argv=None) -> int:
    """The command line (module docstring); a mistake in it is one line and exit status 2."""
    from boxpush.arguments import OneLineParser, count_upto, parse_workers
    from boxpush.study.contest import SPACES

    p = OneLineParser(prog="scale_out", description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=count_upto(MAX_MODELLED_WORKERS), nargs="+", default=[1, 2, 4, 16, 64],
                   help="the worker counts to predict for")
    p.add_argument("--factor", type=factor, default=1.0, help="measured / estimated seconds of a piece")
    p.add_argument("--check", nargs="+", default=None,
                   help=f"learners whose tuning trials to run and time ({', '.join(SPACES)}), or confirmatory")
    p.add_argument("--check-workers", type=parse_workers, default=2, help="Dask workers of --check (default 2)")
    a = p.parse_args(argv)
    if a.check:
        unknown = [name for name in a.check if name not in SPACES]
        if unknown and a.check not in (["confirmatory"], ["split"]):
            print(f"scale_out: error: --check {' '.join(unknown)}: not a learner of the contest ({', '.join(SPACES)}); "
                  "or give confirmatory or split alone", file=sys.stderr)
            return 2
        if a.check == ["split"]:
            from boxpush.engine import RESULTS_VERSION

            if RESULTS_VERSION < 2:
                print("scale_out: error: --check split needs results version 2 (BOXPUSH_RESULTS_VERSION=2): under "
                      "version 1 a seed's result depends on its batch", file=sys.stderr)
                return 2
        check(tuple(a.check), a.check_workers)
        return 0
    import pandas as pd

    from boxpush.study import scaleout

    phases = scaleout.rebuild_phases("paper")
    for split in (False, True):
        table = scaleout.predict(phases, a.workers, a.factor, split=split)
        print("\n" + ("split by seed where there are more workers than trainings (results version 2)" if split
                      else "every training whole (results version 1)"))
        with pd.option_context("display.width", 200, "display.max_rows", 200):
            print(table.to_string(index=False, float_format=lambda x: f"{x:.1f}"))
            print(scaleout.speedup(table).to_string(index=False, float_format=lambda x: f"{x:.2f}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
