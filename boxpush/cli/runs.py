"""``python -m boxpush evaluate | render | sweep | study | verdict`` (see `boxpush.cli.app`).

Size (~430 lines): the five commands that run work share one set of guards, the output
folder's lock and its refusal to overwrite, the Dask scheduler's check and its error lines, and
the stop signals; kept with them, each command is a short function over those guards.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

from tqdm import tqdm

from ..config import MAX_SEEDS, Config
from ..evaluation import evaluate
from ..io.archives import write_json, write_together
from ..io.files import (
    CHECKPOINT_NAME,
    FORMAT_VERSION,
    load_config,
    load_tables,
    package_version,
)
from ..io.logs import save_log
from ..io.runfolder import Staging, locked, locked_file, output_dir, output_file
from ..learners.registry import check_config
from ..safeio import clip, short
from ..training import Tables
from .support import (
    EVALUATION_FILE,
    LOG_FILE,
    RUN_FILE,
    TABLES_FILE,
    WIDTH,
    CliError,
    Stages,
    StopSignals,
    config_values,
    framed,
    load_map_named,
    one_line,
    one_seed,
    out_folder,
    progress_bar,
    report_stop,
    say,
    versions,
)

# --------------------------------------------------------------------------- evaluate, render


def cmd_evaluate(args, argv: Sequence[str], prog: str) -> int:
    """``evaluate``: test rounds on a fixed map; writes evaluation.csv and run.json."""
    out = output_dir(args.out)
    tables = _tables_to_test(args)
    config = tables.config.replace(max_steps=args.max_steps) if args.max_steps else tables.config
    scene = load_map_named(args.map, config)
    with locked(out):
        out_folder(out, args.force, keep=(CHECKPOINT_NAME, TABLES_FILE, LOG_FILE))
        seed = one_seed(args, "evaluate")
        teams = len(tables.q)
        with progress_bar(teams * args.rounds, "round", f"evaluate ({teams} team(s) x {args.rounds} rounds)") as bar:
            ev = evaluate(tables, scene, rounds=args.rounds, config=config, learn=not args.no_learn, seed=seed,
                          on_round=bar.update)
        staging = Staging(out)
        work = staging.fresh()  # both files complete beside the old ones, then swapped in
        info = {"tables": str(args.tables) if args.tables else f"zero {tables.algo} tables",
                "map": scene.to_dict(), "learn": not args.no_learn, "seed": seed}
        try:
            save_log(work / EVALUATION_FILE, ev, config=config, seeds=tables.seeds, info=info)
            write_json(work / RUN_FILE, {
                "format": "boxpush-run", "format_version": FORMAT_VERSION, "command": "evaluate",
                "status": "finished", "boxpush_version": package_version(),
                "command_line": shlex.join(["python", "-m", "boxpush", *argv]), "algo": tables.algo,
                "seeds": list(tables.seeds), "rounds": args.rounds, "config": config.to_dict(),
                **info, "outputs": {"evaluation": EVALUATION_FILE}, "versions": versions()})
        except BaseException:
            staging.discard()  # e.g. a full disk: the old results stay as they were
            raise
        staging.swap_in([EVALUATION_FILE, EVALUATION_FILE + ".json", RUN_FILE], stale=())
    protocol = "tables frozen (--no-learn)" if args.no_learn else \
        "the robots went on learning during each test round, as in the paper; --no-learn freezes the tables"
    say(f"evaluated {len(tables.q)} team(s) x {args.rounds} rounds on map {scene.name!r}: success rate "
        f"{ev.success.mean():.3f}, mean steps {ev.steps.mean():.1f} ({protocol}); wrote {out / EVALUATION_FILE}, "
        f"{out / (EVALUATION_FILE + '.json')}, {out / RUN_FILE}")
    return 0


def _tables_to_test(args) -> Tables:
    """evaluate's tables: the --tables file, or one team's zero tables of --zero-tables ALGO
    (argparse makes sure exactly one is given)."""
    if args.config and not args.zero_tables:
        raise CliError("--config goes with --zero-tables (a tables file holds its own config)")
    if args.tables:
        return load_tables(args.tables)
    base = load_config(args.config) if args.config else Config()
    return Tables.zeros(args.zero_tables, base.replace(algorithm=args.zero_tables), k=1)


def cmd_render(args, argv: Sequence[str], prog: str) -> int:
    """``render``: one round as an animation, via `boxpush.figures.rendering.render_round`."""
    out = output_file(args.out, args.force)
    if out.suffix.lower() != ".gif":
        raise CliError(f"--out {short(args.out)}: render writes an animated GIF only; give a name ending in .gif")
    with locked_file(out):
        output_file(args.out, args.force)  # again, now that no other command can be writing it
        return _render_locked(args, out)


def _render_locked(args, out: Path) -> int:
    tables = load_tables(args.tables)
    if args.team >= len(tables.q):
        raise CliError(f"--team {args.team}: {args.tables} holds {len(tables.q)} team(s)")
    scene = load_map_named(args.map, tables.config)
    try:
        from ..figures.rendering import render_round
    except ImportError as e:
        raise CliError(f"render is unavailable: {one_line(e)}", status=1) from None
    seed = one_seed(args, "render")
    limit = args.max_steps or tables.config.max_steps
    with progress_bar(limit, "step", f"render team {args.team}") as bar:
        info = render_round(tables, scene, config=None, path=out, seed=seed, every=args.every,
                            max_steps=args.max_steps, learn=not args.no_learn, team=args.team,
                            on_step=lambda step: bar.update(step - bar.n))  # writes atomically
    say(f"wrote {out}: {info['frames']} frames of a {info['steps']}-step round "
        f"({'goal reached' if info['success'] else 'goal not reached'})")
    return 0


_SET_CLASHES = {"algorithm": "--algo", "rounds": "--rounds", "map": "(sweeps train on random scenes)"}
"""Config fields a --set may not sweep, and the flag that sets them instead."""


def _grid(items: Sequence[str], base: Config, args=None) -> dict[str, list]:
    """--set FIELD=V1,V2 values as a grid, each value checked by building a Config with it."""
    grid: dict[str, list] = {}
    for item in items:
        if item.partition("=")[0] == "max_steps" and args is not None and args.max_steps is not None:
            raise CliError("--set max_steps: clashes with --max-steps; give one of them")
        field, parsed = config_values(item, base, _SET_CLASHES, several=True)
        if field in grid:
            raise CliError(f"--set {field}: given twice; list all its values in one --set")
        if len(set(map(repr, parsed))) != len(parsed):
            raise CliError(f"--set {field}: a value is repeated ({short(item.partition('=')[2])})")
        grid[field] = parsed
    return grid


def _check_scheduler(address: str) -> None:
    """Refuse a Dask scheduler that cannot be used (`executors.check_address`), in one line."""
    from ..study.executors import ClusterError, check_address

    try:
        check_address(address)
    except ClusterError as e:
        raise CliError(f"--scheduler {e}") from None


@contextlib.contextmanager
def _cluster_errors() -> Iterator[None]:
    """A Dask scheduler that goes away or stops answering during the run: one line, exit 2."""
    from ..study.executors import ClusterError

    try:
        yield
    except ClusterError as e:
        raise CliError(f"--scheduler {e}; what finished is kept in the results cache") from None


def _results_folder(args) -> Path | None:
    """--out as a folder (or creatable); what it holds is checked once it is locked (`_refuse_held`)."""
    return None if args.out is None else output_dir(args.out)


def _refuse_held(out: Path | None, names: Sequence[str], force: bool) -> None:
    """Refuse an --out that already holds any of `names`, unless `force`."""
    held = [n for n in names if out is not None and (out / n).exists()]
    if held and not force:
        raise CliError(f"{out}: already holds {', '.join(held)}; use --force to replace them")


@contextlib.contextmanager
def _locked_out(out: Path | None, names: Sequence[str], force: bool) -> Iterator[None]:
    """Lock --out for the command's life (a second command on it is refused at once), then refuse
    what it holds without --force; nothing to lock without --out."""
    if out is None:
        yield
        return
    with locked(out):
        _refuse_held(out, names, force)
        yield


def write_csvs(out: Path, frames: dict) -> None:
    """Write each data frame as ``out/NAME`` (CSV, no index) as one change (`write_together`):
    a failure (a full disk, a NAME that is a folder) leaves the old files or the new ones,
    never some of each."""
    write_together([(out / name, df.to_csv(index=False)) for name, df in frames.items()])


def _sweep_targets(args) -> tuple[Path | None, Path]:
    """--out and --cache checked before any work: folders (or creatable), the cache writable."""
    out = _results_folder(args)
    from ..io.cache import DEFAULT_CACHE

    cache = output_dir(args.cache, "--cache") if args.cache is not None else DEFAULT_CACHE
    if cache.exists() and not os.access(cache, os.W_OK | os.X_OK):
        raise CliError(f"{cache}: the results cache is not writable")
    return out, cache


def cmd_sweep(args, argv: Sequence[str], prog: str) -> int:
    from ..study.schedule import Progress
    from ..study.sweep import SweepError, make_jobs, run_sweep

    if len(set(args.seed)) != len(args.seed):
        dup = sorted({s for s in args.seed if args.seed.count(s) > 1})
        raise CliError(f"--seed repeats {', '.join(map(str, dup))}: each seed is one independent run")
    if len(args.seed) > MAX_SEEDS:
        raise CliError(f"--seed: {len(args.seed)} seeds, at most {MAX_SEEDS:,}")
    if len(set(args.algo)) != len(args.algo):
        raise CliError(f"--algo repeats an algorithm ({' '.join(args.algo)})")
    base = Config() if args.max_steps is None else Config(max_steps=args.max_steps)
    grid = _grid(args.set, base, args)
    out, cache = _sweep_targets(args)
    if args.scheduler:
        _check_scheduler(args.scheduler)
    jobs = make_jobs(args.algo, args.seed, args.rounds, grid, seeds_per_job=args.seeds_per_job,
                     test_rounds=args.test_rounds, test_before=args.test_before)
    for job in jobs:  # a parameter its learner does not read, refused before any job runs
        check_config(job.config(base))
    with _locked_out(out, ("train.csv", "test.csv"), args.force):
        # On a terminal, a bar and the jobs' lines at the end; piped (a log, CI, nohup), a line
        # per job as it ends, with the ETA (`schedule.Progress`), so a long sweep is never silent.
        progress = None if sys.stderr.isatty() else Progress(sys.stderr)
        bar = tqdm(total=len(jobs), unit="job", disable=progress is not None, desc="sweep")
        lines = []
        kept = {"cached", "ran", "retried"}

        def done(job, how):
            bar.update(1)
            lines.append(f"{how}: {job.algo} seeds {list(job.seeds)} {dict(job.overrides)}")

        try:
            with StopSignals(), _cluster_errors():
                res = run_sweep(jobs, base=base, cache=cache, workers=args.workers, scheduler=args.scheduler,
                                on_done=done, progress=progress)
        except SweepError as e:
            job, err = next(iter(e.failures.items()))
            raise CliError(f"{len(e.failures)} job(s) failed twice, e.g. {job.algo} seeds {list(job.seeds)} "
                           f"{dict(job.overrides)}: {type(err).__name__}: {clip(err)}; "
                           "the other jobs are in the cache") from None
        except KeyboardInterrupt as e:
            bar.close()
            n = sum(line.split(":", 1)[0] in kept for line in lines)
            return report_stop(prog, e, f"{n} finished job(s) kept in {cache}, {len(jobs) - n} not run; "
                            "the same command goes on from them")
        finally:
            bar.close()
        if progress is None:
            for line in lines:
                say(line, file=sys.stderr)
        keys = ["algo", *grid]
        summary = res["train"].groupby(keys, sort=False).agg(rounds=("round", "size"),
                                                              success=("success", "mean"), steps=("steps", "mean"))
        if "test" in res:
            t = res["test"].groupby([*keys, "after"], sort=False)["steps"].mean().unstack("after")
            summary = summary.join(t.rename(columns={False: "test_steps_before", True: "test_steps_after"}))
        print(summary.to_string(line_width=WIDTH))
        if out is not None:
            write_csvs(out, {f"{name}.csv": df for name, df in res.items()})
    return 0


def cmd_study(args, argv: Sequence[str], prog: str) -> int:
    from ..study.companion import STUDIES, run_all
    from ..study.sweep import SweepError

    unknown = [n for n in args.phases or () if n not in STUDIES]
    if unknown:
        verb = "is not a study" if len(unknown) == 1 else "are not studies"
        raise CliError(f"--phases: {', '.join(map(repr, unknown))} {verb}; the studies are "
                       f"{', '.join(map(repr, STUDIES))}")
    if args.scheduler:
        _check_scheduler(args.scheduler)
    from ..io.cache import default_cache

    try:
        with StopSignals(), _cluster_errors():
            run_all(args.scale, workers=args.workers, scheduler=args.scheduler, multiverse=not args.no_multiverse,
                    phases=args.phases)
    except SweepError as e:
        raise CliError(e.summary()) from None
    except KeyboardInterrupt as e:
        return report_stop(prog, e, f"the finished jobs are kept in {default_cache(args.scale)} (the lines above "
                        "say which); the same command goes on from them")
    return 0


# --------------------------------------------------------------------------- verdict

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
    out = _results_folder(args)
    if args.scheduler:
        _check_scheduler(args.scheduler)
    files = VERDICT_FILES_V2 if args.rules == "v2" else VERDICT_FILES
    with _locked_out(out, files, args.force):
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
        with StopSignals(), _cluster_errors():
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
    with StopSignals(), _cluster_errors():
        test = confirmatory.run(args.scale, workers=args.workers if args.compute else 0,
                                scheduler=args.scheduler if args.compute else None, progress=progress)
    stages.begin("judging the co-primary comparisons and the dashboard's worlds")
    table = T.coprimary(test, max_steps)
    board = T.dashboard(log, max_steps, args.metric, decisions=DECISIONS)
    say(f"version-2 rules; confirmatory: {len(test):,} test rounds on the held-out family at {args.scale} scale, "
        f"{test['seed'].nunique()} seeds x {test['map'].nunique()} maps; exploratory: {len(log):,} test rounds, "
        "decisions: " + ", ".join(decisions))
    with pd.option_context("display.max_colwidth", 40, "display.max_columns", 20):
        for learn in (True, False):
            shown = coprimary_table(table, learn=learn).drop(columns=["test rounds"])
            say(f"\nco-primary comparisons, test rounds with learning {'on' if learn else 'off'} "
                "(effect: positive = as the paper claims; 95% interval over seeds x maps):")
            print(framed(shown[["verdict", *shown.columns.drop("verdict")]] if "verdict" in shown else shown))
        say(f"\nexploratory dashboard, on {args.metric} (distinct worlds per outcome; not a frequency: worlds share "
            "tables, maps and zero-table units):")
        print(framed(T.outcome_counts(board)))
    if out is not None:
        write_csvs(out, dict(zip(VERDICT_FILES_V2, (table, board))))
    return 0
