"""File formats: learned tables, per-round logs and training checkpoints. No pickle anywhere.

Three formats, each named and versioned inside the file so that a foreign, stale, cut or
damaged file is refused by name (`FileFormatError`) instead of being half-read:

* **Tables** (``.npz``, format ``boxpush-tables``): the named arrays of a `Tables` (as
  the learner's `array_specs` names them: ``q`` and ``tau`` for single, ``q`` and
  ``visits`` for team...) and a ``metadata`` entry, a JSON string holding the format name
  and version, the package version, algo, seeds, the `Config` (``Config.to_dict``), and
  the shape, dtype and SHA-256 of every array. `load_tables` checks all of it, and that
  the arrays are those the algo's learner and the config imply, before it returns anything.
* **Logs** (``.csv``, format ``boxpush-log``; `boxpush.io.logs`): one row per round. The first line is a
  comment, ``# `` followed by one line of JSON with the format, the package version, the
  config, the seeds, the column dtypes, the row count and the SHA-256 of the lines that
  follow. Floats are written as ``repr`` (the shortest text that reads back to the same
  double), so a log round-trips bit for bit. ``pandas.read_csv(path, comment="#")`` reads
  it too.
* **Checkpoints** (``checkpoint.npz`` in a run folder, format ``boxpush-checkpoint``):
  a `Trainer` between two chunks, as `Trainer.state` gives it (the learner's named arrays,
  the log so far as column arrays) plus, in the JSON metadata, every generator's
  ``bit_generator.state`` (dicts of Python ints) and the Trainer's own arguments (algo,
  seeds, rounds, config, share_tables), so a resumed run can be rebuilt and a mismatched
  one refused.

Every write is atomic and every archive checked (`boxpush.io.archives`).

Examples
--------
>>> import boxpush, boxpush.io.files as bf
>>> res = boxpush.train("single", seeds=[0], rounds=2, config=boxpush.Config(max_steps=20))
>>> bf.save_tables("tables.npz", res.tables)                        # doctest: +SKIP
>>> bf.load_tables("tables.npz").q.shape                            # doctest: +SKIP
(1, 3, 8192, 6)
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from ..config import FLOAT_RANGES, INT_RANGES, Config, ConfigError
from ..learners.registry import field_names, get_learner, is_learner, learner_names
from ..safeio import InputError, clip, load_json_file, short
from ..training import Tables, Trainer, stream_count
from .archives import (
    CHECKPOINT_NAME,
    FORMAT_VERSION,
    FileFormatError,
    error_text,
    name_list,
    package_version,
    read_npz,
    write_npz,
)
from .logs import LOG_DTYPES, config_from_meta, seeds_from_meta

TABLES_FORMAT = "boxpush-tables"
CHECKPOINT_FORMAT = "boxpush-checkpoint"
# --------------------------------------------------------------------------- tables


def _tables_problem(algo: str, arrays: Mapping[str, np.ndarray], config: Config, k_seeds: int,
                    share_tables: bool | None = None) -> str | None:
    """What is wrong with these named arrays as the tables of `algo` under `config`, or None.

    The learner's `array_specs` say which arrays, of which shapes and dtypes; `share_tables`
    None accepts either table layout (one copy per team or one per robot).
    """
    if not is_learner(algo):
        return f"algo {algo!r} is not one of {learner_names()}"
    cls = get_learner(algo)
    q = arrays.get("q")
    if q is None or q.ndim < 1:
        return "there is no q array with a team axis"
    k = q.shape[0]
    if k < 1 or k_seeds not in (0, k):
        return f"q holds {k} teams but there are {k_seeds} seeds"
    layouts = (True, False) if share_tables is None else (share_tables,)
    specs = [cls.array_specs(config, k, share_tables=sh) for sh in layouts]
    names = set(specs[0])
    if set(arrays) != names:
        return f"'{algo}' tables need arrays {name_list(names)}, got {name_list(arrays)}"
    for name in specs[0]:
        a = arrays[name]
        allowed = {(tuple(sp[name][0]), np.dtype(sp[name][1])) for sp in specs}
        if (a.shape, a.dtype) not in allowed:
            want = " or ".join(f"{dt} of shape {list(sh)}" for sh, dt in sorted(allowed, key=str))
            return (f"{name} has dtype {a.dtype} and shape {list(a.shape)}, expected {want} for {algo!r} "
                    f"with {config.n_robots} robots")
    for sp in specs:  # all arrays of one layout
        if all(arrays[n].shape == tuple(sp[n][0]) for n in sp):
            return None
    return f"the arrays of {algo!r} mix the shared and the per-robot table layouts"


def _values_problem(arrays: Mapping[str, np.ndarray]) -> str | None:
    """What is wrong with the values of an exploration state (finite floats are checked on reading)."""
    tau, visits = arrays.get("tau"), arrays.get("visits")
    lo, hi = FLOAT_RANGES["tau"][0], FLOAT_RANGES["tau"][1]
    if tau is not None and tau.size and not ((tau >= FLOAT_RANGES["tau_min"][0]) & (tau <= hi)).all():
        return f"tau holds {short(float(tau.min()))}..{short(float(tau.max()))}, outside [{lo:g}, {hi:g}]"
    if visits is not None and visits.size and visits.min() < 0:
        return f"visits holds a negative count ({int(visits.min())})"
    return None


def save_tables(path: str | Path, tables: Tables) -> None:
    """Write `tables` to an .npz file (format ``boxpush-tables``), atomically.

    Parameters
    ----------
    path : str or Path
        Target file; by convention it ends in ``.npz``.
    tables : Tables
        What `train` returned in ``.tables`` (or `Tables.zeros`).

    Raises
    ------
    ValueError
        If the arrays do not fit the algo and config (nothing is written then).
    """
    arrays = {n: np.asarray(a) for n, a in tables.arrays.items()}
    problem = _tables_problem(tables.algo, arrays, tables.config, len(tables.seeds))
    if problem:
        raise ValueError(f"cannot save tables to {path}: {problem}")
    meta = {"format": TABLES_FORMAT, "format_version": FORMAT_VERSION, "boxpush_version": package_version(),
            "algo": tables.algo, "seeds": [int(s) for s in tables.seeds], "config": tables.config.to_dict()}
    write_npz(path, arrays, meta)


def load_tables(path: str | Path, *, algo: str | None = None) -> Tables:
    """Read tables written by `save_tables`, checking everything before returning.

    Parameters
    ----------
    path : str or Path
        An .npz file from `save_tables`.
    algo : {"single", "team"}, optional
        If given, tables of the other algo are refused.

    Returns
    -------
    Tables

    Raises
    ------
    FileFormatError
        If the file is missing, cut short, damaged, not a tables file, of a newer format,
        or its arrays do not have the shapes and dtypes its algo and config imply. The
        message names the file.
    """
    path = Path(path)
    meta, arrays = read_npz(path, TABLES_FORMAT, "boxpush tables")
    bad = lambda why: FileFormatError(f"{path}: not a valid boxpush tables file: {why}")
    file_algo, config, seeds = tables_meta(meta, bad)
    if algo is not None and file_algo != algo:
        raise FileFormatError(f"{path}: holds {file_algo!r} tables, expected {algo!r}")
    return checked_tables(file_algo, config, seeds, arrays, bad)


def tables_meta(meta: Mapping, bad) -> tuple[str, Config, tuple[int, ...]]:
    """The algo, `Config` and seeds a tables file's metadata records, each checked: a registered
    learner, a valid config of that learner, distinct seeds. `bad(why)` is the error to raise
    (naming the file); `load_tables` and the shipped tables (`shipped.load_sparse`) read by it."""
    algo = meta.get("algo")
    if not isinstance(algo, str) or not is_learner(algo):
        raise bad(f"algo {short(algo)} is not one of {learner_names()}")
    config = config_from_meta(meta.get("config"), bad)
    if config.algorithm != algo:
        raise bad(f"its config is for {config.algorithm!r} but its algo is {algo!r}")
    return algo, config, seeds_from_meta(meta.get("seeds"), bad)


def checked_tables(algo: str, config: Config, seeds: tuple[int, ...], arrays: Mapping[str, np.ndarray],
                   bad) -> Tables:
    """The `Tables` of these arrays once they are those `algo` and `config` imply (names,
    shapes, dtypes, one table layout) and their values are an exploration state's (τ in its
    range, visits non-negative; `read_npz` has checked floats are finite); else `bad(why)`."""
    problem = _tables_problem(algo, arrays, config, len(seeds)) or _values_problem(arrays)
    if problem:
        raise bad(problem)
    return Tables(algo, dict(arrays), config, seeds)


def load_config(path: str | Path) -> Config:
    """Read a `Config` from a JSON file of `Config.to_dict` fields (any subset; the rest default).

    Raises
    ------
    ConfigError
        If the file is missing, not JSON, or holds an unknown field or invalid value; the
        message names the file.
    """
    path = Path(path)
    if not os.path.lexists(path):
        raise ConfigError(f"{path}: no such config file")
    try:
        data = load_json_file(path, "JSON config", 1 << 20)
    except InputError as e:
        raise ConfigError(str(e)) from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a config file must hold a JSON object of Config fields")
    unknown = sorted(map(str, set(data) - field_names()))
    if unknown:
        raise ConfigError(f"{path}: unknown Config fields (nor any learner's parameters): {short(unknown)}")
    try:
        return Config.from_dict(data)
    except (ConfigError, TypeError, ValueError, OverflowError) as e:
        raise ConfigError(f"{path}: {clip(e)}") from None


# --------------------------------------------------------------------------- checkpoints


def trainer_arguments(trainer: Trainer) -> dict:
    """The arguments that rebuild `trainer`: algo, seeds, rounds, config, share_tables."""
    return {"algo": trainer.config.algorithm, "seeds": list(trainer.seeds), "rounds": trainer.rounds,
            "config": trainer.config, "share_tables": bool(trainer.share_tables)}


def save_checkpoint(directory: str | Path, trainer: Trainer) -> Path:
    """Write ``checkpoint.npz`` in `directory`: `trainer.state()` and its arguments, atomically.

    Call it between chunks (e.g. from ``Trainer.run(on_chunk=...)``): a Trainer's state is
    only consistent there.

    Returns
    -------
    Path
        The checkpoint file.
    """
    path = Path(directory) / CHECKPOINT_NAME
    state = trainer.state()
    args = trainer_arguments(trainer)
    arrays = dict(state["learner"])
    log = state["log"]
    for col, dtype in LOG_DTYPES.items():
        arrays[f"log_{col}"] = log[col].to_numpy().astype(dtype, copy=False)
    meta = {"format": CHECKPOINT_FORMAT, "format_version": FORMAT_VERSION, "boxpush_version": package_version(),
            "trainer": args | {"config": args["config"].to_dict()},
            "rounds_done": int(state["rounds_done"]),
            "scene_rngs": state["scene_rngs"], "robot_rngs": state["robot_rngs"]}
    write_npz(path, arrays, meta)
    return path


def load_checkpoint(directory: str | Path) -> dict:
    """Read the checkpoint of a run folder, checked against its own recorded arguments.

    Returns
    -------
    dict
        What `Trainer.restore` takes (``rounds_done``, ``learner``, ``scene_rngs``,
        ``robot_rngs``, ``log``) plus ``trainer``: the arguments of the `Trainer` that wrote
        it (``algo``, ``seeds`` (tuple), ``rounds``, ``config`` (a `Config`),
        ``share_tables``).

    Raises
    ------
    FileFormatError
        If there is no checkpoint, or it is cut short, damaged, foreign or inconsistent.
    """
    path = Path(directory) / CHECKPOINT_NAME
    meta, arrays = read_npz(path, CHECKPOINT_FORMAT, "boxpush checkpoint")
    bad = lambda why: FileFormatError(f"{path}: not a valid boxpush checkpoint: {why}")
    t = meta.get("trainer")
    if not isinstance(t, dict) or set(t) != {"algo", "seeds", "rounds", "config", "share_tables"}:
        raise bad("the Trainer's arguments are missing from its metadata")
    config = config_from_meta(t["config"], bad)
    seeds = seeds_from_meta(t["seeds"], bad)
    algo, rounds, share = t["algo"], t["rounds"], t["share_tables"]
    if not is_learner(algo) or config.algorithm != algo:
        raise bad(f"algo {algo!r} does not match its config ({config.algorithm!r})")
    if not isinstance(rounds, int) or not 1 <= rounds <= INT_RANGES["rounds"] or not isinstance(share, bool):
        raise bad("rounds, share_tables or seeds are malformed")
    done = meta.get("rounds_done")
    if not isinstance(done, int) or not 0 <= done <= rounds:
        raise bad(f"rounds_done {done!r} is not in [0, {rounds}]")
    learner_keys = set(get_learner(algo).array_specs(config, len(seeds), share_tables=share))
    log_keys = {f"log_{c}" for c in LOG_DTYPES}
    if set(arrays) != learner_keys | log_keys:
        raise bad(f"it holds arrays {name_list(arrays)}, expected {name_list(learner_keys | log_keys)}")
    problem = (_tables_problem(algo, {k: arrays[k] for k in learner_keys}, config, len(seeds), share_tables=share)
               or _values_problem(arrays))
    if problem:
        raise bad(problem)
    n_rows = len(seeds) * done
    for col, dtype in LOG_DTYPES.items():
        a = arrays[f"log_{col}"]
        if a.shape != (n_rows,) or a.dtype != np.dtype(dtype):
            raise bad(f"log column {col!r} is {a.dtype}{list(a.shape)}, expected {dtype}[{n_rows}]")
    scene, robot = meta.get("scene_rngs"), meta.get("robot_rngs")
    k, n = len(seeds), stream_count(config)
    ok = (isinstance(scene, list) and len(scene) == k and all(isinstance(s, dict) for s in scene)
          and isinstance(robot, list) and len(robot) == k
          and all(isinstance(r, list) and len(r) == n and all(isinstance(s, dict) for s in r) for r in robot))
    if not ok:
        raise bad(f"generator states are not {k} scene and {k}x{n} robot/team stream states")
    log = pd.DataFrame({c: arrays[f"log_{c}"] for c in LOG_DTYPES})
    return {"rounds_done": done, "learner": {k: arrays[k] for k in learner_keys},
            "scene_rngs": scene, "robot_rngs": robot, "log": log,
            "trainer": {"algo": algo, "seeds": seeds, "rounds": rounds, "config": config, "share_tables": share}}


def trainer_from_checkpoint(directory: str | Path, state: dict | None = None) -> Trainer:
    """Rebuild the `Trainer` that wrote a run folder's checkpoint, restored to where it stopped.

    Parameters
    ----------
    directory : str or Path
        The run folder.
    state : dict, optional
        What `load_checkpoint` returned, if it was read already.
    """
    state = load_checkpoint(directory) if state is None else state
    t = state["trainer"]
    trainer = Trainer(t["algo"], t["seeds"], t["rounds"], t["config"], share_tables=t["share_tables"])
    try:
        trainer.restore(state)
    except (TypeError, ValueError, KeyError, OverflowError, AttributeError) as e:
        raise FileFormatError(f"{Path(directory) / CHECKPOINT_NAME}: cannot restore its generator states "
                              f"({error_text(e)})") from None
    return trainer
