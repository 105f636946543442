"""The training log's file format: a plain CSV (``pandas.read_csv`` reads it) with its
metadata in a JSON sidecar beside it (``log.csv.json``), both written as one change.

Version 2 is written; version 1 (the metadata as a ``# {json}`` first line) is still read
(`load_log`), and `convert_log` rewrites it as version 2. Every write is atomic and every
file checked (`boxpush.io.archives`).
"""

from __future__ import annotations

import csv
import hashlib
import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..config import Config, ConfigError, check_seeds
from ..safeio import MAX_JSON_BYTES, InputError, clip, load_json_file, loads, read_bytes, short
from .archives import (
    FileFormatError,
    error_text,
    json_text,
    package_version,
    write_together,
)

LOG_FORMAT = "boxpush-log"
LOG_VERSION = 2
"""Version of the log format written here. 2: a plain CSV (header on line 1, readable by
``pandas.read_csv(path)`` with no options) and its metadata in the sidecar ``NAME.json``
beside it (``log.csv`` -> ``log.csv.json``). 1: the metadata as a ``# {json}`` first line of
the CSV itself; still read by `load_log`, and `convert_log` rewrites such a file as version 2."""

LOG_DTYPES = {"seed": "int64", "round": "int64", "steps": "int64", "success": "bool",
              "return": "float64", "final_distance": "float64"}
"""Columns of a training log (`Trainer.log`) and their dtypes."""

MAX_LOG_BYTES = 2**30
"""Largest log CSV read (a paper-scale log of 10 seeds x 100,000 rounds takes ~60 MB)."""


def log_digest(log: pd.DataFrame) -> str:
    """SHA-256 of a training log's columns (`LOG_DTYPES`) as arrays: each one's name, dtype and
    bytes in order, so two logs share a digest only when they are equal bit for bit, however
    they were stored (a log CSV, a cached result). What shipped tables record of the training
    they came from (`shipped.save_sparse`)."""
    if list(log.columns) != list(LOG_DTYPES):
        raise ValueError(f"a training log has the columns {list(LOG_DTYPES)}, not {short(list(log.columns))}")
    h = hashlib.sha256(f"boxpush training log, {len(log)} rows".encode())
    for name, dtype in LOG_DTYPES.items():
        a = np.ascontiguousarray(log[name].to_numpy())
        if a.dtype != np.dtype(dtype):
            raise ValueError(f"a training log's {name} column is {dtype}, not {a.dtype}")
        h.update(f"{name}:{a.dtype.str}".encode())
        h.update(a.data)
    return h.hexdigest()


# --------------------------------------------------------------------------- metadata


def config_from_meta(d, bad) -> Config:
    """The `Config` a file's metadata records; `bad(why)` is the error to raise (naming the file)."""
    if not isinstance(d, dict):
        raise bad("no config in its metadata")
    try:
        return Config.from_dict(d)
    except (ConfigError, TypeError, ValueError, OverflowError) as e:
        raise bad(f"its config is invalid ({clip(error_text(e))})") from None


def seeds_from_meta(s, bad) -> tuple[int, ...]:
    """The seeds a file's metadata records, integers never coerced; `bad(why)` is the error to raise."""
    if not isinstance(s, list):
        raise bad(f"seeds {short(s)} is not a list of integers")
    try:
        return check_seeds(s)
    except ConfigError as e:
        raise bad(str(e)) from None


# --------------------------------------------------------------------------- logs


def _log_dtype_problem(dtype) -> str | None:
    """Why a log column cannot have `dtype`, or None: logs hold booleans, integers and
    float32/float64 (each value written as text that reads back exactly; a narrower float
    would round what it reads, so a sidecar naming one is refused)."""
    if not isinstance(dtype, np.dtype) or dtype.shape != () or dtype.kind not in "biuf":
        return f"dtype {short(str(dtype))} is not a number or boolean"
    if dtype.kind == "f" and dtype.itemsize not in (4, 8):
        return f"dtype {dtype} is not float32 or float64 (it would round the values)"
    return None


def _format_column(values: np.ndarray) -> list[str]:
    kind = values.dtype.kind
    if kind == "b":
        return ["True" if v else "False" for v in values.tolist()]
    if kind in "iu":
        return [str(v) for v in values.tolist()]
    if kind == "f":
        return [repr(float(v)) for v in values.tolist()]
    raise ValueError(f"log column of dtype {values.dtype}: only numbers and booleans are stored")


def log_body(log: pd.DataFrame) -> str:
    """The CSV text of a log's rows (header first), each float as its shortest exact repr."""
    cols = [_format_column(log[c].to_numpy()) for c in log.columns]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(log.columns)
    w.writerows(zip(*cols))
    return buf.getvalue()


def log_metadata_path(path: str | Path) -> Path:
    """The sidecar that holds a log's metadata: ``NAME.json`` beside ``NAME`` (``log.csv.json``)."""
    path = Path(path)
    return path.with_name(path.name + ".json")


def save_log(path: str | Path, log: pd.DataFrame, *, config: Config | None = None,
             seeds: Sequence[int] | None = None, info: Mapping | None = None) -> None:
    """Write a per-round log as a plain CSV and its metadata as JSON beside it, each atomically.

    The CSV has its header on the first line and one row per round: ``pandas.read_csv(path)``
    reads it with no options. The metadata (format, version, config, seeds, `info`, column
    dtypes, row count and the CSV's SHA-256) go to `log_metadata_path` (``NAME.json``);
    `load_log` needs both and gives back the same columns, dtypes and values, bit for bit.

    Parameters
    ----------
    path : str or Path
        Target file, by convention ending in ``.csv``.
    log : pandas.DataFrame
        Numeric and boolean columns, e.g. ``TrainResult.log`` or what `evaluate` returns.
    config : Config, optional
        The config the rounds ran with; stored in the metadata.
    seeds : sequence of int, optional
        The seeds of the run; stored in the metadata.
    info : mapping, optional
        Further JSON-ready facts to keep in the metadata (e.g. the tables file evaluated).
    """
    if not all(isinstance(c, str) for c in log.columns) or log.columns.has_duplicates:
        raise ValueError("log columns must be distinct strings")
    for c in log.columns:
        why = _log_dtype_problem(log[c].dtype)
        if why:
            raise ValueError(f"log column {c!r}: {why}")
    if info is not None and not isinstance(info, Mapping):
        raise ValueError(f"info = {short(info)} is invalid: must be a mapping of JSON-ready facts")
    body = log_body(log)
    meta = {"format": LOG_FORMAT, "format_version": LOG_VERSION, "boxpush_version": package_version(),
            "csv": Path(path).name, "config": None if config is None else config.to_dict(),
            "seeds": None if seeds is None else list(check_seeds(seeds)),  # ints, never coerced
            "info": dict(info or {}),
            "columns": [[c, log[c].dtype.str] for c in log.columns], "rows": len(log),
            "sha256": hashlib.sha256(body.encode()).hexdigest()}
    try:
        text = json_text(meta)
    except (TypeError, ValueError) as e:
        raise ValueError(f"the log's metadata is not JSON-ready ({clip(e)}); info must hold JSON values") from None
    # the sidecar first: until the CSV is renamed too, a format-1 log (its metadata inside) still reads as before
    write_together([(log_metadata_path(path), text), (path, body)])


def convert_log(path: str | Path) -> Path:
    """Rewrite a log of an older format version (1: a ``# {json}`` first line) as the current
    one (plain CSV + ``NAME.json``), keeping every value and the metadata; returns `path`.

    The old file is replaced only once the new CSV and its sidecar are both written
    (`archives.write_together`); metadata that `save_log` would not write (a config that is
    not valid, seeds that are not integers, an info that is not an object) is refused."""
    path = Path(path)
    meta, _ = _read_log_text(path)
    log = load_log(path)
    bad = lambda why: FileFormatError(f"{path}: cannot convert: {why}")
    config = config_from_meta(meta["config"], bad) if meta.get("config") is not None else None
    save_log(path, log, config=config, seeds=meta.get("seeds"), info=meta.get("info"))
    return path


def _read_log_text(path: Path) -> tuple[dict, str]:
    if not os.path.lexists(path):
        raise FileFormatError(f"{path}: no such file")
    try:
        text = read_bytes(path, MAX_LOG_BYTES).decode("utf-8")
    except InputError as e:
        raise FileFormatError(f"{e} (expected a boxpush log)") from None
    except UnicodeDecodeError as e:
        raise FileFormatError(f"{path}: not a readable boxpush log ({error_text(e)})") from None
    bad = lambda why: FileFormatError(f"{path}: not a valid boxpush log file: {why}")
    if text.startswith("# "):  # format version 1: the metadata is the first line
        head, _, body = text.partition("\n")
        try:
            meta = loads(head[2:], "the metadata line")
        except InputError as e:
            raise bad(str(e)) from None
        if isinstance(meta, dict) and meta.get("format_version") != 1:
            raise bad("a '# {...}' first line is format version 1 only")
    else:
        side = log_metadata_path(path)
        body = text
        if not os.path.lexists(side):
            raise bad(f"its metadata file {side.name} is missing (boxpush writes it beside every log; "
                      "the CSV alone reads with pandas.read_csv)")
        try:
            meta = load_json_file(side, "log metadata", MAX_JSON_BYTES)
        except InputError as e:
            raise bad(f"its metadata file {side.name} is not readable JSON ({e})") from None
    if not isinstance(meta, dict) or meta.get("format") != LOG_FORMAT:
        raise bad(f"format is {short(meta.get('format') if isinstance(meta, dict) else None)}, expected {LOG_FORMAT!r}")
    version = meta.get("format_version")
    if not isinstance(version, int) or not 1 <= version <= LOG_VERSION:
        raise bad(f"format version {short(version)} is not one this boxpush reads (1 to {LOG_VERSION})")
    if meta.get("seeds") is not None:
        seeds_from_meta(meta["seeds"], bad)  # integers, never coerced ([1.5, "7"] is not [1, 7])
    if meta.get("info") is not None and not isinstance(meta["info"], dict):
        raise bad(f"its info {short(meta['info'])} is not a JSON object")
    if hashlib.sha256(body.encode()).hexdigest() != meta.get("sha256"):
        raise bad("the rows do not match their checksum (the file is cut short, damaged or edited)")
    return meta, body


def read_log_metadata(path: str | Path) -> dict:
    """The metadata of a log written by `save_log` (config, seeds, version, columns...)."""
    return _read_log_text(Path(path))[0]


def load_log(path: str | Path) -> pd.DataFrame:
    """Read a log written by `save_log`: the same columns, dtypes and values, bit for bit.

    Raises
    ------
    FileFormatError
        If the file is missing, cut short, damaged or edited (checksum), or not a log.
    """
    path = Path(path)
    meta, body = _read_log_text(path)
    bad = lambda why: FileFormatError(f"{path}: not a valid boxpush log file: {why}")
    try:
        columns = {str(name): np.dtype(dtype) for name, dtype in meta.get("columns")}
    except (TypeError, ValueError) as e:
        raise bad(f"its metadata columns are malformed ({error_text(e)})") from None
    for name, dtype in columns.items():
        why = _log_dtype_problem(dtype)
        if why:
            raise bad(f"column {short(name)}: {why}")
    rows = list(csv.reader(io.StringIO(body)))
    if not rows or rows[0] != list(columns):
        raise bad(f"its header row {rows[0] if rows else []} does not match the metadata columns")
    data = rows[1:]
    if len(data) != meta.get("rows") or any(len(r) != len(columns) for r in data):
        raise bad(f"expected {meta.get('rows')} rows of {len(columns)} fields")
    out = {}
    try:
        for j, (name, dtype) in enumerate(columns.items()):
            cells = [r[j] for r in data]
            if dtype.kind == "b":
                if not set(cells) <= {"True", "False"}:
                    raise ValueError(f"column {name!r} is not True/False")
                out[name] = np.array([c == "True" for c in cells], dtype)
            elif dtype.kind in "iu":
                out[name] = np.array([int(c) for c in cells], dtype)
            elif dtype.kind == "f":
                out[name] = np.array([float(c) for c in cells], dtype)
            else:
                raise ValueError(f"column {name!r} has unsupported dtype {dtype}")
    except (TypeError, ValueError, OverflowError) as e:
        raise bad(error_text(e)) from None
    return pd.DataFrame(out, columns=list(columns))
