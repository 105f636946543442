"""What the command line's subcommands share: the result files of a run folder, the one-line
error (`CliError`), argparse types with their ranges, progress bars, output folders, map
loading and the stop signals (SIGINT, SIGTERM)."""

from __future__ import annotations

import argparse
import contextlib
import os
import platform
import re
import signal
import sys
import textwrap
import time
from collections.abc import Sequence
from pathlib import Path

from tqdm import tqdm

from ..arguments import ascii_int, count_upto, one_line
from ..config import FIELD_NAMES, INT_RANGES, MAX_SEED, MAX_TEST_ROUNDS, Config, ConfigError, Map, load_map
from ..io.archives import CHECKPOINT_NAME, package_version
from ..io.stops import defer_stop
from ..learners.registry import learner_parameters
from ..safeio import InputError, loads, short
from ..study import schedule

RUN_FILE = "run.json"
TABLES_FILE = "tables.npz"
LOG_FILE = "log.csv"
EVALUATION_FILE = "evaluation.csv"
RESULT_FILES = (RUN_FILE, CHECKPOINT_NAME, TABLES_FILE, LOG_FILE, EVALUATION_FILE,
                LOG_FILE + ".json", EVALUATION_FILE + ".json")  # the logs' metadata sidecars
"""Files whose presence marks a folder as holding a run's results."""


class CliError(Exception):
    """A problem to report in one line, with the exit status to use (2: bad input)."""

    def __init__(self, message: str, status: int = 2):
        super().__init__(message)
        self.status = status


_count = count_upto(10**9)
"""argparse type: an integer >= 1 (at most 10**9; the fields it sets have their own maxima)."""
parse_rounds = count_upto(INT_RANGES["rounds"])
"""argparse type: training rounds, an integer in [1, `INT_RANGES` rounds]."""
parse_steps = count_upto(INT_RANGES["max_steps"])
"""argparse type: steps per round, an integer in [1, `INT_RANGES` max_steps]."""
parse_test_rounds = count_upto(MAX_TEST_ROUNDS)
"""argparse type: test rounds, an integer in [1, `MAX_TEST_ROUNDS`]."""


def parse_seed(text: str) -> int:
    """argparse type: an integer in [0, 2**63)."""
    v = ascii_int(text, -1)
    if not 0 <= v < MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, 2**63), got {short(text)}")
    return v


def parse_test_count(text: str) -> int:
    """argparse type: test rounds, an integer in [0, MAX_TEST_ROUNDS]."""
    return 0 if text.strip() == "0" else parse_test_rounds(text)


def one_seed(args, command: str) -> int:
    """The single seed of `evaluate` / `render` (default 0), in the shared --seed grammar."""
    seeds = args.seed or [0]
    if len(seeds) != 1:
        raise CliError(f"--seed: {command} takes one seed, got {len(seeds)} ({' '.join(map(str, seeds))})")
    return seeds[0]


WIDTH = schedule.WIDTH
"""Columns the commands' output fits in: longer lines are wrapped (`say`, `framed`, the lines of
progress: `PipedProgress`, `Stages`, `boxpush.study.schedule.Progress`)."""


def say(text: str, file=None) -> None:
    """Print `text` on stdout (or `file`), each paragraph wrapped at `WIDTH` columns."""
    print("\n".join(textwrap.fill(line, WIDTH, subsequent_indent="  ") if line else line
                    for line in text.split("\n")), file=file or sys.stdout)


def framed(df) -> str:
    """A data frame's text without its index, its columns wrapped into blocks of `WIDTH` columns."""
    return df.to_string(index=False, line_width=WIDTH)


PROGRESS_LINE = re.compile(r"^[^:\n]+: [\d,]+ of [\d,]+ \w+s \(\d+%\), ")
"""What a `PipedProgress` line starts with (``DESC: 200 of 2,000 rounds (10%),``): a log
reader (or a test) tells the progress from the one-line error or result that follows it."""


class PipedProgress:
    """Progress when stderr is not a terminal (a log, CI, ``nohup``): a line at each tenth of
    the work, at most one a second and at least one a minute while it goes on, ``DESC: 200 of
    2,000 rounds (10%), 12 s, about 1 min 48 s left``; the same calls as the tqdm bar it stands for."""

    disable = False

    def __init__(self, total: int, unit: str, desc: str, initial: int = 0, file=None):
        self.total, self.unit, self.desc, self.n = max(total, 1), unit, desc, initial
        self.file = file or sys.stderr
        self.start = self.last = time.monotonic()
        self.start_n, self.tenth, self.postfix = initial, 10 * initial // self.total, ""

    def update(self, n: int = 1) -> None:
        self.n += n
        now, tenth = time.monotonic(), 10 * self.n // self.total
        if (tenth > self.tenth and now - self.last >= 1) or now - self.last >= 60 or self.n >= self.total:
            self.tenth, self.last = tenth, now
            self._line(now)

    def _line(self, now: float) -> None:
        from .times import duration

        spent, done = now - self.start, self.n - self.start_n
        left = f", about {duration(round(spent * (self.total - self.n) / done))} left" \
            if 0 < done and self.n < self.total else ""
        print(schedule.fit_width(f"{self.desc}: {self.n:,} of {self.total:,} {self.unit}s "
                                 f"({100 * self.n // self.total}%), {duration(round(spent))}{left}{self.postfix}"),
              file=self.file, flush=True)

    def set_postfix(self, values: dict) -> None:
        self.postfix = "; " + ", ".join(f"{k} {v}" for k, v in values.items())

    def close(self) -> None:
        pass

    def __enter__(self) -> PipedProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def progress_bar(total: int, unit: str, desc: str, initial: int = 0) -> tqdm | PipedProgress:
    """Progress on stderr counting in `unit`, as the messages do: a bar on a terminal, else a
    line at each tenth (`PipedProgress`), so that no long command is silent in a log."""
    if not sys.stderr.isatty():
        return PipedProgress(total, unit, desc, initial)
    return tqdm(total=total, initial=initial, unit=unit, desc=desc, file=sys.stderr, dynamic_ncols=True)


class Stages:
    """A command's stages, announced on stderr as each begins: ``WHERE: [2/3] judging the
    claims (41 s so far)``, a line per stage on a terminal and in a log alike, so that a
    minute of reading and judging is never silent."""

    def __init__(self, where: str, total: int, file=None):
        self.where, self.total, self.done = where, total, 0
        self.file = file or sys.stderr
        self.start = time.monotonic()

    def begin(self, what: str) -> None:
        from .times import duration

        self.done += 1
        spent = round(time.monotonic() - self.start)
        so_far = f" ({duration(spent)} so far)" if spent else ""
        line = f"{self.where}: [{self.done}/{self.total}] {what}{so_far}"
        print(schedule.fit_width(line), file=self.file, flush=True)


# --------------------------------------------------------------------------- helpers


def versions() -> dict:
    """The versions a run records (run.json): boxpush, Python, numpy, pandas, pymunk."""
    import numpy
    import pandas
    import pymunk

    return {"boxpush": package_version(), "python": platform.python_version(), "numpy": numpy.__version__,
            "pandas": pandas.__version__, "pymunk": pymunk.version}


def out_folder(out: Path, force: bool, *, resume: bool = False, keep: Sequence[str] = ()) -> list[str]:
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


def clear_stale_temporaries(out: Path) -> None:
    """Remove what a killed run's unfinished atomic writes left (hidden ``.name.*.tmp`` files)."""
    for n in RESULT_FILES:
        for p in out.glob(f".{n}.*.tmp"):
            with contextlib.suppress(FileNotFoundError):
                p.unlink()


def config_values(item: str, base: Config, clashes: dict, *, several: bool) -> tuple[str, list]:
    """A --set item, FIELD=VALUE (FIELD=V1,V2,... when `several`): the field and its values
    (each JSON, or else a bare string), each checked by building a Config with it; a field in
    `clashes` is refused, naming the flag that sets it."""
    field, sep, text = item.partition("=")
    if not sep or not field or not text:
        raise CliError(f"--set {short(item)}: expected {'FIELD=V1,V2,...' if several else 'FIELD=VALUE'}")
    if field in clashes:
        raise CliError(f"--set {field}: clashes with {clashes[field]}; use that instead")
    values = []
    for part in text.split(",") if several else [text]:
        try:
            v = loads(part, f"--set {field}")
        except InputError:
            v = part
        values.append(tuple(v) if isinstance(v, list) else v)
    owner = learner_parameters().get(field)
    if field not in FIELD_NAMES and owner is None:
        raise CliError(f"--set {field}: Config has no field {short(field)} and no learner a parameter of that name")
    for v in values:
        config = base.replace(**{field: v})
        if owner is not None:
            owner.of(config)  # the value, checked by its learner's parameters (the learner, when it is made)
    return field, values


def load_map_named(path: str, config: Config) -> Map:
    """`load_map`, its error naming the map once."""
    try:
        return load_map(path, config)
    except ConfigError as e:
        msg = one_line(e)
        raise ConfigError(msg if str(path) in msg else f"{path}: {msg}") from None


class _Stopped(KeyboardInterrupt):
    """A stop signal (SIGINT or SIGTERM) turned into an exception, as Ctrl-C is."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def report_stop(prog: str, e: BaseException, kept: str) -> int:
    """Say in one line which signal stopped a command and what it kept; the exit status (130, 143)."""
    signum = getattr(e, "signum", signal.SIGINT)
    print(f"{prog}: stopped by {signal.Signals(signum).name}: {kept}", file=sys.stderr)
    return 128 + signum


class InterruptNow:
    """SIGINT's handler while a command runs outside `StopSignals`: one line, ``WHERE:
    interrupted; nothing was written``, and exit status 130 at once, or at the end of a file
    being written (`boxpush.io.stops.stops_held`).

    Why not raise KeyboardInterrupt there: the signal lands wherever the main thread is, often
    inside a library's import or compile. A finalizer (``__del__``) or a bare ``except`` there
    swallows it and the run goes on; and when it passes through code that a library runs with
    ``eval``/``exec`` (``collections.namedtuple``, numba), CPython 3.11 marks it unhandled and
    kills the process with SIGINT at exit even after it was caught (exit status -2, not 130).
    Nothing of the command is being written outside `stops_held` blocks, so stopping at once
    loses nothing."""

    def __init__(self, where: str):
        self.where = where

    def __call__(self, signum, frame) -> None:
        if defer_stop(signum):
            return
        with contextlib.suppress(Exception):  # (a flush that the signal interrupted cannot flush again)
            sys.stdout.flush()
        os.write(2, f"{self.where}: interrupted; nothing was written\n".encode())
        os._exit(130)


class StopSignals:
    """While installed, SIGINT and SIGTERM raise `_Stopped`, except inside `hold()` or a file
    being written (`boxpush.io.stops.stops_held`): a signal that arrives there waits for the
    end of the block, so a file being saved is finished.

    Python runs signal handlers in the main thread whichever thread the signal reached, so a
    flag is enough (blocking the signal with pthread_sigmask would miss other threads). A
    signal the parent set to be ignored (a background job's SIGINT) stays ignored. A stop that
    a library swallowed (a ``__del__`` or a bare ``except`` it landed in) is raised again at
    the next `hold()`, so the command still stops at its next checkpoint.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.holding = 0
        self.pending: int | None = None
        self.received: int | None = None
        self.old: dict = {}

    def __enter__(self) -> StopSignals:
        for s in self.SIGNALS:
            if signal.getsignal(s) is not signal.SIG_IGN:
                self.old[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        for s, h in self.old.items():
            signal.signal(s, h)

    def _handler(self, signum, frame) -> None:
        self.received = self.received or signum
        if self.holding:
            self.pending = self.pending or signum
        elif not defer_stop(signum):
            raise _Stopped(signum)

    @contextlib.contextmanager
    def hold(self):
        if self.received and not self.holding:  # a stop raised before and swallowed on the way
            raise _Stopped(self.received)
        self.holding += 1
        try:
            yield
        finally:
            self.holding -= 1
        if not self.holding and self.pending is not None:
            signum, self.pending = self.pending, None
            raise _Stopped(signum)
