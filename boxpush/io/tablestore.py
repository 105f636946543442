"""The store of trained tables (issue 9): every training job's `Tables`, kept where a later
test finds them without retraining.

Paper-scale Team Q tables are ~140 MB per job (10 seeds x 8192 states x 6^3 joint actions),
too large for ``data/`` (kept <= 25 MB), so the store is a local folder outside git:
``$BOXPUSH_TABLES``, by default ``~/.cache/boxpush/tables``. ``make reproduce`` fills it
(`companion.run_all` passes it to the sweep and the multiverse). An entry is one
``<key>.npz`` in `files.save_tables` format; its key is that of the job's training part
(algorithm, seeds, rounds, overrides), the full Config and the code fingerprint, so jobs
that differ only in their test rounds share their tables.

An entry is also checked against the job that asks for it (`TableStore.get` with `job`):
tables of another algorithm, other seeds or another config under its key (a file copied in
by hand, a foreign store) are reported by name in one line and trained again, never tested.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..training import Tables
from .cache import entry_key, report_unused
from .files import FileFormatError, load_tables, save_tables
from .runfolder import FolderError, output_dir

TABLES_ENV = "BOXPUSH_TABLES"


def tables_dir() -> Path:
    """Where trained tables are kept: ``$BOXPUSH_TABLES`` or ``~/.cache/boxpush/tables``."""
    env = os.environ.get(TABLES_ENV)
    return Path(env) if env else Path.home() / ".cache" / "boxpush" / "tables"


def usable_tables_dir() -> Path:
    """`tables_dir()`, refused (`FolderError`, one line naming ``$BOXPUSH_TABLES``) when it
    exists but is not a folder, or cannot be made or written: checked once before a study's
    first job, rather than found by every job that keeps its tables there."""
    try:
        return output_dir(str(tables_dir()), TABLES_ENV)
    except FolderError as e:
        raise FolderError(f"the table store (${TABLES_ENV}, default ~/.cache/boxpush/tables): {e}") from None


class TableStore:
    """Trained tables in a folder, one ``<key>.npz`` (`files.save_tables`) per training job."""

    def __init__(self, folder: str | Path | None = None):
        self.folder = Path(folder) if folder is not None else tables_dir()

    def path(self, key: str) -> Path:
        return self.folder / f"{key[:24]}.npz"

    def has(self, key: str) -> bool:
        """Whether a file is stored under `key` (cheap: it is not read)."""
        return self.path(key).exists()

    def get(self, key: str, job=None, base=None) -> Tables | None:
        """The stored tables of `key`, or None when absent, unreadable or (given the `job`,
        a `sweep.Job`, and its `base` config) not the tables that job trains: its algorithm,
        seeds and config (then reported on stderr in one line)."""
        path = self.path(key)
        if not path.exists():
            return None
        try:
            tables = load_tables(path)
        except FileFormatError as e:
            report_unused(path, str(e).removeprefix(f"{path}: "))
            return None
        if job is not None:
            config = job.config(base).replace(rounds=job.rounds)  # as `training.Trainer` records it
            got = (tables.algo, tuple(tables.seeds), tables.config)
            if got != (job.algo, tuple(job.seeds), config):
                what = "algorithm" if got[0] != job.algo else "seeds" if got[1] != tuple(job.seeds) else "config"
                report_unused(path, f"it holds tables of another {what} than its job trains "
                              f"({job.algo}, seeds {list(job.seeds)[:6]})")
                return None
        return tables

    def put(self, key: str, tables: Tables) -> Path:
        self.folder.mkdir(parents=True, exist_ok=True)
        save_tables(self.path(key), tables)
        return self.path(key)


def tables_key(job, base=None) -> str:
    """The store key of a job's trained tables: its training fields, config and the code."""
    d = {k: v for k, v in job.to_dict().items() if k in ("algo", "seeds", "rounds", "overrides")}
    return entry_key({"kind": "tables", **d}, job.config(base).to_dict())
