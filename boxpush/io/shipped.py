"""The trained tables behind the verdict, shipped with the companion (``data/pretrained``).

The paper-scale `Tables` (10 seeds x 10,000 rounds) of the trainings of the confirmatory study,
one file each (`file_name`), read without computing, so testing a trained team on a new map
costs seconds instead of a training: `boxpush.pretrained` (`boxpush.study.pretrained`, a floor
above, knows which trainings there are).

Format ``boxpush-sparse-tables``: an .npz (`archives` writer: fixed timestamps, atomic) with
the same metadata as `files.save_tables` (algorithm, seeds, config) plus, per array, either
the array itself or, for the large Q tables, only its entries that are not +0.0 (bit
pattern): their flat positions, delta-coded as uint32 (small steps compress well), and their
values. Most entries are never touched (a Team Q table has 8192 x 216 entries per seed; a
team tries a small share of them), so a ~140 MB Team Q training fits in a few MB. Reading
rebuilds the dense arrays bit for bit, and checks every shape, index and value first, as
`files.load_tables` does (`files.tables_meta`, `files.checked_tables`).

Each file carries its identity (format version 2): the training it holds (``decision``, its
label), its learner (``algo``), the SHA-256 of its full config (``config_sha256``,
`config_digest`) and of the training log it came from (``log_sha256``, `logs.log_digest`).
`load_sparse` checks the file against itself (its recorded config digest is its config's) and
against what the reader expects of it (a decision, learner, seeds, config, log), so a file
under another training's name is refused naming the mismatch.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..config import DATA_DIR, Config
from ..learners.registry import get_learner
from ..safeio import short
from ..training import Tables
from .archives import FileFormatError, read_npz, write_npz
from .files import checked_tables, tables_meta

FORMAT = "boxpush-sparse-tables"
FORMAT_VERSION = 2
"""2: the identity fields (module docstring) are recorded and checked; 1 had none."""
PRETRAINED_DIR = DATA_DIR / "pretrained"
"""Where the shipped tables live: ``data/pretrained/<training label>.npz`` (`file_name`)."""

SPARSE_MIN = 1 << 16
"""Float arrays with at least this many entries are stored sparse; smaller ones whole."""


def config_digest(config: Config) -> str:
    """SHA-256 of a config's full `Config.to_dict` (keys sorted): what shipped tables record of
    the config they were trained with."""
    return hashlib.sha256(json.dumps(config.to_dict(), sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _is_digest(v) -> bool:
    return isinstance(v, str) and re.fullmatch(r"[0-9a-f]{64}", v) is not None


def save_sparse(path: str | Path, tables: Tables, *, decision: str, log_sha256: str) -> Path:
    """Write `tables` in the sparse format (module docstring) as the tables of the training
    labelled `decision`, trained from the log of digest `log_sha256` (`logs.log_digest`);
    returns the path."""
    if not isinstance(decision, str) or not decision:
        raise ValueError(f"the decision of shipped tables is a training's label, not {short(decision)}")
    if not _is_digest(log_sha256):
        raise ValueError(f"the log digest of shipped tables is a SHA-256 in hex, not {short(log_sha256)}")
    arrays, sparse = {}, []
    for name, a in tables.arrays.items():
        a = np.ascontiguousarray(a)
        if a.dtype == np.float64 and a.size >= SPARSE_MIN:
            flat = a.reshape(-1)
            where = np.flatnonzero(flat.view(np.uint64))  # -0.0 is kept: its bits are not zero
            if a.size >= 1 << 32:
                raise ValueError(f"array {name!r} has {a.size} entries: positions beyond uint32")
            arrays[f"{name}.steps"] = np.diff(where, prepend=0).astype(np.uint32)
            arrays[f"{name}.values"] = flat[where]
            sparse.append({"name": name, "shape": list(a.shape)})
        else:
            arrays[name] = a
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION, "algo": tables.algo,
            "seeds": [int(s) for s in tables.seeds], "config": tables.config.to_dict(), "sparse": sparse,
            "decision": decision, "config_sha256": config_digest(tables.config), "log_sha256": log_sha256}
    write_npz(path, arrays, meta)
    return Path(path)


def load_sparse(path: str | Path, *, decision: str | None = None, algo: str | None = None,
                seeds: Sequence[int] | None = None, config: Config | None = None,
                log_sha256: str | None = None) -> Tables:
    """Read tables written by `save_sparse`: every shape, position and value checked as
    `files.load_tables` checks them, the file's identity against itself and against each of
    `decision`, `algo`, `seeds`, `config` and `log_sha256` that is given (what the reader
    expects; None: not checked). A bad or mismatched file raises `FileFormatError` naming
    it and the problem in one line."""
    path = Path(path)
    meta, stored = read_npz(path, FORMAT, "boxpush sparse tables", newest=FORMAT_VERSION)

    def bad(why: str) -> FileFormatError:
        return FileFormatError(f"{path}: not a valid boxpush sparse tables file: {why}")

    if meta["format_version"] != FORMAT_VERSION:
        raise bad(f"format version {meta['format_version']} (it records no identity), this boxpush reads "
                  f"{FORMAT_VERSION}")
    file_algo, file_config, file_seeds = tables_meta(meta, bad)
    _check_identity(path, meta, file_algo, file_config, file_seeds, bad,
                    {"decision": decision, "algo": algo, "seeds": seeds, "config": config, "log_sha256": log_sha256})
    specs = get_learner(file_algo).array_specs(file_config, len(file_seeds))
    items = meta.get("sparse")
    if not isinstance(items, list) or not all(isinstance(i, dict) and isinstance(i.get("name"), str) for i in items):
        raise bad(f"its list of sparse arrays is {short(items)}, not a list of {{name, shape}}")
    arrays = {}
    for item in items:
        name = item["name"]
        if name not in specs or list(specs[name][0]) != item.get("shape"):
            raise bad(f"sparse array {short(name)} is not an array of {file_algo!r} with that shape")
        if name in stored or name in arrays:
            raise bad(f"array {name!r} is stored twice (sparse, and sparse or whole)")
        steps, values = stored.pop(f"{name}.steps", None), stored.pop(f"{name}.values", None)
        if steps is None or values is None or steps.dtype != np.uint32 or values.dtype != np.float64 \
                or steps.shape != values.shape or steps.ndim != 1:
            raise bad(f"array {name!r}: positions and values missing or not uint32 and float64 of one length")
        where = np.cumsum(steps, dtype=np.int64)
        size = int(np.prod(specs[name][0]))
        if len(where) and (where[-1] >= size or (len(where) > 1 and (steps[1:] == 0).any())):
            raise bad(f"array {name!r}: positions out of range or repeated")
        dense = np.zeros(size, np.float64)
        dense[where] = values
        arrays[name] = dense.reshape(specs[name][0])
    arrays.update(stored)
    return checked_tables(file_algo, file_config, file_seeds, arrays, bad)


def _check_identity(path: Path, meta: dict, algo: str, config: Config, seeds: tuple[int, ...], bad,
                    expect: dict) -> None:
    """Refuse a file whose recorded identity is malformed, disagrees with its own config, or
    is not what `expect` (None values: not checked) says."""
    decision, digest, log = meta.get("decision"), meta.get("config_sha256"), meta.get("log_sha256")
    if not isinstance(decision, str) or not decision:
        raise bad(f"it records no training (decision {short(decision)})")
    if not _is_digest(digest) or not _is_digest(log):
        raise bad("its config and log digests are not SHA-256s in hex")
    if digest != config_digest(config):
        raise bad(f"its config digest {digest[:12]} is not that of its config ({config_digest(config)[:12]})")
    name = f"{algo} {decision!r}"
    if expect["algo"] not in (None, algo) or expect["decision"] not in (None, decision):
        want = f"{expect['algo'] or algo} {expect['decision'] or decision!r}"
        raise FileFormatError(f"{path}: holds the tables of {name}, not of {want} (a file under another name)")
    if expect["seeds"] is not None and tuple(expect["seeds"]) != seeds:
        raise FileFormatError(f"{path}: {name} holds seeds {short(list(seeds))}, "
                              f"expected {short(list(expect['seeds']))}")
    if expect["config"] is not None and config_digest(expect["config"]) != digest:
        mine, theirs = config.to_dict(), expect["config"].to_dict()
        fields = sorted(k for k in mine.keys() | theirs.keys() if mine.get(k) != theirs.get(k))
        raise FileFormatError(f"{path}: {name} was trained with another config than expected "
                              f"(differing in {short(fields)})")
    if expect["log_sha256"] is not None and expect["log_sha256"] != log:
        raise FileFormatError(f"{path}: {name} was trained from another log (digest {log[:12]}) than "
                              f"the one expected ({expect['log_sha256'][:12]})")


def file_name(label: str) -> str:
    """The file of a training's shipped tables: its label with "-" for spaces ("R1-remedy.npz")."""
    return label.replace(" ", "-") + ".npz"
