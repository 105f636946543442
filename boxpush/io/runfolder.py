"""Run folders of the command line: checked, locked for a run's life, replaced only when complete.

* `output_dir` / `output_file` refuse targets that are not folders / regular files (``/dev/null``,
  a FIFO, ``''``) before anything is computed.
* `locked` holds an exclusive ``fcntl.flock`` on the folder DIR itself for the life of a
  command, so a second process aimed at the same folder is refused at once with a clear
  line instead of both writing into it. The kernel drops the lock when the process ends,
  however it ends (nothing stale is left to clean up). `locked_file` does the same for a
  single output file (``render --out FILE.gif``), on a hidden ``.FILE.gif.lock`` beside it.
* `Staging` is how ``--force`` keeps the old results until the new ones are complete: the
  new files are written into ``DIR/.boxpush-new/`` and `Staging.swap_in` renames them over
  the old ones as one change (`archives.replace_together`: a rename that fails puts back the
  ones already made) and only then removes the old files the new run did not write. A full
  disk, a kill before the swap or a target that cannot be replaced leaves the old results
  whole.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import stat
from collections.abc import Iterator, Sequence
from pathlib import Path

from .archives import fsync_dir, replace_together
from .stops import stops_held

LOCK_NAME = ".boxpush.lock"
STAGING_NAME = ".boxpush-new"


class FolderError(Exception):
    """An output target that cannot be used; the message names it (exit status 2)."""


def output_dir(text: str, flag: str = "--out") -> Path:
    """`text` as an output folder: refuse '' and anything that exists but is not a folder."""
    if not text or not text.strip():
        raise FolderError(f"{flag} '': give a folder name")
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise FolderError(f"{out}: exists and is not a folder")
    parent = _existing_parent(out)
    if not parent.is_dir():
        raise FolderError(f"{parent}: is not a folder, so {out} cannot be made")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise FolderError(f"{parent}: is not writable, so {out} cannot be written")
    return out


def output_file(text: str, force: bool, flag: str = "--out") -> Path:
    """`text` as a file to write: refuse '', folders, devices/FIFOs, and existing files without `force`."""
    if not text or not text.strip():
        raise FolderError(f"{flag} '': give a file name")
    out = Path(text)
    if out.is_dir():
        raise FolderError(f"{out}: is a folder; give a file name")
    if os.path.lexists(out):
        st = os.stat(out) if out.exists() else os.lstat(out)
        if not stat.S_ISREG(st.st_mode):
            raise FolderError(f"{out}: exists and is not a regular file (a device, FIFO or broken link); "
                              "it is never replaced")
        if not force:
            raise FolderError(f"{out}: exists; use --force to replace it")
    if not out.parent.is_dir():
        raise FolderError(f"{out.parent}: no such folder")
    return out


def _existing_parent(p: Path) -> Path:
    p = p.absolute()
    while not p.exists():
        p = p.parent
    return p


def _try_lock(fd: int, out: Path, what: Path) -> None:
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            kind = "folder" if out == what or what.parent == out else "file"
            raise FolderError(f"{out}: another boxpush process is using this {kind} (it holds the lock on "
                              f"{what}); wait for it to end or use another {kind}") from None
        raise


@contextlib.contextmanager
def locked(out: Path) -> Iterator[bool]:
    """Create `out` if needed and hold its lock for the block; yields whether `out` was created.

    The lock is a ``flock`` on the folder itself (Linux, BSD, macOS), or, where folders cannot
    be locked (some network file systems), on ``DIR/.boxpush.lock``. Refuses (`FolderError`)
    if another process holds it. If the block fails and `out` was created here and is still
    empty, `out` is removed again.
    """
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise FolderError(f"{out}: cannot be made ({e.strerror or type(e).__name__})") from None
    fds = []
    try:
        try:
            fds.append(os.open(out, os.O_RDONLY | os.O_DIRECTORY))
            _try_lock(fds[-1], out, out)
        except FolderError:
            raise
        except OSError:  # folders cannot be locked here: use a lock file
            lock = out / LOCK_NAME
            try:
                fds.append(os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644))
                _try_lock(fds[-1], out, lock)
            except OSError as e:
                raise FolderError(f"{out}: cannot be locked ({e.strerror or type(e).__name__})") from None
        ok = False
        try:
            yield created
            ok = True
        finally:
            if not ok and created:
                with contextlib.suppress(OSError):
                    if {p.name for p in out.iterdir()} <= {LOCK_NAME}:
                        with contextlib.suppress(FileNotFoundError):
                            (out / LOCK_NAME).unlink()
                        out.rmdir()
    finally:
        for fd in fds:
            os.close(fd)  # releases the lock


@contextlib.contextmanager
def locked_file(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on the output file `path` for the block: a ``flock`` on the hidden
    ``.NAME.lock`` beside it (the file itself is replaced by a rename, so its own inode cannot
    carry the lock). Refuses (`FolderError`) if another process holds it. The lock file is
    removed at the end; a process that opened it just before is sent round again (the inode
    it locked is no longer the one under the name)."""
    lock = path.with_name(f".{path.name}.lock")
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        except OSError as e:
            raise FolderError(f"{path}: cannot be locked ({e.strerror or type(e).__name__})") from None
        try:
            _try_lock(fd, path, lock)
            with contextlib.suppress(FileNotFoundError):
                if os.stat(lock, follow_symlinks=False).st_ino == os.fstat(fd).st_ino:
                    break
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)
        os.close(fd)  # releases the lock


class Staging:
    """``DIR/.boxpush-new``: where a ``--force`` run writes until its results are complete."""

    def __init__(self, out: Path):
        self.out = out
        self.dir = out / STAGING_NAME

    def fresh(self) -> Path:
        """An empty staging folder (what an earlier, unfinished forced run left is discarded)."""
        self.discard()
        self.dir.mkdir()
        return self.dir

    def discard(self) -> None:
        if self.dir.is_symlink() or self.dir.is_file():
            self.dir.unlink()
        elif self.dir.exists():
            shutil.rmtree(self.dir)

    def swap_in(self, names: Sequence[str], stale: Sequence[str]) -> None:
        """Rename the staged `names` over the old files as one change (`replace_together`: a
        rename that fails puts back the files already replaced, so DIR holds the old set or
        the new one), then remove the old `stale` ones not staged.

        SIGINT and SIGTERM wait for the end of the swap, so a stop never leaves half of it."""
        with stops_held():
            replace_together([(self.dir / n, self.out / n) for n in names])
            for n in stale:
                if n not in names:
                    with contextlib.suppress(FileNotFoundError):
                        (self.out / n).unlink()
        self.discard()
        fsync_dir(self.out)
