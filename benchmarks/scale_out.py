"""Benchmark (not a test): the companion's rebuild on W Dask workers, predicted, and one
measured point that checks the prediction.

Usage::

    python benchmarks/scale_out.py [--workers 1 2 4 16 64] [--factor F]
    python benchmarks/scale_out.py --check single team [--check-workers 2]
    python benchmarks/scale_out.py --check confirmatory

The first form prints `boxpush.study.scaleout.predict` for an empty results cache: per
phase of `companion.run_all` and worker count, the compute, the wall time and the tail, then
the rebuild's speed-up curve; once with every training whole, once split by seed where a
phase has more workers than trainings (results version 2: each seed's piece priced alone,
a batch of one). `--factor` scales every piece's cost (measured / estimated
seconds, e.g. from a `--check`). The second runs a plan on a Dask LocalCluster of
`--check-workers` processes into an empty temporary cache and table store: the contest's
tuning trials of the given learners (`contest.tuning_plan`, paper scale), or, given
"confirmatory", the confirmatory study (`confirmatory.plan`: 7 paper-scale trainings and
their units, about an hour on 2 workers). It prints the measured wall time beside the one
`scaleout.simulate` predicts for that plan, and the measured / estimated ratio of the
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
    if learners == ("confirmatory",):
        jobs, units, what = *confirmatory.plan("paper"), "the confirmatory study"
    else:
        jobs, units = contest.tuning_plan("paper", learners)
        what = f"tuning trials of {', '.join(learners)}"
    committed = ResultCache(default_cache("paper"))
    phase = scaleout.plan_phase("check", jobs, units, set(), base, committed,
                                schedule.StepsPerRound.from_cache(committed.folder))
    predicted = scaleout.simulate(phase, workers)[0]
    with tempfile.TemporaryDirectory() as d, open(os.devnull, "w") as quiet, \
            LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        progress = schedule.Progress(quiet, describe=describe_piece)
        t0 = time.time()
        run_plan(jobs, units, base=base, cache=ResultCache(os.path.join(d, "cache")),
                 store=TableStore(os.path.join(d, "tables")), scheduler=c.scheduler_address, progress=progress)
        wall = time.time() - t0
    ran = sum(t["end"] - t["start"] for t in progress.timings)
    estimated = dict(zip(phase.labels, phase.costs))
    for t in progress.timings:
        kind, item = t["job"]
        if kind == "train":
            label = f"train {item.algo} {item.label}"
            print(f"  {label}: {(t['end'] - t['start']) / 60:.2f} min measured, {estimated[label] / 60:.2f} estimated")
    print(f"{what}: {len(phase.costs)} pieces on {workers} Dask workers")
    print(f"measured wall {wall / 60:.2f} min; predicted {predicted / 60:.2f} min (measured / predicted "
          f"{wall / predicted:.2f}); pieces measured {ran / 60:.2f} CPU-min against {sum(phase.costs) / 60:.2f} "
          f"estimated (factor {ran / sum(phase.costs):.2f})")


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
        if unknown and a.check != ["confirmatory"]:
            print(f"scale_out: error: --check {' '.join(unknown)}: not a learner of the contest ({', '.join(SPACES)}); "
                  "or give confirmatory alone", file=sys.stderr)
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
