"""The guards of the commands that run work (``sweep``, ``study``, ``verdict``): the output folder
checked, locked for the command's life and never overwritten without ``--force``, the CSVs written
as one change, and a Dask scheduler's check and its error lines (one line, exit 2).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from pathlib import Path

from ..io.archives import write_together
from ..io.runfolder import locked, output_dir
from .support import CliError

__all__ = ["check_scheduler", "cluster_errors", "locked_out", "refuse_held", "results_folder", "write_csvs"]


def check_scheduler(address: str) -> None:
    """Refuse a Dask scheduler that cannot be used (`executors.check_address`), in one line."""
    from ..study.executors import ClusterError, check_address

    try:
        check_address(address)
    except ClusterError as e:
        raise CliError(f"--scheduler {e}") from None


@contextlib.contextmanager
def cluster_errors() -> Iterator[None]:
    """A Dask scheduler that goes away or stops answering during the run: one line, exit 2."""
    from ..study.executors import ClusterError

    try:
        yield
    except ClusterError as e:
        raise CliError(f"--scheduler {e}; what finished is kept in the results cache") from None


def results_folder(args) -> Path | None:
    """--out as a folder (or creatable); what it holds is checked once it is locked (`refuse_held`)."""
    return None if args.out is None else output_dir(args.out)


def refuse_held(out: Path | None, names: Sequence[str], force: bool) -> None:
    """Refuse an --out that already holds any of `names`, unless `force`."""
    held = [n for n in names if out is not None and (out / n).exists()]
    if held and not force:
        raise CliError(f"{out}: already holds {', '.join(held)}; use --force to replace them")


@contextlib.contextmanager
def locked_out(out: Path | None, names: Sequence[str], force: bool) -> Iterator[None]:
    """Lock --out for the command's life (a second command on it is refused at once), then refuse
    what it holds without --force; nothing to lock without --out."""
    if out is None:
        yield
        return
    with locked(out):
        refuse_held(out, names, force)
        yield


def write_csvs(out: Path, frames: dict) -> None:
    """Write each data frame as ``out/NAME`` (CSV, no index) as one change (`write_together`):
    a failure (a full disk, a NAME that is a folder) leaves the old files or the new ones,
    never some of each."""
    write_together([(out / name, df.to_csv(index=False)) for name, df in frames.items()])
