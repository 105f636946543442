"""Benchmark (not a test): the empty-cache rebuild of the companion, timed phase by phase, in
pieces that each fit a session, every rebuilt result checked against the committed one.

`companion.run_all` runs its `STUDIES` one after the other, each starting when the one before
has ended, so an empty-cache ``make reproduce`` takes the sum of its phases' wall times plus
the notebooks'. A rebuild of 4-5 hours on 2 cores does not fit in one working session (its
processes end with it), so this script times any subset of the phases, in `run_all`'s
order, each from an empty results cache, and appends each phase's measurement to a ledger
as soon as the phase ends; later sessions time the rest. A phase is timed exactly as
`run_all` runs it (the same function, on local processes, all cores by default) with two
conditions a one-command rebuild meets by itself, which this script restores first and does
not time:

* the table store holds the trainings earlier phases kept that the phase tests (the
  multiverse, the confirmatory study and the mechanism study's paper-scale points reuse the
  sweeps' and the multiverse's): they are trained again, into the scratch store, or, with
  `--tables-from`, copied from the store of the earlier segment that timed those phases
  (only entries under the same key, so the same job, config and results version, that hold
  that job's tables);
* the compiled kernels are in numba's cache, as they are after a rebuild's first minutes:
  the selected phases run first at quick scale into a throwaway cache and store, which
  compiles what they use (`--fresh-jit` skips this and starts from an empty numba cache,
  as a fresh clone's sweeps do).

Every file a phase writes is compared with the committed results (`--reference`, default
``data/cache``): byte for byte, else array by array. The ledger line of a phase records its
wall time, the pieces it ran and their summed compute (seconds of one core, the workers' own
clocks), how many rebuilt files are identical, differ, or are not committed (the training
logs dropped to keep ``data/`` within its budget), the commit, the workers and the load.

Usage::

    python benchmarks/rebuild.py --phases mechanism "SQKF verdict" tuning "Lenient Q's diagnosis" contest \\
        --scratch FOLDER [--workers 2] [--fresh-jit] [--tables-from EARLIER/tables]
        [--ledger benchmarks/rebuild_ledger.json]
    python benchmarks/rebuild.py --notebooks [--ledger ...]
    python benchmarks/rebuild.py --report [--ledger ...]

Under ``BOXPUSH_RESULTS_VERSION=2`` it rebuilds results version 2 (every file then "not
committed" until version 2's results are); each ledger line records its results version,
and `--report` shows the version this process runs. `--resume` continues a segment whose
processes ended (a session's end) in the same scratch folder: the results it cached are
reused, so a phase's line then says "resumed" and its wall time is that of its last segment.

`--notebooks` times the rebuild's last part, ``make reproduce`` in this checkout once every
result is in ``data/cache`` (it then computes nothing and executes every notebook), as the
ledger's "notebooks" line. `--report` prints the ledger's latest line per phase beside the
wall time the scale-out model (`boxpush.study.scaleout`) predicts for it on this machine's
cores, and the sums; its compute is the pieces' (on the workers) plus the main process's own
CPU time (its coordination and the analyses it runs itself). The scratch folder must not
exist or be empty; nothing outside it and the ledger is written.
"""

from __future__ import annotations

import datetime
import io
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LEDGER = ROOT / "benchmarks" / "rebuild_ledger.json"


class Tee(io.TextIOBase):
    """The progress lines to stderr and to a log file in the scratch folder."""

    def __init__(self, *streams):
        self.streams = streams

    def write(self, text):
        for s in self.streams:
            s.write(text)
            s.flush()
        return len(text)


def reuse(pieces, earlier: Path, store, base) -> list:
    """Copy into `store` the tables of those `pieces` that an earlier segment's store holds
    under the same key (job, config and results version) and that pass `TableStore.get`'s
    check that they are that job's. Returns the pieces still to train."""
    import shutil

    from boxpush.io.tablestore import TableStore, tables_key

    source, left = TableStore(earlier), []
    for piece in pieces:
        key = tables_key(piece[1], base)
        if source.get(key, piece[1], base) is None:
            left.append(piece)
            continue
        store.folder.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(source.path(key), store.path(key))
    return left


def restore(pieces, scale: str, base, store, workers) -> float:
    """Train `scaleout.restored_trainings`' pieces into `store` (their results into a throwaway
    cache; a study's training through one of its units); seconds taken."""
    import tempfile

    from boxpush.study.multiverse import run_plan
    from boxpush.study.sweep import run_sweep

    t0 = time.time()
    with tempfile.TemporaryDirectory() as throwaway:
        sweep_jobs = [job for phase, job, _ in pieces if phase == "sweeps"]
        if sweep_jobs:
            run_sweep(sweep_jobs, base=base, cache=throwaway, workers=workers, tables=str(store.folder))
        for phase, job, units in pieces:
            if phase != "sweeps":
                run_plan([job], units[:1], base=base, store=store, cache=_cache(throwaway), workers=workers)
    return time.time() - t0


def _cache(folder):
    from boxpush.io.cache import ResultCache

    return ResultCache(folder)


def compare(new: Path, reference: Path) -> str:
    """"identical", "same arrays" (the archive's bytes differ, its arrays' checksums do not),
    "differs" or "not committed"."""
    ref = reference / new.name
    if not ref.exists():
        return "not committed"
    if ref.read_bytes() == new.read_bytes():
        return "identical"
    from boxpush.io.archives import read_npz

    try:
        meta_new = read_npz(new, "boxpush-result", "result", finite=False)[0]
        meta_ref = read_npz(ref, "boxpush-result", "result", finite=False)[0]
    except Exception:  # noqa: BLE001 - an unreadable file is a difference
        return "differs"
    return "same arrays" if meta_new.get("arrays") == meta_ref.get("arrays") else "differs"


def _commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "boxpush"], cwd=ROOT,
                               capture_output=True, text=True).stdout.strip()
    except OSError:
        return "unknown"
    return out.stdout.strip() + ("+changes" if dirty else "")


VERDICTS = ("identical", "same arrays", "differs", "not committed")


def _line(phase: str, scale: str, wall: float, load: float, cpu: float, **measured) -> dict:
    """One ledger line: a phase's wall time and its own process's CPU seconds, then what
    `measured` gives (its pieces, files and their verdicts, workers, restored trainings),
    zero where a part (the notebooks) has none."""
    from boxpush.engine import RESULTS_VERSION

    return {"phase": phase, "scale": scale, "results_version": RESULTS_VERSION, "wall_s": round(wall, 1),
            "pieces_run": 0, "pieces_compute_s": 0,
            "in_process_cpu_s": round(cpu, 1), "files": 0, **dict.fromkeys(VERDICTS, 0), "differing": [],
            "workers": os.cpu_count(), "restored": 0, "restored_by_copy": 0, "fresh_jit": False,
            **measured, "load_at_start": round(load, 2), "commit": _commit(),
            "ended": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")}


def read_ledger(ledger: Path) -> list[dict]:
    """The ledger's lines ([] before the first); a ledger that is not a JSON list of lines,
    each with its phase and scale (a cut or hand-damaged file), is `InputError` naming it."""
    from boxpush.safeio import InputError, load_json_file

    if not os.path.lexists(ledger):
        return []
    lines = load_json_file(ledger, "rebuild ledger")
    if not (isinstance(lines, list) and all(isinstance(x, dict) and isinstance(x.get("phase"), str)
                                            and isinstance(x.get("scale"), str) for x in lines)):
        raise InputError(f"{ledger}: not a rebuild ledger (a JSON list of lines, each with its phase and scale)")
    return lines


def _append(ledger: Path, line: dict) -> None:
    lines = read_ledger(ledger)
    lines.append(line)
    tmp = ledger.with_suffix(".tmp")
    tmp.write_text(json.dumps(lines, indent=1) + "\n")
    os.replace(tmp, ledger)


def ended_phases(selected: list[str], progress: str, lacks) -> set[str]:
    """The phases of `selected` an earlier segment finished (its line in the `progress` log)
    whose study lacks nothing (`lacks(name)`, the study's missing results, is empty): a resumed
    rebuild runs the others, so a phase whose plan grew since it ended computes what it lacks,
    as a ledger line of its own."""
    return {n for n in selected if f"rebuild: phase {n!r}: " in progress and not lacks(n)}


def run(selected: list[str], scratch: Path, ledger: Path, reference: Path, workers: int | None,
        fresh_jit: bool, scale: str = "paper", tables_from: Path | None = None, resume: bool = False) -> int:
    # the scratch store and (with --fresh-jit) numba's cache, before boxpush is imported
    os.environ["BOXPUSH_TABLES"] = str(scratch / "tables")
    if fresh_jit:
        os.environ["NUMBA_CACHE_DIR"] = str(scratch / "numba")
    from boxpush import Config
    from boxpush.io.cache import ResultCache
    from boxpush.io.tablestore import TableStore
    from boxpush.study import companion, scaleout

    base = Config()
    cache_dir = scratch / "cache"
    cache_dir.mkdir(parents=True, exist_ok=resume)
    log = open(scratch / "progress.log", "a")
    stream = Tee(sys.stderr, log)
    if resume:
        print(f"rebuild: resuming in {scratch}: {sum(1 for _ in cache_dir.iterdir())} result(s) already cached",
              file=stream)
    warm = resume and (scratch / "warm-cache").is_dir()
    if not fresh_jit and not warm:  # compile what the phases use: their quick-scale runs, thrown away
        t0 = time.time()
        os.environ["BOXPUSH_TABLES"] = str(scratch / "warm-tables")
        for name in [n for n in companion.STUDIES if n in selected]:
            companion.STUDIES[name].run("quick", cache=ResultCache(scratch / "warm-cache"), stream=io.StringIO(),
                                       workers=workers, scheduler=None)
        os.environ["BOXPUSH_TABLES"] = str(scratch / "tables")
        print(f"rebuild: compiled the phases' kernels in {(time.time() - t0) / 60:.1f} min (not timed)", file=stream)
    pieces = scaleout.restored_trainings(selected, scale, base=base, cache=ResultCache(reference))
    needed = len(pieces)
    if pieces and tables_from is not None:
        left = reuse(pieces, tables_from, TableStore(scratch / "tables"), base)
        print(f"rebuild: {len(pieces) - len(left)} of {len(pieces)} training(s) to restore copied from "
              f"{tables_from}", file=stream)
        pieces = left
    if pieces:
        print(f"rebuild: restoring {len(pieces)} training(s) earlier phases keep: "
              + ", ".join(f"{p}: {j.algo} {j.label}" for p, j, _ in pieces), file=stream)
        took = restore(pieces, scale, base, TableStore(scratch / "tables"), workers)
        print(f"rebuild: restored in {took / 60:.1f} min (not timed)", file=stream)
    ended = set()
    if resume:
        ended = ended_phases(selected, (scratch / "progress.log").read_text(),
                             lambda n: companion.STUDIES[n].missing(scale, ResultCache(cache_dir)))
    for name in [n for n in companion.STUDIES if n in selected and n not in ended]:
        before = set(cache_dir.iterdir())
        load = os.getloadavg()[0]
        print(f"rebuild: phase {name!r} starts", file=stream)
        t0, c0 = time.time(), os.times()
        progress = companion.STUDIES[name].run(scale, cache=ResultCache(cache_dir), stream=stream, workers=workers,
                                              scheduler=None)
        wall = time.time() - t0
        c1 = os.times()
        timings = progress.timings if progress is not None else []
        written = sorted(set(cache_dir.iterdir()) - before)
        verdicts = [compare(f, reference) for f in written]
        line = _line(name, scale, wall, load, (c1.user - c0.user) + (c1.system - c0.system),
                     pieces_run=len(timings), pieces_compute_s=round(sum(t["end"] - t["start"] for t in timings), 1),
                     files=len(written), **{k: verdicts.count(k) for k in VERDICTS},
                     differing=[f.name for f, v in zip(written, verdicts) if v == "differs"][:20],
                     workers=workers or os.cpu_count(), restored=needed, restored_by_copy=needed - len(pieces),
                     fresh_jit=fresh_jit, resumed=resume)
        _append(ledger, line)
        print(f"rebuild: phase {name!r}: {wall / 60:.1f} min, {line['pieces_run']} pieces, "
              f"{line['identical']} identical, {line['same arrays']} same arrays, {line['differs']} differ, "
              f"{line['not committed']} not committed", file=stream)
    return 0


def notebooks(ledger: Path) -> int:
    """Time ``make reproduce`` with every result cached: the notebooks' part of a rebuild."""
    from boxpush.study import companion

    gaps = companion.missing("paper")
    if gaps:
        print(f"rebuild: {len(gaps)} result(s) are not in data/cache yet (e.g. {gaps[0]}); the notebooks' "
              "part is timed once every phase has run", file=sys.stderr)
        return 2
    load = os.getloadavg()[0]
    t0, c0 = time.time(), os.times()
    done = subprocess.run(["make", "reproduce"], cwd=ROOT)
    wall, c1 = time.time() - t0, os.times()
    cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
    if done.returncode:
        print(f"rebuild: make reproduce failed (exit {done.returncode})", file=sys.stderr)
        return 2
    _append(ledger, _line("notebooks", "paper", wall, load, cpu))
    print(f"rebuild: the notebooks' part took {wall / 60:.1f} min", file=sys.stderr)
    return 0


def report(ledger: Path) -> int:
    from boxpush.engine import RESULTS_VERSION
    from boxpush.study import companion, scaleout

    lines = read_ledger(ledger)
    latest = {line["phase"]: line for line in lines
              if line["scale"] == "paper" and line.get("results_version", 1) == RESULTS_VERSION}
    print(f"results version {RESULTS_VERSION} (BOXPUSH_RESULTS_VERSION)\n")

    model = scaleout.predict(scaleout.rebuild_phases(), workers=[os.cpu_count() or 1]).set_index("phase")
    model.loc["mechanism"] += model.loc["mechanism paper points"]  # why.run runs both
    print("| phase | wall min | predicted | pieces | compute CPU-min | identical | not committed | differ | commit "
          "| ended |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    total = compute = predicted = 0.0
    for name in [*companion.STUDIES, "notebooks"]:
        guess = f"{model.loc[name, 'wall min']:.1f}" if name in model.index else ""
        if name not in latest:
            print(f"| {name} | (not yet timed) | {guess} | | | | | | | |")
            continue
        x = latest[name]
        cpu = (x["pieces_compute_s"] + x["in_process_cpu_s"]) / 60  # the workers' pieces and the main process
        total, compute = total + x["wall_s"] / 60, compute + cpu
        same = f"{x['identical']}" + (f" + {x['same arrays']} same arrays" if x["same arrays"] else "")
        wall = f"{x['wall_s'] / 60:.1f}" + (" (resumed: its last segment)" if x.get("resumed") else "")
        predicted += model.loc[name, "wall min"] if name in model.index else 0.0
        print(f"| {name} | {wall} | {guess} | {x['pieces_run']} | {cpu:.1f} | {same} "
              f"| {x['not committed']} | {x['differs']} | {x['commit']} | {x['ended']} |")
    done = all(n in latest for n in [*companion.STUDIES, "notebooks"])
    print(f"| {'rebuild' if done else 'timed so far'} | {total:.1f} | {predicted:.1f} (the same phases, "
          f"notebooks apart) | | {compute:.1f} | | | | | |")
    return 0


def main(argv=None) -> int:
    """The command line (module docstring); a mistake in it is one line and exit status 2."""
    from boxpush.arguments import OneLineParser, parse_workers
    from boxpush.io.runfolder import FolderError, output_dir
    from boxpush.safeio import InputError

    p = OneLineParser(prog="rebuild", description=__doc__.splitlines()[0])
    p.add_argument("--phases", nargs="+", default=None, help="phase names of companion.STUDIES (default: all)")
    p.add_argument("--scratch", type=Path, help="a new or empty folder for the cache, the store and the log")
    p.add_argument("--workers", type=parse_workers, default=None,
                   help="local processes (default: all cores, as make reproduce)")
    p.add_argument("--fresh-jit", action="store_true", help="compile every kernel again (numba cache in --scratch)")
    p.add_argument("--tables-from", type=Path, default=None,
                   help="an earlier segment's store (its scratch/tables): trainings to restore are copied from it")
    p.add_argument("--reference", type=Path, default=ROOT / "data" / "cache", help="the committed results")
    p.add_argument("--ledger", type=Path, default=LEDGER)
    p.add_argument("--notebooks", action="store_true", help="time make reproduce with every result cached")
    p.add_argument("--report", action="store_true", help="print the ledger and exit")
    p.add_argument("--resume", action="store_true",
                   help="continue in a scratch folder an earlier segment of the same phases left (its results reused)")
    a = p.parse_args(argv)

    def error(text: str) -> int:
        print(f"rebuild: error: {text}", file=sys.stderr)
        return 2

    try:  # the ledger is read before hours of work, not when the first phase appends its line
        read_ledger(a.ledger)
    except InputError as e:
        return error(str(e))
    if a.report:
        return report(a.ledger)
    if a.notebooks:
        return notebooks(a.ledger)
    from boxpush.study.companion import STUDIES

    selected = a.phases or list(STUDIES)
    unknown = [n for n in selected if n not in STUDIES]
    if unknown:
        return error(f"unknown phase(s) {unknown}; the phases are {list(STUDIES)}")
    if a.scratch is None:
        return error("--scratch: name a new or empty folder (or, with --resume, an earlier segment's)")
    if a.resume:
        if not (a.scratch / "progress.log").is_file():
            return error(f"--resume --scratch {a.scratch}: holds no earlier segment (its progress.log)")
    else:
        try:
            output_dir(str(a.scratch), "--scratch")  # a folder, or one that can be made
        except FolderError as e:
            return error(f"--scratch {e}")
        if a.scratch.exists() and any(a.scratch.iterdir()):
            return error(f"--scratch {a.scratch}: is not empty; name a new or empty folder (or --resume)")
    if a.tables_from is not None and not a.tables_from.is_dir():
        return error(f"--tables-from {a.tables_from} is not a folder")
    if not a.reference.is_dir():
        return error(f"--reference {a.reference} is not a folder")
    return run(selected, a.scratch, a.ledger, a.reference, a.workers, a.fresh_jit, tables_from=a.tables_from,
               resume=a.resume)


if __name__ == "__main__":
    sys.exit(main())
