"""Command line: ``python -m boxpush train | evaluate | render`` (``--help`` on each).

``train`` writes into its output folder:

* ``tables.npz``: the learned tables (`boxpush.files.save_tables`);
* ``log.csv``: one row per round and seed, a plain CSV (``pandas.read_csv`` reads it), and
  ``log.csv.json``, its metadata (`boxpush.files.save_log`; `boxpush.load_log` reads both);
* ``run.json``: config, seeds, package and library versions, the command line(s), status;
* ``checkpoint.npz`` while the run is unfinished (removed when it ends).

Checkpoints. A run is a sequence of chunks of `Config.sync_rounds` rounds; a Trainer can
only stop and go on at chunk boundaries. ``--checkpoint-every K`` therefore sets
``sync_rounds = K`` and a checkpoint is written after every chunk (and one at round 0).
Without the flag K is the config's ``sync_rounds`` (100 by default). K is part of the
config: chunk boundaries rebuild the physics Space, so runs with different K may differ in
the last bits, and a resume must use the K the run started with (it is checked).
Ctrl-C (SIGINT) or SIGTERM stops at once, keeps the last checkpoint (the last completed
chunk) and exits with status 130 (SIGINT) or 143 (SIGTERM); a run killed with SIGKILL
loses at most the chunk in progress. ``train ... --resume`` goes on from the checkpoint and
ends with the same tables and log, bit for bit, as a run never stopped. Flags left out on
``--resume`` are taken from the checkpoint; flags given must agree with it.

Errors in what was asked (a bad flag, a missing, empty or damaged file, an invalid map, an
output folder that already holds a run) print one line on stderr and exit with status 2;
nothing that existed is overwritten unless ``--force``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import shlex
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from tqdm import tqdm

from .config import (
    INT_RANGES,
    MAX_SEED,
    MAX_SEEDS,
    MAX_TEST_ROUNDS,
    Config,
    ConfigError,
    Map,
    load_map,
)
from .evaluation import evaluate
from .files import (
    CHECKPOINT_NAME,
    FORMAT_VERSION,
    FileFormatError,
    _version,
    atomic_write,
    load_checkpoint,
    load_config,
    load_tables,
    save_checkpoint,
    save_log,
    save_tables,
    trainer_arguments,
    trainer_from_checkpoint,
    write_json,
)
from .kernels import SimulationError
from .registry import learner_names
from .runfolder import FolderError, Staging, locked, output_dir, output_file
from .safeio import InputError, check_memory, clip, load_json_file, loads, short
from .training import Trainer

RUN_FILE = "run.json"
TABLES_FILE = "tables.npz"
LOG_FILE = "log.csv"
EVALUATION_FILE = "evaluation.csv"
RESULT_FILES = (RUN_FILE, CHECKPOINT_NAME, TABLES_FILE, LOG_FILE, EVALUATION_FILE,
                LOG_FILE + ".json", EVALUATION_FILE + ".json")  # the logs' metadata sidecars
"""Files whose presence marks a folder as holding a run's results."""
MAX_WORKERS = 256
"""Largest --workers (local processes)."""


TRAIN_HELP = """\
Train one team of robots per seed, all seeds in one batch. Writes DIR/tables.npz,
DIR/log.csv (one row per round and seed; its metadata in DIR/log.csv.json) and
DIR/run.json; DIR/checkpoint.npz exists
while the run is unfinished.

A run goes in chunks of K rounds (--checkpoint-every K sets Config.sync_rounds = K); a
checkpoint is written after every chunk. Ctrl-C or SIGTERM keeps the last checkpoint and
exits (status 130 or 143); 'train --out DIR --resume' goes on from it and ends with the
same tables and log, bit for bit, as a run never stopped. On --resume, flags left out are
taken from the checkpoint and flags given must agree with it."""


class CliError(Exception):
    """A problem to report in one line, with the exit status to use (2: bad input)."""

    def __init__(self, message: str, status: int = 2):
        super().__init__(message)
        self.status = status


class _Parser(argparse.ArgumentParser):
    """argparse, but an error is one line on stderr (and status 2), not usage + message."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {_one_line(message)} (see --help)\n")


def _one_line(e) -> str:
    return " ".join(str(e).split())


def _ascii_int(text: str, default: int) -> int:
    """`text` as a plain decimal integer (ASCII digits only: int() would also take '1_000' or
    Arabic-Indic digits), or `default`."""
    text = text.strip()
    if not (0 < len(text) <= 30 and text.isascii() and text.lstrip("+-").isdigit()):
        return default
    return int(text)


def _count_upto(top: int):
    """argparse type: an integer in [1, top]."""

    def parse(text: str) -> int:
        v = _ascii_int(text, 0)
        if not 1 <= v <= top:
            raise argparse.ArgumentTypeError(f"must be an integer in [1, {top:,}], got {short(text)}")
        return v

    return parse


_count = _count_upto(10**9)
"""argparse type: an integer >= 1 (at most 10**9; the fields it sets have their own maxima)."""
_rounds = _count_upto(INT_RANGES["rounds"])
_steps = _count_upto(INT_RANGES["max_steps"])
_test_rounds = _count_upto(MAX_TEST_ROUNDS)
_workers = _count_upto(MAX_WORKERS)


def _seed(text: str) -> int:
    """argparse type: an integer in [0, 2**63)."""
    v = _ascii_int(text, -1)
    if not 0 <= v < MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, 2**63), got {short(text)}")
    return v


def _test_count(text: str) -> int:
    """argparse type: test rounds, an integer in [0, MAX_TEST_ROUNDS]."""
    return 0 if text.strip() == "0" else _test_rounds(text)


MAP_HELP = "a map shipped with boxpush, by name (fig5, fig6), or the path of a JSON map file"
SEEDS_METAVAR = "S"


def _add_seed(parser: argparse.ArgumentParser, help: str) -> None:
    """The one seed grammar of every command: ``--seed S [S ...]``, and ``--seed`` may repeat
    (``--seed 0 1 2`` == ``--seed 0 --seed 1 --seed 2``); commands that use one seed check it."""
    parser.add_argument("--seed", type=_seed, nargs="+", action="extend", metavar=SEEDS_METAVAR,
                        help=help + "; several: --seed 0 1 2 (or --seed 0 --seed 1 ...)")


def _one_seed(args, command: str) -> int:
    """The single seed of `evaluate` / `render` (default 0), in the shared --seed grammar."""
    seeds = args.seed or [0]
    if len(seeds) != 1:
        raise CliError(f"--seed: {command} takes one seed, got {len(seeds)} ({' '.join(map(str, seeds))})")
    return seeds[0]


def _bar(total: int, unit: str, desc: str, initial: int = 0) -> tqdm:
    """A progress bar on stderr (only when it is a terminal) counting `unit`s, as the messages do."""
    return tqdm(total=total, initial=initial, unit=unit, desc=desc, file=sys.stderr,
                disable=not sys.stderr.isatty(), dynamic_ncols=True)


def build_parser(prog: str = "python -m boxpush") -> argparse.ArgumentParser:
    """The argument parser of the three commands."""
    p = _Parser(prog=prog, description="Multi-robot box-pushing (Wang & de Silva, IROS 2006): "
                "train single-agent Q or Team Q robots, evaluate them on a fixed map, render a round.")
    p.add_argument("--version", action="version", version=f"boxpush {_version()}")
    sub = p.add_subparsers(dest="command", metavar="{train,evaluate,render,sweep,study}", required=True)

    t = sub.add_parser("train", help="train one team per seed; resumable", description=TRAIN_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    t.add_argument("--algo", choices=learner_names(), help="the learner: 'single' (Sec. II), 'team' (Sec. III) "
                   "or another registered one; "
                   "required for a new run, overrides the config file's algorithm")
    t.add_argument("--rounds", type=_rounds, metavar="N", help="training rounds (default: the config's, 10000)")
    t.add_argument("--max-steps", type=_steps, metavar="M", help="steps per round at most (default: 5000)")
    _add_seed(t, "seeds, one independent team each (default: one seed, 0)")
    t.add_argument("--out", required=True, metavar="DIR", help="output folder (created if needed)")
    t.add_argument("--checkpoint-every", type=_rounds, metavar="K",
                   help="rounds per chunk and checkpoint: sets Config.sync_rounds = K (default: the config's, 100)")
    t.add_argument("--config", metavar="FILE.json", help="a JSON object of Config fields; flags override it")
    g = t.add_mutually_exclusive_group()
    g.add_argument("--resume", action="store_true", help="go on from the checkpoint in DIR (or start if DIR is new)")
    g.add_argument("--force", action="store_true", help="replace the run already in DIR")
    t.set_defaults(func=cmd_train)

    e = sub.add_parser("evaluate", help="test tables on a fixed map (Figs. 6-7)",
                       description="Run test rounds on a fixed map from the given tables; every round starts "
                       "from them. Writes DIR/evaluation.csv (one row per team and round) and DIR/run.json.")
    e.add_argument("--tables", required=True, metavar="FILE", help="tables.npz from 'train'")
    e.add_argument("--map", required=True, metavar="NAME|FILE", help=MAP_HELP)
    e.add_argument("--rounds", type=_test_rounds, required=True, metavar="N", help="test rounds per team")
    e.add_argument("--out", required=True, metavar="DIR", help="output folder (created if needed)")
    e.add_argument("--max-steps", type=_steps, metavar="M", help="steps per round at most (default: the tables')")
    _add_seed(e, "seed of the test rounds' random streams, one (default 0)")
    e.add_argument("--no-learn", action="store_true", help="freeze the tables during the test rounds")
    e.add_argument("--force", action="store_true", help="replace results already in DIR")
    e.set_defaults(func=cmd_evaluate)

    r = sub.add_parser("render", help="draw one round as an animated GIF",
                       description="Play one round on a fixed map with the given tables and save it as a GIF.")
    r.add_argument("--tables", required=True, metavar="FILE", help="tables.npz from 'train'")
    r.add_argument("--map", required=True, metavar="NAME|FILE", help=MAP_HELP)
    r.add_argument("--out", required=True, metavar="FILE.gif", help="the animation to write")
    r.add_argument("--team", type=_seed, default=0, metavar="K", help="which team of the tables (default 0)")
    _add_seed(r, "seed of the round's random streams, one (default 0)")
    r.add_argument("--every", type=_steps, default=10, metavar="E", help="draw every E-th step (default 10)")
    r.add_argument("--max-steps", type=_steps, metavar="M", help="steps at most (default: the tables')")
    r.add_argument("--no-learn", action="store_true", help="freeze the tables during the round")
    r.add_argument("--force", action="store_true", help="replace FILE.gif if it exists")
    r.set_defaults(func=cmd_render)

    w = sub.add_parser("sweep", help="a grid of algorithms x seeds x config values, on all cores or Dask",
                       description="Run every (algorithm, config values, seed batch) job of a grid on a local "
                       "process pool (default: all cores) or a Dask cluster (--scheduler). Results go into the "
                       "results cache (default data/cache), so a rerun skips finished jobs; a failing job is "
                       "retried once and then reported. Prints one summary row per job.")
    w.add_argument("--algo", nargs="+", choices=learner_names(), default=["single", "team"],
                   help="algorithms (default the paper's two, single and team)")
    _add_seed(w, "seeds, one independent team each (required)")
    w.add_argument("--rounds", type=_rounds, required=True, metavar="N", help="training rounds per job")
    w.add_argument("--max-steps", type=_steps, metavar="M", help="steps per round at most (default 5000)")
    w.add_argument("--set", action="append", default=[], metavar="FIELD=V1,V2",
                   help="a Config field and the values to sweep (JSON values, e.g. tau_min=0.01,0.1); repeatable")
    w.add_argument("--seeds-per-job", type=_count_upto(MAX_SEEDS), default=5, metavar="K",
                   help="seeds batched in one job (default 5)")
    w.add_argument("--test-rounds", type=_test_count, default=0, metavar="T",
                   help="test rounds per seed on the fig6 map after training (default 0)")
    w.add_argument("--test-before", action="store_true", help="also test untrained robots")
    w.add_argument("--workers", type=_workers, metavar="W", help="local processes (default: all cores)")
    w.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask scheduler instead")
    w.add_argument("--cache", metavar="DIR", help="results cache folder (default data/cache)")
    w.add_argument("--out", metavar="DIR", help="also write the combined train.csv and test.csv here")
    w.add_argument("--force", action="store_true", help="replace train.csv and test.csv already in --out DIR")
    w.set_defaults(func=cmd_sweep)

    st = sub.add_parser("study", help="compute every experiment of the companion notebooks",
                        description="Compute the companion's experiments (Figs. 6-7, the sensitivity study, "
                        "the n-robot study) into data/cache at a scale; `make reproduce` runs this first.")
    st.add_argument("--scale", choices=["paper", "quick"], default="paper",
                    help="paper: the paper's scale, 10 seeds x 10,000 rounds (about 2 h 10 min on 2 cores when "
                    "nothing is cached); quick: a smoke test of every experiment (minutes) (default paper)")
    st.add_argument("--workers", type=_workers, metavar="W", help="local processes (default: all cores)")
    st.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this Dask scheduler instead")
    st.add_argument("--no-multiverse", action="store_true",
                    help="skip the pre-registered multiverse of map families x test protocols x decisions that "
                    "notebooks 05-08 read (boxpush.multiverse; the longest part at paper scale)")
    st.set_defaults(func=cmd_study)
    return p


# --------------------------------------------------------------------------- helpers


def _versions() -> dict:
    import numpy
    import pandas
    import pymunk

    return {"boxpush": _version(), "python": platform.python_version(), "numpy": numpy.__version__,
            "pandas": pandas.__version__, "pymunk": pymunk.version}


def _out_folder(out: Path, force: bool, *, resume: bool = False, keep: Sequence[str] = ()) -> list[str]:
    """The result files already in `out`; refuse them unless `force` (or `resume`).

    Files named in `keep` are refused even with `force` (another command's results).
    """
    if out.exists() and not out.is_dir():
        raise CliError(f"{out}: exists and is not a folder")
    found = [n for n in RESULT_FILES if (out / n).exists()]
    kept = [n for n in found if n in keep]
    if kept:
        raise CliError(f"{out}: holds a training run ({', '.join(kept)}); write to another folder")
    if found and not (force or resume):
        hint = "--resume to continue it or --force to replace it" if CHECKPOINT_NAME in found else \
            "--force to replace it"
        raise CliError(f"{out}: already holds a run ({', '.join(found)}); use {hint}")
    return found


def _clear_stale_temporaries(out: Path) -> None:
    """Remove what a killed run's unfinished atomic writes left (hidden ``.name.*.tmp`` files)."""
    for n in RESULT_FILES:
        for p in out.glob(f".{n}.*.tmp"):
            with contextlib.suppress(FileNotFoundError):
                p.unlink()


def _load_map(path: str, config: Config) -> Map:
    try:
        return load_map(path, config)
    except ConfigError as e:
        msg = _one_line(e)
        raise ConfigError(msg if str(path) in msg else f"{path}: {msg}") from None


class _Stopped(KeyboardInterrupt):
    """A stop signal (SIGINT or SIGTERM) turned into an exception, as Ctrl-C is."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class _StopSignals:
    """While installed, SIGINT and SIGTERM raise `_Stopped`, except inside `hold()`: a signal
    that arrives there waits for the end of the block, so a file being saved is finished.

    Python runs signal handlers in the main thread whichever thread the signal reached, so a
    flag is enough (blocking the signal with pthread_sigmask would miss other threads). A
    signal the parent set to be ignored (a background job's SIGINT) stays ignored.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.holding = 0
        self.pending: int | None = None
        self.old: dict = {}

    def __enter__(self) -> _StopSignals:
        for s in self.SIGNALS:
            if signal.getsignal(s) is not signal.SIG_IGN:
                self.old[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        for s, h in self.old.items():
            signal.signal(s, h)

    def _handler(self, signum, frame) -> None:
        if self.holding:
            self.pending = self.pending or signum
        else:
            raise _Stopped(signum)

    @contextlib.contextmanager
    def hold(self):
        self.holding += 1
        try:
            yield
        finally:
            self.holding -= 1
        if not self.holding and self.pending is not None:
            signum, self.pending = self.pending, None
            raise _Stopped(signum)


# --------------------------------------------------------------------------- train


def _requested(args) -> tuple[str | None, Config]:
    """The algo and config the flags ask for (algo None if --algo was not given)."""
    base = load_config(args.config) if args.config else Config()
    changes = {"max_steps": args.max_steps, "rounds": args.rounds, "sync_rounds": args.checkpoint_every,
               "algorithm": args.algo}
    return args.algo, base.replace(**{k: v for k, v in changes.items() if v is not None})


def _mismatches(args, t: dict) -> list[str]:
    """How the flags differ from the arguments of the checkpointed run."""
    diffs = []
    given = [("--algo", args.algo, t["algo"]), ("--rounds", args.rounds, t["rounds"]),
             ("--max-steps", args.max_steps, t["config"].max_steps),
             ("--checkpoint-every", args.checkpoint_every, t["config"].sync_rounds),
             ("--seed", tuple(args.seed) if args.seed else None, tuple(t["seeds"]))]
    for flag, asked, had in given:
        if asked is not None and asked != had:
            shown = " ".join(f"{flag} {s}" for s in had) if flag == "--seed" else f"{flag} {had}"
            diffs.append(f"{flag} differs (the run has {shown})")
    if args.config:
        _, want = _requested(args)
        want = want.replace(algorithm=t["algo"], rounds=args.rounds or t["config"].rounds,
                            max_steps=args.max_steps or t["config"].max_steps,
                            sync_rounds=args.checkpoint_every or t["config"].sync_rounds)
        a, b = want.to_dict(), t["config"].to_dict()
        fields = [k for k in a if a[k] != b[k]]
        if fields:
            diffs.append(f"--config {args.config} differs in {', '.join(fields)}")
    return diffs


def _run_record(trainer: Trainer, status: str, history: list) -> dict:
    return {"format": "boxpush-run", "format_version": FORMAT_VERSION, "command": "train", "status": status,
            "boxpush_version": _version(), "command_line": history[-1]["command_line"],
            "algo": trainer.config.algorithm, "seeds": list(trainer.seeds), "rounds": trainer.rounds,
            "rounds_done": trainer.rounds_done, "share_tables": trainer_arguments(trainer)["share_tables"],
            "config": trainer.config.to_dict(),
            "outputs": {"tables": TABLES_FILE, "log": LOG_FILE, "checkpoint": CHECKPOINT_NAME},
            "versions": _versions(), "history": history}


def _check_table_memory(algo: str, config: Config, k: int) -> None:
    """Refuse a run whose Q tables alone would not fit in this machine's memory (one line, not the OOM killer)."""
    from .state import N_STATES
    from .world import N_ACTIONS

    # single: one table per robot (n, S, 6); team: one shared table over joint actions (1, S, 6^n)
    n = config.n_robots
    per_team = (n * N_STATES * N_ACTIONS if algo == "single" else N_STATES * N_ACTIONS**n) * 8
    try:
        check_memory(k * per_team, f"the Q tables of {k} team(s) of {n} {algo!r} robots")
    except InputError as e:
        raise CliError(f"{e}; use fewer seeds or robots") from None


def _history(folder: Path) -> list:
    """The command-line history of the run record in `folder` ([] if there is none); a damaged
    record is refused, so that --resume never silently drops it."""
    path = folder / RUN_FILE
    if not os.path.lexists(path):
        return []
    try:
        run = load_json_file(path, "run record", 1 << 24)
    except InputError as e:
        raise CliError(f"{e}; cannot resume (move it away to resume without its history)") from None
    history = run.get("history") if isinstance(run, dict) else None
    if not (isinstance(run, dict) and run.get("format") == "boxpush-run" and isinstance(history, list)
            and all(isinstance(h, dict) for h in history)):
        raise CliError(f"{path}: not a valid boxpush run record (no format 'boxpush-run' with a history); "
                       "cannot resume (move it away to resume without its history)")
    return history


def cmd_train(args, argv: Sequence[str], prog: str) -> int:
    """``train``: see the module docstring."""
    out = output_dir(args.out)
    command_line = shlex.join(["python", "-m", "boxpush", *argv])
    algo, config = _requested(args)  # a bad config or flag is refused before the folder is touched
    with locked(out):
        return _train_locked(args, out, algo, config, command_line, prog)


def _train_locked(args, out: Path, algo, config: Config, command_line: str, prog: str) -> int:
    staging = Staging(out)
    found = _out_folder(out, args.force, resume=args.resume)
    work = out  # where this run writes: DIR itself, or DIR/.boxpush-new for --force
    if args.resume and (staging.dir / CHECKPOINT_NAME).exists():
        work = staging.dir  # a --force run that was stopped: go on with it
        found = [n for n in RESULT_FILES if (work / n).exists()]
    resuming = args.resume and CHECKPOINT_NAME in found
    if args.resume and not resuming and found:
        if TABLES_FILE in found and LOG_FILE in found:
            print(f"{prog}: {out} holds a finished run; nothing to resume", file=sys.stderr)
            return 0
        raise CliError(f"{out}: holds {', '.join(found)} but no {CHECKPOINT_NAME} to resume from; "
                       "use --force to start over")
    if resuming:
        state = load_checkpoint(work)
        diffs = _mismatches(args, state["trainer"])
        if diffs:
            raise CliError(f"{work / CHECKPOINT_NAME}: cannot resume: {'; '.join(diffs)}; repeat the run's "
                           "arguments, or drop --resume and use --force to start over")
        history = _history(work) + [{"command_line": command_line, "from_round": state["rounds_done"]}]
        trainer = trainer_from_checkpoint(work, state)
    else:
        if algo is None:
            raise CliError(f"--algo is required for a new run (one of {', '.join(learner_names())})")
        _check_table_memory(algo, config, len(args.seed or [0]))
        trainer = Trainer(algo, args.seed or [0], config.rounds, config)
        history = [{"command_line": command_line, "from_round": 0}]
        if found:  # --force (refused above otherwise): build beside the old results
            work = staging.fresh()

    k = len(trainer.seeds)
    # counts rounds (per team, the mean over the k teams trained at once), as "round 200 of 2000" does
    bar = _bar(trainer.rounds, "round", f"train {trainer.config.algorithm} ({k} team{'s' * (k > 1)})",
               initial=trainer.rounds_done)
    ended = {"rounds": trainer.rounds_done * k}

    def on_round(n_ended: int) -> None:
        ended["rounds"] += n_ended
        bar.update(ended["rounds"] // k - bar.n)

    saved = {"rounds": trainer.rounds_done, "finished": False}
    start, start_round = time.monotonic(), trainer.rounds_done

    def on_chunk(tr: Trainer) -> None:
        with stops.hold():
            save_checkpoint(work, tr)
            saved["rounds"] = tr.rounds_done
        if not bar.disable:
            log = tr.log
            recent = log[log["round"] >= tr.rounds_done - tr.config.sync_rounds]
            steps = log.loc[log["round"] >= start_round, "steps"].sum()
            bar.set_postfix({"success (last chunk)": f"{recent.success.mean():.2f}",
                             "steps/s": f"{steps / max(time.monotonic() - start, 1e-9):.0f}"})

    try:
        with _StopSignals() as stops:
            with stops.hold():  # a stop lands after these, so the checkpoint exists
                if not resuming:
                    save_checkpoint(work, trainer)
                _clear_stale_temporaries(work)
                write_json(work / RUN_FILE, _run_record(trainer, "running", history))
            try:
                res = trainer.run(on_round=on_round, on_chunk=on_chunk)
            except SimulationError as e:
                with stops.hold():
                    write_json(work / RUN_FILE, _run_record(trainer, f"failed: {_one_line(e)}", history))
                raise CliError(f"{_one_line(e)}; checkpoint at round {saved['rounds']} kept in {work}") from None
            with stops.hold():
                save_tables(work / TABLES_FILE, res.tables)
                save_log(work / LOG_FILE, res.log, config=trainer.config, seeds=trainer.seeds)
                write_json(work / RUN_FILE, _run_record(trainer, "finished", history))
                if work != out:  # the new run is complete: now it replaces the old one
                    staging.swap_in([TABLES_FILE, LOG_FILE, LOG_FILE + ".json", RUN_FILE], stale=RESULT_FILES)
                else:
                    (out / CHECKPOINT_NAME).unlink()
                saved["finished"] = True
    except KeyboardInterrupt as e:
        if not saved["finished"]:  # (a stop that came while the results were saved is too late)
            bar.close()
            signum = getattr(e, "signum", signal.SIGINT)
            print(f"{prog}: stopped by {signal.Signals(signum).name}: checkpoint at round {saved['rounds']} of "
                  f"{trainer.rounds} in {work}; continue with --resume", file=sys.stderr)
            return 128 + signum
    finally:
        bar.close()
    rate = res.log.success.mean()
    print(f"trained {trainer.config.algorithm} for {trainer.rounds} rounds x {k} seed(s): success rate "
          f"{rate:.3f}; wrote {out / TABLES_FILE}, {out / LOG_FILE}, {out / RUN_FILE}")
    return 0


# --------------------------------------------------------------------------- evaluate, render


def cmd_evaluate(args, argv: Sequence[str], prog: str) -> int:
    """``evaluate``: test rounds on a fixed map; writes evaluation.csv and run.json."""
    out = output_dir(args.out)
    tables = load_tables(args.tables)
    config = tables.config.replace(max_steps=args.max_steps) if args.max_steps else tables.config
    scene = _load_map(args.map, config)
    with locked(out):
        _out_folder(out, args.force, keep=(CHECKPOINT_NAME, TABLES_FILE, LOG_FILE))
        seed = _one_seed(args, "evaluate")
        teams = len(tables.q)
        with _bar(teams * args.rounds, "round", f"evaluate ({teams} team(s) x {args.rounds} rounds)") as bar:
            ev = evaluate(tables, scene, rounds=args.rounds, config=config, learn=not args.no_learn, seed=seed,
                          on_round=bar.update)
        staging = Staging(out)
        work = staging.fresh()  # both files complete beside the old ones, then swapped in
        info = {"tables": str(args.tables), "map": scene.to_dict(), "learn": not args.no_learn, "seed": seed}
        try:
            save_log(work / EVALUATION_FILE, ev, config=config, seeds=tables.seeds, info=info)
            write_json(work / RUN_FILE, {
                "format": "boxpush-run", "format_version": FORMAT_VERSION, "command": "evaluate",
                "status": "finished", "boxpush_version": _version(),
                "command_line": shlex.join(["python", "-m", "boxpush", *argv]), "algo": tables.algo,
                "seeds": list(tables.seeds), "rounds": args.rounds, "config": config.to_dict(),
                **info, "outputs": {"evaluation": EVALUATION_FILE}, "versions": _versions()})
        except BaseException:
            staging.discard()  # e.g. a full disk: the old results stay as they were
            raise
        staging.swap_in([EVALUATION_FILE, EVALUATION_FILE + ".json", RUN_FILE], stale=())
    print(f"evaluated {len(tables.q)} team(s) x {args.rounds} rounds on map {scene.name!r}: success rate "
          f"{ev.success.mean():.3f}, mean steps {ev.steps.mean():.1f}; wrote {out / EVALUATION_FILE}")
    return 0


def cmd_render(args, argv: Sequence[str], prog: str) -> int:
    """``render``: one round as an animation, via `boxpush.rendering.render_round`."""
    out = output_file(args.out, args.force)
    tables = load_tables(args.tables)
    if args.team >= len(tables.q):
        raise CliError(f"--team {args.team}: {args.tables} holds {len(tables.q)} team(s)")
    scene = _load_map(args.map, tables.config)
    try:
        from .rendering import render_round
    except ImportError as e:
        raise CliError(f"render is unavailable: {_one_line(e)}", status=1) from None
    seed = _one_seed(args, "render")
    limit = args.max_steps or tables.config.max_steps
    with _bar(limit, "step", f"render team {args.team}") as bar:
        info = render_round(tables, scene, config=None, path=out, seed=seed, every=args.every,
                            max_steps=args.max_steps, learn=not args.no_learn, team=args.team,
                            on_step=lambda step: bar.update(step - bar.n))  # writes atomically
    print(f"wrote {out}: {info['frames']} frames of a {info['steps']}-step round "
          f"({'goal reached' if info['success'] else 'goal not reached'})")
    return 0


_SET_CLASHES = {"algorithm": "--algo", "rounds": "--rounds", "map": "(sweeps train on random scenes)"}
"""Config fields a --set may not sweep, and the flag that sets them instead."""


def _grid(items: Sequence[str], base: Config, args=None) -> dict[str, list]:
    """--set FIELD=V1,V2 values as a grid, each value checked by building a Config with it."""
    grid: dict[str, list] = {}
    for item in items:
        field, sep, values = item.partition("=")
        if not sep or not field or not values:
            raise CliError(f"--set {short(item)}: expected FIELD=V1,V2,...")
        if field in _SET_CLASHES:
            raise CliError(f"--set {field}: clashes with {_SET_CLASHES[field]}; use that instead")
        if field == "max_steps" and args is not None and args.max_steps is not None:
            raise CliError("--set max_steps: clashes with --max-steps; give one of them")
        if field in grid:
            raise CliError(f"--set {field}: given twice; list all its values in one --set")
        parsed = []
        for text in values.split(","):
            try:
                v = loads(text, f"--set {field}")
            except InputError:
                v = text
            parsed.append(tuple(v) if isinstance(v, list) else v)
        if len(set(map(repr, parsed))) != len(parsed):
            raise CliError(f"--set {field}: a value is repeated ({short(values)})")
        for v in parsed:
            try:
                base.replace(**{field: v})
            except TypeError:
                raise CliError(f"--set {field}: Config has no field {short(field)}") from None
        grid[field] = parsed
    return grid


def _check_scheduler(address: str) -> None:
    """Refuse a Dask scheduler address that is malformed or does not answer within 5 s."""
    import socket
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port
    except ValueError:
        host = port = None
    if parts.scheme != "tcp" if host else True:
        raise CliError(f"--scheduler {short(address)}: expected tcp://HOST:PORT")
    if port is None:
        raise CliError(f"--scheduler {short(address)}: expected tcp://HOST:PORT (no port)")
    try:
        import distributed  # noqa: F401 - optional dependency: boxpush[cluster]
    except ImportError:
        raise CliError("--scheduler needs the optional dependency distributed (pip install boxpush[cluster])") \
            from None
    try:
        socket.create_connection((host, port), timeout=5).close()
    except OSError as e:
        raise CliError(f"--scheduler {address}: no Dask scheduler answers there within 5 s "
                       f"({e.strerror or type(e).__name__})") from None


def _sweep_targets(args) -> tuple[Path | None, Path]:
    """--out and --cache checked before any work: folders (or creatable), --out not overwritten
    without --force."""
    out = None
    if args.out is not None:
        out = output_dir(args.out)
        held = [n for n in ("train.csv", "test.csv") if (out / n).exists()]
        if held and not args.force:
            raise CliError(f"{out}: already holds {', '.join(held)}; use --force to replace them")
    from .cache import DEFAULT_CACHE

    cache = output_dir(args.cache, "--cache") if args.cache is not None else DEFAULT_CACHE
    if cache.exists() and not os.access(cache, os.W_OK | os.X_OK):
        raise CliError(f"{cache}: the results cache is not writable")
    return out, cache


def cmd_sweep(args, argv: Sequence[str], prog: str) -> int:
    from .sweep import SweepError, make_jobs, run_sweep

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
    bar = tqdm(total=len(jobs), unit="job", disable=not sys.stderr.isatty(), desc="sweep")
    lines = []

    def done(job, how):
        bar.update(1)
        lines.append(f"{how}: {job.algo} seeds {list(job.seeds)} {dict(job.overrides)}")

    try:
        res = run_sweep(jobs, base=base, cache=cache, workers=args.workers, scheduler=args.scheduler,
                        on_done=done)
    except SweepError as e:
        job, err = next(iter(e.failures.items()))
        raise CliError(f"{len(e.failures)} job(s) failed twice, e.g. {job.algo} seeds {list(job.seeds)} "
                       f"{dict(job.overrides)}: {type(err).__name__}: {clip(err)}; "
                       "the other jobs are in the cache") from None
    finally:
        bar.close()
    for line in lines:
        print(line, file=sys.stderr)
    keys = ["algo", *grid]
    summary = res["train"].groupby(keys, sort=False).agg(rounds=("round", "size"), success=("success", "mean"),
                                                          steps=("steps", "mean"))
    if "test" in res:
        t = res["test"].groupby([*keys, "after"], sort=False)["steps"].mean().unstack("after")
        summary = summary.join(t.rename(columns={False: "test_steps_before", True: "test_steps_after"}))
    print(summary.to_string())
    if out is not None:
        with locked(out):
            for name, df in res.items():
                with atomic_write(out / f"{name}.csv", "w") as f:
                    df.to_csv(f, index=False)
    return 0


def cmd_study(args, argv: Sequence[str], prog: str) -> int:
    from .companion import run_all
    from .sweep import SweepError

    if args.scheduler:
        _check_scheduler(args.scheduler)
    try:
        run_all(args.scale, workers=args.workers, scheduler=args.scheduler, multiverse=not args.no_multiverse)
    except SweepError as e:
        job, err = next(iter(e.failures.items()))
        raise CliError(f"{len(e.failures)} job(s) failed twice, e.g. {job.algo} seeds {list(job.seeds)}: "
                       f"{type(err).__name__}: {clip(err)}") from None
    return 0


# --------------------------------------------------------------------------- main


def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 bad input, 130/143 stopped).

    Every expected failure is one line on stderr, never a traceback.
    """
    where = "python -m boxpush"
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # (the early handler of __init__ ends here)
        argv = list(sys.argv[1:] if argv is None else argv)
        if prog is None:
            name = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else ""
            prog = "python -m boxpush" if name in ("__main__.py", "-c", "-m", "") else name
        where = prog
        args = build_parser(prog).parse_args(argv)
        where = f"{prog} {args.command}"
        return args.func(args, argv, where)
    except KeyboardInterrupt:
        print(f"{where}: interrupted; nothing was written", file=sys.stderr)
        return 130
    except CliError as e:
        print(f"{where}: error: {clip(e, 2000)}", file=sys.stderr)
        return e.status
    except (ConfigError, FileFormatError, FolderError, OSError, ValueError) as e:
        print(f"{where}: error: {clip(e, 2000)}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"{where}: error: out of memory", file=sys.stderr)
        return 1
