"""``python -m boxpush evaluate | render | sweep | study`` (see `boxpush.cli.app`).

Each command is a short function over the guards the commands that run work share (the output
folder's lock and its refusal to overwrite, the Dask scheduler's check and its error lines:
`boxpush.cli.outputs`) and the stop signals (`boxpush.cli.support`). ``verdict`` is
`boxpush.cli.verdict`'s; it and `write_csvs` are importable from here too.
"""

from __future__ import annotations

import os
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from tqdm import tqdm

from ..config import MAX_SEEDS, Config
from ..evaluation import evaluate
from ..io.archives import write_json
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
from .outputs import check_scheduler, cluster_errors, locked_out, results_folder, write_csvs  # noqa: F401
from .support import (
    EVALUATION_FILE,
    LOG_FILE,
    RUN_FILE,
    TABLES_FILE,
    WIDTH,
    CliError,
    StopSignals,
    config_values,
    load_map_named,
    one_line,
    one_seed,
    out_folder,
    progress_bar,
    report_stop,
    say,
    versions,
)
from .verdict import VERDICT_FILES, VERDICT_FILES_V2, cmd_verdict, verdict_v2  # noqa: F401 - importable from here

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


def _sweep_targets(args) -> tuple[Path | None, Path]:
    """--out and --cache checked before any work: folders (or creatable), the cache writable."""
    out = results_folder(args)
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
        check_scheduler(args.scheduler)
    jobs = make_jobs(args.algo, args.seed, args.rounds, grid, seeds_per_job=args.seeds_per_job,
                     test_rounds=args.test_rounds, test_before=args.test_before)
    for job in jobs:  # a parameter its learner does not read, refused before any job runs
        check_config(job.config(base))
    with locked_out(out, ("train.csv", "test.csv"), args.force):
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
            with StopSignals(), cluster_errors():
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
        check_scheduler(args.scheduler)
    from ..io.cache import default_cache

    try:
        with StopSignals(), cluster_errors():
            run_all(args.scale, workers=args.workers, scheduler=args.scheduler, multiverse=not args.no_multiverse,
                    phases=args.phases)
    except SweepError as e:
        raise CliError(e.summary()) from None
    except KeyboardInterrupt as e:
        return report_stop(prog, e, f"the finished jobs are kept in {default_cache(args.scale)} (the lines above "
                        "say which); the same command goes on from them")
    return 0
