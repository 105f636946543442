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
rebuilds the dense arrays bit for bit, and checks every shape, index and value first.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..config import DATA_DIR, Config, ConfigError
from ..learners.registry import get_learner, is_learner
from ..training import Tables
from .archives import FileFormatError, read_npz, write_npz

FORMAT = "boxpush-sparse-tables"
FORMAT_VERSION = 1
PRETRAINED_DIR = DATA_DIR / "pretrained"
"""Where the shipped tables live: ``data/pretrained/<training label>.npz`` (`file_name`)."""

SPARSE_MIN = 1 << 16
"""Float arrays with at least this many entries are stored sparse; smaller ones whole."""


def save_sparse(path: str | Path, tables: Tables) -> Path:
    """Write `tables` in the sparse format (module docstring); returns the path."""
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
            "seeds": [int(s) for s in tables.seeds], "config": tables.config.to_dict(), "sparse": sparse}
    write_npz(path, arrays, meta)
    return Path(path)


def load_sparse(path: str | Path) -> Tables:
    """Read tables written by `save_sparse`, every shape, position and value checked against
    the learner's arrays for its config; a bad file raises `FileFormatError` naming it."""
    path = Path(path)
    meta, stored = read_npz(path, FORMAT, "boxpush sparse tables")

    def bad(why: str) -> FileFormatError:
        return FileFormatError(f"{path}: not a valid boxpush sparse tables file: {why}")

    if meta.get("format_version") != FORMAT_VERSION:
        raise bad(f"format version {meta.get('format_version')!r}, this boxpush reads {FORMAT_VERSION}")
    algo, seeds = meta.get("algo"), meta.get("seeds")
    if not isinstance(algo, str) or not is_learner(algo):
        raise bad(f"algorithm {algo!r} is not a registered learner")
    if not isinstance(seeds, list) or not seeds or not all(type(s) is int and s >= 0 for s in seeds):
        raise bad("seeds must be a non-empty list of non-negative integers")
    try:
        config = Config.from_dict(meta.get("config"))
    except ConfigError as e:
        raise bad(f"its config: {e}") from None
    specs = get_learner(algo).array_specs(config, len(seeds))
    arrays = {}
    for item in meta.get("sparse", []):
        name = item.get("name") if isinstance(item, dict) else None
        if name not in specs or list(specs[name][0]) != item.get("shape"):
            raise bad(f"sparse array {name!r} is not an array of {algo!r} with that shape")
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
    if set(arrays) != set(specs):
        raise bad(f"arrays {sorted(arrays)}, expected {sorted(specs)} for {algo!r}")
    for name, (shape, dtype) in specs.items():
        if arrays[name].shape != tuple(shape) or arrays[name].dtype != np.dtype(dtype):
            got = f"{arrays[name].dtype}{list(arrays[name].shape)}"
            raise bad(f"array {name!r} is {got}, expected {dtype}{list(shape)}")
    return Tables(algo, arrays, config, tuple(seeds))


def file_name(label: str) -> str:
    """The file of a training's shipped tables: its label with "-" for spaces ("R1-remedy.npz")."""
    return label.replace(" ", "-") + ".npz"
