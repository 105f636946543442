"""``python -m boxpush verdict`` (see `boxpush.cli.app`): the pre-registered verdict of the multiverse,
by version 1's rules (the headline world, the robustness table) or version 2's (``--rules v2``: the
confirmatory study's co-primary table and the exploratory dashboard), from the results cache or
computing what is missing (``--compute``), behind the guards of `boxpush.cli.outputs`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from .outputs import check_scheduler, cluster_errors, locked_out, results_folder, write_csvs
from .support import CliError, Stages, StopSignals, framed, report_stop, say

__all__ = ["VERDICT_FILES", "VERDICT_FILES_V2", "cmd_verdict", "verdict_v2"]

VERDICT_FILES = ("verdicts.csv", "robustness.csv")
VERDICT_FILES_V2 = ("coprimary.csv", "dashboard.csv")


def _verdict_decisions(args) -> list[str]:
    """--decision names checked against the multiverse's; without --compute, only complete ones
    (and none while the baseline is not complete). The baseline is always among them (first):
    every decision is judged with the baseline's teams of the learners it does not concern
    (`multiverse.verdicts`), and the headline world is the baseline's; without it 58 of 144
    verdicts differed and the headline was empty."""
    from ..study import multiverse as M

    known = M.available_decisions()
    for d in args.decision or ():
        if d not in known:
            raise CliError(f"--decision {d!r} is not a decision of the multiverse: choose among "
                           + ", ".join(repr(k) for k in known))
    chosen = list(dict.fromkeys([M.BASELINE, *(args.decision or known)]))
    if args.compute:
        return chosen
    cached = M.cached_decisions(args.scale, decisions=chosen)
    missing = [d for d in chosen if d not in cached]
    if args.decision and missing:
        raise CliError(f"decision(s) {', '.join(map(repr, missing))} not computed at {args.scale} scale in "
                       "the results cache; add --compute to compute them")
    if not cached:
        raise CliError(f"no decision of the multiverse is computed at {args.scale} scale in the results cache; "
                       "add --compute to compute them")
    if M.BASELINE not in cached:  # a unit of it is missing or not valid (named on stderr): never judge without it
        raise CliError(f"the decision {M.BASELINE!r}, which every other is compared with, is not (validly) computed at "
                       f"{args.scale} scale in the results cache; add --compute to compute it")
    return cached


def cmd_verdict(args, argv: Sequence[str], prog: str) -> int:
    """``verdict``: the pre-registered verdict of the multiverse (`boxpush.study.multiverse`) from the
    results cache (computing what is missing with --compute): the headline world, the
    robustness table and the verdict counts per decision."""
    out = results_folder(args)
    if args.scheduler:
        check_scheduler(args.scheduler)
    files = VERDICT_FILES_V2 if args.rules == "v2" else VERDICT_FILES
    with locked_out(out, files, args.force):
        return _verdict_locked(args, prog, out)


def _verdict_locked(args, prog: str, out: Path | None) -> int:
    import pandas as pd

    from ..figures.multiverse import verdict_counts
    from ..io.cache import default_cache
    from ..io.tablestore import tables_dir
    from ..judge import worlds as W
    from ..judge.verdict import OUTCOMES
    from ..study import multiverse as M
    from ..study.schedule import Progress

    decisions = _verdict_decisions(args)
    progress = Progress(sys.stderr, describe=M.describe_piece) if args.compute else None
    stages = Stages(prog, 3 if args.rules == "v2" else 2)
    stages.begin(f"the multiverse's test rounds, {len(decisions)} decision(s), "
                 + ("computing what is missing" if args.compute else "from the results cache"))
    try:
        with StopSignals(), cluster_errors():
            log = M.run_multiverse(args.scale, decisions=decisions, workers=args.workers if args.compute else 0,
                                   scheduler=args.scheduler if args.compute else None, progress=progress)
    except KeyboardInterrupt as e:
        if progress is None or not progress.total:
            return report_stop(prog, e, "stopped before any piece ran")
        kept = progress.total - len(progress.left)
        return report_stop(prog, e, f"{kept} finished piece(s) of {progress.total} kept in {default_cache(args.scale)} "
                        f"(tables in {tables_dir()}), {len(progress.left)} not run; the same command goes on from them")
    if args.rules == "v2":
        return verdict_v2(args, log, decisions, out, progress, stages)
    stages.begin("judging every world by the version-1 rules")
    judged = M.verdicts(log)
    table = W.robustness_table(judged, args.metric)
    head = W.headline(judged)
    added = args.decision and M.BASELINE not in args.decision
    say(f"{len(log):,} test rounds at {args.scale} scale; {log['seed'].nunique()} seeds; decisions: "
        + ", ".join(decisions) + (f" ({M.BASELINE!r} added: every decision is compared with it)" if added else ""))
    with pd.option_context("display.max_colwidth", 40):
        say("\nheadline world (random11, tau restarting, learning on, baseline decisions):")
        print(framed(head[["claim", "metric", "estimate", "ci_low", "ci_high", "verdict"]]))
        say(f"\nin how many worlds each claim is reproduced, on {args.metric}:")
        print(framed(table[["claim", *OUTCOMES, "worlds"]]))
        print(framed(verdict_counts(judged, args.metric, by=("decision",))))
    for _, r in table.iterrows():
        say(f"{r['claim']}: hinges on {r['hinges on']}; verdict moves with {r['verdict moves with']}")
    if out is not None:
        write_csvs(out, dict(zip(VERDICT_FILES, (judged, table))))
    return 0


def verdict_v2(args, log, decisions: list[str], out: Path | None, progress, stages: Stages) -> int:
    """The version-2 verdict: the co-primary table of the confirmatory study on the held-out
    family (computed with --compute, else from the cache) and the exploratory dashboard of the
    multiverse's distinct worlds, with seeds x maps intervals."""
    import pandas as pd

    from ..config import Config
    from ..figures.verdict import coprimary_table
    from ..judge import tables as T
    from ..study import confirmatory
    from ..study.multiverse import DECISIONS

    max_steps = Config().max_steps
    if not args.compute and confirmatory.missing(args.scale):
        n = len(confirmatory.missing(args.scale))
        raise CliError(f"the confirmatory study (held-out family) at {args.scale} scale has {n} test unit(s) not in "
                       "the results cache; add --compute to compute them, or --rules v1 for version 1's verdict")
    stages.begin("the confirmatory study's test rounds on the held-out family")
    with StopSignals(), cluster_errors():
        test = confirmatory.run(args.scale, workers=args.workers if args.compute else 0,
                                scheduler=args.scheduler if args.compute else None, progress=progress)
    stages.begin("judging the co-primary comparisons and the dashboard's worlds")
    table = T.coprimary(test, max_steps)
    board = T.dashboard(log, max_steps, args.metric, decisions=DECISIONS)
    say(f"version-2 rules; confirmatory: {len(test):,} test rounds on the held-out family at {args.scale} scale, "
        f"{test['seed'].nunique()} seeds x {test['map'].nunique()} maps; exploratory: {len(log):,} test rounds, "
        "decisions: " + ", ".join(decisions))
    with pd.option_context("display.max_colwidth", 40, "display.max_columns", 20):
        for mode in T.modes_held(table):  # learning on, off and frozen-greedy apart, never pooled
            shown = coprimary_table(table, test=mode).drop(columns=["test rounds"])
            say(f"\nco-primary comparisons, test rounds: {mode} "
                "(effect: positive = as the paper claims; 95% interval over seeds x maps):")
            print(framed(shown[["verdict", *shown.columns.drop("verdict")]] if "verdict" in shown else shown))
        say(f"\nexploratory dashboard, on {args.metric} (distinct worlds per outcome; not a frequency: worlds share "
            "tables, maps and zero-table units):")
        print(framed(T.outcome_counts(board)))
    if out is not None:
        write_csvs(out, dict(zip(VERDICT_FILES_V2, (table, board))))
    return 0
