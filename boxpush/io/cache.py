"""A results cache keyed by everything that produced a result.

An entry is one result: the per-round training log of one training (`sweep.train_key`;
every job that shares it reads it), a job's test log (`sweep.Job`), or a multiverse test
unit, stored as one ``.npz`` (format ``boxpush-result``, LZMA, written atomically, every
array checksummed; see `files`). Its key is
the SHA-256 of the job, the full `Config` it ran with, and `results_fingerprint()`: the
`RESULTS_VERSION` of the built-in engine and learners (pinned by the golden battery of
tests/test_golden.py, so a change of numbers cannot pass unnoticed, while a refactor or a
speed-up that leaves every number alone keeps the cache), the fig6 map, and the code of a
learner registered from outside the package. A rerun reuses a valid entry; a stale entry
simply has another key; a corrupt or foreign file under a key is detected on reading,
reported, and recomputed, never used.

An entry whose key and checksums are right is still checked against what its job makes
(issue 26): each of its columns 1-D and all of one length, and, where the reader gives the
job's `Schema` (`sweep.train_schema`, `sweep.job_schema`, `multiverse.unit_schema`,
`why.derived_schema`, `lenient.trace_schema`), the frames, the column names in order, their
dtypes and the number of rows, and then its values by the invariants its `Frame` declares
(`invariants`: steps within the step limit, success consistent with them and the final
distance, seeds and maps those its key names, one row per seed x map x round, ...). An entry
that fails is reported on stderr by name in one line (once per file and version of it) and
treated as absent: the sweep or multiverse recomputes it, and a reader that cannot recompute
(``verdict`` without ``--compute``, ``--cached-only``) refuses with one line.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import inspect
import json
import sys
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from ..config import DATA_DIR, maps_dir
from ..engine import RESULTS_VERSION as ENGINE_RESULTS_VERSION
from ..learners.registry import later_defaults
from ..safeio import clip
from .archives import FileFormatError, read_npz, write_npz
from .invariants import Check
from .invariants import problem as broken_invariant

RESULT_FORMAT = "boxpush-result"
DEFAULT_CACHE = DATA_DIR / "cache" if (DATA_DIR / "cache").is_dir() else Path("data") / "cache"
"""Where the companion's results live: ``data/cache`` in the repository (a source checkout or
an editable install); installed from a wheel, ``data/cache`` under the working directory."""


def default_cache(scale: str = "paper") -> Path:
    """The results cache of a study `scale`: `DEFAULT_CACHE` (``data/cache``, committed) at
    paper scale; ``build/<scale>/cache`` beside it, not committed, at any other scale.

    Why: ``data/`` is kept within 100 MB and holds the paper-scale results, which take hours;
    the quick scale's (a smoke test of every experiment, ~1.5 MB) are recomputed in about
    5 minutes on two cores wherever they are missing, as on a fresh clone's ``make test``.
    """
    return DEFAULT_CACHE if scale == "paper" else DEFAULT_CACHE.parent.parent / "build" / scale / "cache"

RESULTS_VERSION = ENGINE_RESULTS_VERSION
"""The version of the numbers the built-in engine and learners compute: the engine's
(``BOXPUSH_RESULTS_VERSION``: 2 by default, one pymunk Space per world; 1, every world of a batch in one
Space: `boxpush.engine.version`), so results of the two versions never share a key. Bump the
engine's when a change alters any result: every cached result and stored table of the older version is then retired
(`ResultCache.prune`). `tests/test_golden.py` pins the outputs of a battery of short runs of
every built-in learner under every decision the studies vary, and fails on any change with
this instruction. Version 1 is the code of commit cafdeb1; its paper-scale single and Team Q
training logs are bit-identical to those of the a71b900 engine (docs/decisions.md, "Results
versions"), whose entries were re-keyed as version 1."""

_FINGERPRINTS: dict[tuple, str] = {}  # memoised per (version, algorithm, its class): a source parse costs ~ms


def code_only(source: str) -> str:
    """The module's syntax tree without docstrings (comments are not in it): its code, which a
    plugin learner's fingerprint hashes (`results_fingerprint`)."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(body, list) and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    # attribute docstrings (a string statement after a field) are not code either
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list):
            node.body = [b for b in body if not (isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant)
                                                 and isinstance(b.value.value, str))] or [ast.Pass()]
    return ast.dump(tree, include_attributes=False)


def _learner_source(cls: type | None) -> str:
    """"" for no class or a built-in learner (RESULTS_VERSION covers it); for a learner
    registered from outside the package, the code of the module that defines it (docstrings
    aside), so that editing a user's learner retires its results; its qualified name when the
    source is not readable (a class typed into a console)."""
    if cls is None or cls.__module__.split(".")[0] == __name__.split(".")[0]:
        return ""
    try:
        source = inspect.getsource(sys.modules[cls.__module__])
    except (OSError, TypeError, KeyError):
        return f"{cls.__module__}.{cls.__qualname__}"
    try:
        return code_only(source)
    except SyntaxError:
        return source


def results_fingerprint(algorithm: str | None = None) -> str:
    """SHA-256 of `RESULTS_VERSION`, the bytes of the fig6 map and, for a learner registered
    from outside the package, that learner's code: what a result's numbers depend on beyond
    its job and config."""
    from ..learners.registry import get_learner, is_learner

    cls = get_learner(algorithm) if algorithm and is_learner(algorithm) else None
    fig6 = Path(str(maps_dir() / "fig6.json"))
    stamp = (RESULTS_VERSION, algorithm, cls, fig6.stat().st_mtime_ns, fig6.stat().st_size)
    if stamp not in _FINGERPRINTS:
        h = hashlib.sha256(f"boxpush results version {RESULTS_VERSION}".encode())
        h.update(fig6.read_bytes())
        own = _learner_source(cls)
        if own:
            h.update(b"learner:" + own.encode())
        _FINGERPRINTS[stamp] = h.hexdigest()
    return _FINGERPRINTS[stamp]


def entry_key(job: dict, config: dict, fingerprint: str | None = None) -> str:
    """The key of a job run with a config (both JSON-ready dicts) under a results fingerprint
    (by default that of the config's algorithm, `results_fingerprint`)."""
    fingerprint = fingerprint or results_fingerprint(config.get("algorithm") if isinstance(config, dict) else None)
    if isinstance(config, dict):  # a later learner's parameter at its default is the config without it
        later = later_defaults()
        config = {k: v for k, v in config.items() if not (k in later and v == later[k])}
    blob = json.dumps({"job": job, "config": config, "code": fingerprint},
                      sort_keys=True, default=list)
    return hashlib.sha256(blob.encode()).hexdigest()


class Frame(NamedTuple):
    """What one frame of a cache entry holds."""

    columns: Mapping[str, str]
    """Column name -> dtype, in order."""
    rows: int | None
    """The number of rows, or None where the job does not fix it."""
    checks: Sequence[Check] = ()
    """The invariants of its values (`invariants`), checked in order once the rest holds."""


Schema = Mapping[str, Frame | tuple[Mapping[str, str], int | None]]
"""What a job's cache entry holds: frame name -> its `Frame` (or the pair of its columns and
rows, for a kind that declares no invariants)."""

_REPORTED: set[tuple] = set()


def report_unused(path: Path, problem: str) -> None:
    """One line on stderr naming an entry that is not used, once per file and version of it."""
    try:
        st = path.stat()
        stamp = (str(path), st.st_mtime_ns, st.st_size, problem)
    except OSError:
        stamp = (str(path), problem)
    if stamp not in _REPORTED:
        _REPORTED.add(stamp)
        print(f"boxpush: results cache: {path} is not used: {clip(problem, 300)}", file=sys.stderr)


def schema_problem(columns: Mapping[str, list], arrays: Mapping[str, np.ndarray], schema: Schema | None) -> str | None:
    """What is wrong with an entry's frames (`columns`: frame -> its column names) and
    `arrays`, or None: each column 1-D, the columns of a frame of one length; with a
    `schema`, the frames, column names (in order), dtypes and row counts it gives."""
    if schema is not None and set(columns) != set(schema):
        return f"it holds frames {sorted(columns)}, its job makes {sorted(schema)}"
    for name, cols in columns.items():
        got = [arrays[f"{name}.{c}"] for c in cols]
        flat = [c for c, a in zip(cols, got) if a.ndim != 1]
        if flat:
            return f"column {name}.{flat[0]} has shape {got[cols.index(flat[0])].shape}, not one value per row"
        if len({len(a) for a in got}) > 1:
            return f"the columns of {name!r} differ in length ({sorted({len(a) for a in got})})"
        if schema is None:
            continue
        want, rows, *_ = schema[name]
        if list(cols) != list(want):
            return f"frame {name!r} has columns {clip(cols, 200)}, its job makes {clip(list(want), 200)}"
        for c, a in zip(cols, got):
            if a.dtype != np.dtype(want[c]):
                return f"column {name}.{c} is {a.dtype}, its job makes {want[c]}"
        n = len(got[0]) if got else 0
        if rows is not None and n != rows:
            return f"frame {name!r} has {n:,} rows, its job makes {rows:,}"
    return None


def _columns(prefix: str, df: pd.DataFrame) -> dict[str, np.ndarray]:
    return {f"{prefix}.{c}": df[c].to_numpy() for c in df.columns}


def _frame(prefix: str, arrays: dict, order: list[str]) -> pd.DataFrame:
    return pd.DataFrame({c: arrays[f"{prefix}.{c}"] for c in order})


@functools.lru_cache(maxsize=4096)
def _read_entry(path: str, size: int, mtime_ns: int, inode: int) -> tuple[dict, dict[str, np.ndarray]]:
    """`read_npz` of a cached result, once per file version (`size`, `mtime_ns`, `inode`) and
    process: the studies' planners and the answer read the same entries many times (the whole
    committed cache decodes to about 130 MB). Its arrays are read-only."""
    meta, arrays = read_npz(path, RESULT_FORMAT, "cached result", finite=False)
    for a in arrays.values():
        a.setflags(write=False)
    return meta, arrays


class ResultCache:
    """Results of jobs in a folder, one ``<key>.npz`` each."""

    def __init__(self, folder: str | Path = DEFAULT_CACHE):
        self.folder = Path(folder)

    def path(self, key: str) -> Path:
        return self.folder / f"{key[:24]}.npz"

    def get(self, key: str, schema: Schema | None = None) -> dict[str, pd.DataFrame] | None:
        """The stored result of `key`, or None if absent or not valid (corrupt, foreign, other
        key, columns not 1-D or of unequal length, not what `schema`, its job's, says
        (`schema_problem`), or values that break an invariant its schema declares
        (`invariants.problem`): then reported on stderr in one line)."""
        path = self.path(key)
        try:
            st = path.stat()
        except OSError:
            return None
        try:
            meta, arrays = _read_entry(str(path), st.st_size, st.st_mtime_ns, st.st_ino)
        except FileFormatError as e:
            report_unused(path, str(e).removeprefix(f"{path}: "))
            return None
        if meta.get("key") != key:
            report_unused(path, "it is the entry of another key")
            return None
        columns = meta.get("columns")
        ok = isinstance(columns, dict) and all(
            isinstance(cols, list) and all(isinstance(c, str) and f"{name}.{c}" in arrays for c in cols)
            for name, cols in columns.items())
        problem = schema_problem(columns, arrays, schema) if ok else "its metadata names arrays it does not hold"
        if problem:
            report_unused(path, problem)
            return None
        frames = {name: _frame(name, arrays, cols) for name, cols in columns.items()}
        for name, spec in (schema or {}).items():
            problem = broken_invariant(frames[name], Frame(*spec).checks)
            if problem:
                report_unused(path, f"frame {name!r}: {problem}")
                return None
        return frames

    def put(self, key: str, result: dict[str, pd.DataFrame], job: dict, config: dict) -> Path:
        """Store a result (a dict of DataFrames of numbers) under `key`, atomically."""
        self.folder.mkdir(parents=True, exist_ok=True)
        arrays = {}
        for name, df in result.items():
            arrays |= _columns(name, df)
        meta = {"format": RESULT_FORMAT, "format_version": 1, "key": key, "job": job, "config": config,
                "code": results_fingerprint(config.get("algorithm")),
                "columns": {n: list(df.columns) for n, df in result.items()}}
        path = self.path(key)
        write_npz(path, arrays, meta, zipfile.ZIP_LZMA)
        return path

    def is_valid(self, key: str, schema: Schema | None = None) -> bool:
        """Whether a usable entry exists for `key` (of its job's `schema`, when given)."""
        return self.get(key, schema) is not None

    def prune(self) -> list[Path]:
        """Delete the entries of another results version (another fingerprint) or unreadable;
        return them.

        Such entries can never be used again (their key names other results), so this only
        frees space: after `RESULTS_VERSION` is bumped, the old results go."""
        gone = []
        for path in sorted(self.folder.glob("*.npz")):
            try:
                meta, _ = read_npz(path, RESULT_FORMAT, "cached result", finite=False)
                config = meta.get("config")
                algo = config.get("algorithm") if isinstance(config, dict) else None
                keep = meta.get("code") == results_fingerprint(algo if isinstance(algo, str) else None)
            except (FileFormatError, KeyError, TypeError, ValueError):
                keep = False
            if not keep:
                path.unlink()
                gone.append(path)
        return gone

