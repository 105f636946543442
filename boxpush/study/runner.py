"""The one runner of a study's pieces: trainings and test rounds handed to workers.

Every study of the companion is a list of pieces (a sweep job, a training, a test unit),
each computed by a worker function and stored by the caller into the results cache (and the
table store) as it finishes. `run_pieces` hands them to a `executors.Pool` (local processes
or a Dask cluster; ``None`` runs them in this process), in the order given, a piece that
waits for another (a test of tables a training under way will store) starting only once that
one has finished. A piece that fails, in the worker or while stored, is tried once more;
one that fails again is reported with its error (`SweepError`) after every other piece has
finished and been stored, and the pieces waiting for it fail with it. `timed` is what a
worker runs: the piece and its timing for `schedule.Progress`.

The sweeps (`sweep.run_sweep`) and the test-unit studies (`multiverse.run_plan`) differ
only in what their pieces are and in how many may be under way: a sweep submits every piece
that can run at once, longest first, so no worker idles while work remains; a plan keeps one
piece per worker slot under way and a free slot takes the first piece that can run, so a
run stopped early leaves whole decisions behind (`window`).
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import time
from collections.abc import Callable, Hashable, Sequence

from ..safeio import clip
from . import schedule
from .executors import Pool

RETRIES = 1
"""How many times a failed piece is tried again before it is reported as failed."""


class SweepError(RuntimeError):
    """Some pieces of a study failed twice; `.failures` maps each such piece to its error."""

    def __init__(self, failures: dict, describe: Callable[[object], str] = str):
        self.failures = failures
        self.describe = describe
        """One line's name of a piece (`sweep.describe_job`, `multiverse.describe_piece`)."""
        lines = [f"{describe(p)}: {type(e).__name__}: {e}" for p, e in failures.items()]
        super().__init__(f"{len(failures)} job(s) failed twice:\n  " + "\n  ".join(lines))

    def summary(self) -> str:
        """The failures in one line: how many, and the first with its error."""
        piece, err = next(iter(self.failures.items()))
        return (f"{len(self.failures)} job(s) failed twice, e.g. {self.describe(piece)}: "
                f"{type(err).__name__}: {clip(err)}")


def timed(fn: Callable, *args):
    """``fn(*args)`` in a worker, with who ran it and when (wall clock), for `schedule.Progress`."""
    start = time.time()
    out = fn(*args)
    return out, {"worker": schedule.worker_id(), "start": start, "end": time.time()}


def describe_piece(piece: tuple) -> str:
    """One line's name of a piece: "train team 3x training (10 seeds x 30000 rounds)" or
    "test single baseline random11 restart learn=True after"."""
    kind, item = piece
    if kind == "train":
        return f"train {item.algo} {item.label} ({len(item.seeds)} seeds x {item.rounds} rounds)"
    return (f"test {item.job.algo} {item.job.label} {item.family} {item.protocol} learn={item.learn} "
            f"{'after' if item.after else 'before'}")


def run_pieces(pieces: Sequence, work: Callable[[object], tuple], store: Callable[[object, object], None], *,
               pool: Pool | None, waits_for: Callable[[object], Hashable | None] = lambda piece: None,
               gives: Callable[[object], Hashable | None] = lambda piece: None,
               report: Callable[[object, str, dict | None], None] = lambda piece, how, timing: None,
               window: int | None = None, describe: Callable[[object], str] = str) -> None:
    """Compute `pieces` (in their order) on `pool`, storing each as it finishes.

    ``work(piece)`` is the worker's (function, arguments); ``store(piece, out)`` keeps what the
    function returned. A piece with ``waits_for(piece)`` (a key) starts once every piece that
    ``gives`` that key has finished (several may: a training split by seed; a key nothing here
    gives is taken as given already).
    `window`: at most that many pieces under way (None: every piece that can run is
    submitted at once). ``report(piece, how, timing)`` is told "ran", "retried" or "failed".
    Raises `SweepError` with the pieces that failed twice, once the others are done."""
    waiting = [(p, 0) for p in pieces]
    coming = collections.Counter(gives(p) for p in pieces if gives(p) is not None)  # key: pieces not yet finished
    failures: dict = {}
    failed_keys: dict = {}
    pending: dict = {}

    def submit(piece, tries: int) -> None:
        fn, args = work(piece)
        if pool is None:  # in this process, one at a time
            fut = cf.Future()
            fut.set_result(timed(fn, *args))
        else:
            fut = pool.submit(timed, fn, *args)
        pending[fut] = (piece, tries)

    def fail(piece, error: BaseException) -> None:
        failures[piece] = error
        report(piece, "failed", None)
        if gives(piece) is not None:
            failed_keys[gives(piece)] = error
            coming.pop(gives(piece), None)

    while waiting or pending:
        for piece, tries in [w for w in waiting if waits_for(w[0]) in failed_keys]:
            waiting.remove((piece, tries))
            fail(piece, failed_keys[waits_for(piece)])
        while waiting and (window is None or len(pending) < window):
            pick = next((w for w in waiting if waits_for(w[0]) not in coming), None)
            if pick is None:  # every piece left waits for one under way
                break
            waiting.remove(pick)
            submit(*pick)
        if not pending:
            continue
        for fut in pool.wait(pending) if pool is not None else cf.wait(pending)[0]:
            piece, tries = pending.pop(fut)
            try:
                out, timing = fut.result()
                store(piece, out)
            except Exception as e:  # noqa: BLE001 - any worker failure is tried again
                if tries < RETRIES:
                    submit(piece, tries + 1)
                else:
                    fail(piece, e)
                continue
            key = gives(piece)
            if key in coming:
                coming[key] -= 1
                if not coming[key]:
                    del coming[key]
            report(piece, "retried" if tries else "ran", timing)
    if failures:
        raise SweepError(failures, describe)
