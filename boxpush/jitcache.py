"""Where numba keeps the compiled kernels: one folder per version of the compiled sources.

Why: numba's cache (``cache=True``) checks only the file of the function it loads, not the
files of the functions compiled into it. A learner's fused loop (`fused.loop`
...) inlines `kernels.observe`, `fused.env_step` and `world._unpack`; after a change to
kernels.py numba still loaded the loop compiled against the old kernels (seen on
2026-12-17: a speed-up of `kernels.observe` reached the direct calls but not the fused
loops, until the cache was cleared). So the folder is keyed by a hash of every file with
compiled functions: a changed kernel can never be loaded in its old form.

`configure` runs when this module is imported, which ``boxpush/__init__`` does before any
module that compiles (numba reads the folder when a function is decorated). The folder is
``$NUMBA_CACHE_DIR/boxpush-<hash>`` when NUMBA_CACHE_DIR is set (``make test``'s
bounds-checked run sets its own), else ``boxpush/__pycache__/numba/boxpush-<hash>``, or
``~/.cache/boxpush/numba/boxpush-<hash>`` where the package folder is not writable. The
choice goes into NUMBA_CACHE_DIR, so worker processes (`sweep`, Dask) load the same folder.
In the package's own folder, the folders of other versions are removed once a day has
passed since they were last written (~7.5 MB each); ``make clean`` removes them all.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import time
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
COMPILED = ("kernels.py", "fused.py", "chipmunk.py", "world.py", "learners/*.py")
"""The package's files with compiled functions (`numba.njit`): any of them may be compiled
into another's."""
PREFIX = "boxpush-"
STALE_AFTER = 86_400.0


def sources_hash() -> str:
    """16 hex digits of the SHA-256 of the compiled files, in a fixed order."""
    h = hashlib.sha256()
    for pattern in COMPILED:
        for path in sorted(PACKAGE.glob(pattern)):
            h.update(path.relative_to(PACKAGE).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK)


def _prune(root: Path, keep: str) -> None:
    """Remove the package folder's other versions untouched for `STALE_AFTER` seconds: a
    process still running an older version may compile into its folder (numba fails when
    that folder is gone), so only folders no process has written to for a day go."""
    now = time.time()
    for old in root.glob(PREFIX + "*"):
        try:
            stale = old.name != keep and now - old.stat().st_mtime > STALE_AFTER
        except OSError:
            continue
        if stale:
            shutil.rmtree(old, ignore_errors=True)


def configure() -> Path:
    """Point numba's cache at this version's folder (and NUMBA_CACHE_DIR at it); returns it."""
    folder_name = PREFIX + sources_hash()
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given and Path(given).name == folder_name:  # a worker of this process, or a second call
        folder = Path(given)
    elif given:
        folder = Path(given) / folder_name
    else:
        root = PACKAGE / "__pycache__" / "numba"
        if not _writable(root):
            root = Path.home() / ".cache" / "boxpush" / "numba"
        folder = root / folder_name
        if root.parent.parent == PACKAGE:
            _prune(root, folder_name)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)  # numba reads it when it is first imported
    if "numba" in sys.modules:  # already imported (by the user's code): tell its config too
        sys.modules["numba"].config.CACHE_DIR = str(folder)
    return folder


FOLDER = configure()
