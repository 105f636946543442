"""Safe files underneath every format of boxpush: atomic writes and checked ``.npz`` archives.

Every write is atomic (`atomic_write`): the bytes go to a temporary file in the same
folder, are flushed and fsync'ed, and only then renamed onto the final name with
`os.replace`. A crash at any moment leaves either the old file or the new one under the
final name, never a mixture. An archive (`write_npz`, `read_npz`) holds named arrays and
a ``metadata`` JSON entry with its format name and every array's shape, dtype and SHA-256;
reading checks all of it, and the members' headers, before any array is used
(`FileFormatError` names the file and the problem otherwise).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
import tempfile
import zipfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from ..safeio import MAX_JSON_BYTES, InputError, check_memory, check_regular_file, clip, loads, short
from .stops import stops_held

MAX_NPZ_BYTES = 64 * 2**30
"""Largest .npz read (5-robot Team Q tables of 10 seeds take ~25 GB; nothing is read unchecked)."""
_MAX_HEADER = 10_000
"""Largest .npy header read (numpy's own default limit)."""


FORMAT_VERSION = 1
"""Version of the tables and checkpoint formats written here; files of a newer version are refused."""


CHECKPOINT_NAME = "checkpoint.npz"
"""The file name of a run's checkpoint (`boxpush.io.files.save_checkpoint`)."""


def package_version() -> str:
    """boxpush's version, as files record it (``boxpush_version``)."""
    from .. import __version__  # late: the package imports this module while it is being built

    return __version__


class FileFormatError(ValueError):
    """A file is missing, cut short, damaged, foreign, or does not hold what was asked for.

    The message names the file and what is wrong with it.
    """


# --------------------------------------------------------------------------- atomic writes


def _temporary(path: Path) -> tuple[int, str]:
    """A new hidden temporary file ``.NAME.*.tmp`` beside `path`, with the usual mode: (fd, name)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
    except BaseException:
        os.close(fd)
        os.unlink(tmp)
        raise
    return fd, tmp


@contextlib.contextmanager
def atomic_write(path: str | Path, mode: str = "wb") -> Iterator[io.IOBase]:
    """Open a temporary file beside `path`; on success fsync it and rename it onto `path`.

    If the body raises (or the process dies), `path` is untouched and the temporary file
    is removed (or, after a kill, left as a hidden ``.name.*.tmp`` file, never under
    `path`). Text modes write UTF-8 with ``\\n`` line ends.

    Parameters
    ----------
    path : str or Path
        Final name of the file.
    mode : {"wb", "w"}
        Binary or text.
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"atomic_write mode must be 'wb' or 'w', got {mode!r}")
    path = Path(path)
    with stops_held():  # a stop waits for the file to be complete (or removed)
        yield from _atomic_write(path, mode)


def _atomic_write(path: Path, mode: str) -> Iterator[io.IOBase]:
    fd, tmp = _temporary(path)
    try:
        kw = {"encoding": "utf-8", "newline": ""} if mode == "w" else {}
        with os.fdopen(fd, mode, **kw) as f:
            fd = -1  # the file object owns it now
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if fd != -1:
            os.close(fd)
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    fsync_dir(path.parent)


def write_atomically(path: str | Path, write: Callable[[str], None]) -> Path:
    """`atomic_write` for a writer that takes a file name (matplotlib's ``savefig``, PIL's
    ``save``): call ``write(tmp)`` with a temporary file beside `path`, then fsync it and
    rename it onto `path`; on any error the temporary file is removed and `path` is left as it
    was. Returns `path`."""
    path = Path(path)
    with stops_held():  # a stop waits for the file to be complete (or removed)
        return _write_atomically(path, write)


def _write_atomically(path: Path, write: Callable[[str], None]) -> Path:
    fd, tmp = _temporary(path)
    os.close(fd)
    try:
        write(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    fsync_dir(path.parent)
    return path


def write_together(files: Sequence[tuple[str | Path, str]]) -> None:
    """Write text files as one change, so that no old file is touched until every new one is complete.

    Each (path, text) goes to a temporary file beside its path (flushed and fsync'ed); only
    when all are written are they renamed onto their names (`replace_together`: in the order
    given, with SIGINT and SIGTERM held off, the files already replaced put back if a rename
    fails). A failure before the renames (a full disk, a failing write) leaves every old file
    as it was and no temporary behind.
    """
    files = [(Path(p), text) for p, text in files]
    with stops_held():  # a stop waits for every file to be in place (or every old one back)
        tmps: list[str] = []
        try:
            for path, text in files:
                fd, tmp = _temporary(path)
                tmps.append(tmp)
                with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
                    f.write(text)
                    f.flush()
                    os.fsync(f.fileno())
            _replace_together([(Path(tmp), path) for tmp, (path, _) in zip(tmps, files)])
        finally:
            for name in tmps:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(name)


def replace_together(moves: Sequence[tuple[str | Path, str | Path]]) -> None:
    """Rename each complete (new, target) file onto its target as one change: in the order
    given, with SIGINT and SIGTERM held off (`stops_held`); if a rename fails (a target that
    is a folder, say), the targets already replaced are put back (from hard links kept of the
    old files) and the error is raised: the targets hold the old set or the new one, never a
    mix. The new files are on the targets' file system (beside them, or in a staging folder)."""
    with stops_held():
        _replace_together([(Path(new), Path(target)) for new, target in moves])


def _replace_together(moves: list[tuple[Path, Path]]) -> None:
    backups: list[str | None] = []
    done: list[Path] = []
    try:
        for new, path in moves:
            backups.append(None)
            if os.path.lexists(path):
                backup = f"{new}.old"
                with contextlib.suppress(OSError):  # (no hard links here: no way back either)
                    os.link(path, backup, follow_symlinks=False)
                    backups[-1] = backup
            os.replace(new, path)
            done.append(path)
    except BaseException:
        for path, backup in zip(done, backups):
            with contextlib.suppress(OSError):
                if backup is None:
                    os.unlink(path)
                else:
                    os.replace(backup, path)
        raise
    finally:
        for backup in backups:
            if backup:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(backup)
    for parent in dict.fromkeys(path.parent for _, path in moves):
        fsync_dir(parent)


def fsync_dir(directory: Path) -> None:
    """Make a rename durable (POSIX); a no-op where folders cannot be opened."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def json_text(data) -> str:
    """`data` as the indented JSON text `write_json` writes."""
    return json.dumps(data, indent=2, sort_keys=False) + "\n"


def write_json(path: str | Path, data) -> None:
    """Write `data` as indented JSON, atomically."""
    text = json_text(data)
    with atomic_write(path, "w") as f:
        f.write(text)


# --------------------------------------------------------------------------- npz archives


def _sha256(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).data).hexdigest()


def array_spec(a: np.ndarray) -> dict:
    """What an archive's metadata records of one array (`write_npz`, checked by `read_npz`):
    its shape, dtype and SHA-256."""
    return {"shape": list(a.shape), "dtype": a.dtype.str, "sha256": _sha256(a)}


def write_npz(path: str | Path, arrays: Mapping[str, np.ndarray], meta: dict,
               compression: int = zipfile.ZIP_DEFLATED) -> None:
    """An .npz of `arrays` plus a ``metadata`` JSON string entry, written atomically.

    Members carry a fixed timestamp, so the same arrays and metadata give the same bytes.
    `compression` is a `zipfile` method (numpy reads any of them): deflate by default (fast);
    the results cache uses LZMA (logs of floats come out ~16% smaller, for a slower write).
    """
    arrays = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
    for k, a in arrays.items():
        if a.dtype.kind not in "biuf":
            raise ValueError(f"array {k!r} has dtype {a.dtype}: only numbers and booleans are stored")
    meta = dict(meta) | {"arrays": {k: array_spec(a) for k, a in arrays.items()}}
    entries = {"metadata": np.array(json.dumps(meta, sort_keys=True))} | arrays
    with atomic_write(path, "wb") as f, zipfile.ZipFile(f, "w", compression=compression) as zf:
        for name, a in entries.items():
            info = zipfile.ZipInfo(name + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = compression
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as member:
                np.lib.format.write_array(member, a, allow_pickle=False)


def _member_header(npz, name: str) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype from an npz member's .npy header, without reading its data.

    The header must describe exactly the bytes the zip member holds (its declared size), so
    a damaged or hostile header can never make the reader allocate more than the file says.
    """
    info = npz.zip.getinfo(name + ".npy")
    with npz.zip.open(info) as fp:
        version = np.lib.format.read_magic(fp)
        if version == (1, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_1_0(fp, max_header_size=_MAX_HEADER)
        elif version == (2, 0):
            shape, fortran, dtype = np.lib.format.read_array_header_2_0(fp, max_header_size=_MAX_HEADER)
        else:
            raise ValueError(f"unsupported .npy version {version}")
        header_len = fp.tell()
    if dtype.hasobject or dtype.kind not in "biufU" or dtype.names is not None or fortran:
        raise ValueError(f"member {name!r} holds {dtype} data, not plain numbers or text")
    shape = tuple(shape)
    if any(not isinstance(n, int) or n < 0 for n in shape) or len(shape) > 8:
        raise ValueError(f"member {name!r} has an impossible shape {short(shape)}")
    nbytes = math.prod(shape) * dtype.itemsize
    if nbytes != info.file_size - header_len:
        raise ValueError(f"member {name!r} claims {dtype}{list(shape)} ({nbytes:,} bytes) but holds "
                         f"{info.file_size - header_len:,} bytes")
    return shape, dtype


def read_npz(path: str | Path, fmt: str, what: str, *, finite: bool = True,
             newest: int = FORMAT_VERSION) -> tuple[dict, dict[str, np.ndarray]]:
    """Metadata and arrays of an archive written by `write_npz` in format `fmt` (of a version
    up to `newest`, the newest its reader knows), all checked.

    Every array's shape and dtype are checked from its .npy header against the zip member
    and the metadata before any data is read; with `finite`, float arrays holding NaN or
    infinities are refused. Whatever a damaged file makes the readers raise becomes a
    `FileFormatError` naming the file.
    """
    path = Path(path)
    bad = lambda why: FileFormatError(f"{path}: not a valid {what} file: {why}")
    if not os.path.lexists(path):
        raise FileFormatError(f"{path}: no such file")
    try:
        check_regular_file(path, MAX_NPZ_BYTES)
    except InputError as e:
        raise FileFormatError(f"{e} (expected a {what} file, .npz)") from None
    try:
        with open(path, "rb") as f:
            magic = f.read(4)
    except OSError as e:
        raise FileFormatError(f"{path}: cannot be read ({error_text(e)})") from None
    if not magic:
        raise bad("the file is empty")
    if magic != b"PK\x03\x04":
        raise bad("it is not an .npz (zip) archive")
    try:
        npz = np.load(path, allow_pickle=False)
    except Exception as e:  # noqa: BLE001 - whatever a damaged archive raises, it is refused by name
        raise bad(f"not a readable .npz archive ({error_text(e)})") from None
    with npz:
        try:
            names = set(npz.files)
            if "metadata" not in names:
                raise bad(f"no metadata entry (it holds {name_list(names)})")
            shape, dtype = _member_header(npz, "metadata")
            if dtype.kind != "U" or shape != () or dtype.itemsize > 4 * MAX_JSON_BYTES:
                raise bad("the metadata entry is not a JSON string")
            meta = loads(str(npz["metadata"][()]), "its metadata")
            if not isinstance(meta, dict):
                raise bad("the metadata is not a JSON object")
            if meta.get("format") != fmt:
                raise bad(f"format is {short(meta.get('format'))}, expected {fmt!r}")
            version = meta.get("format_version")
            if not isinstance(version, int) or version < 1:
                raise bad(f"format_version {short(version)} is not a positive integer")
            if version > newest:
                raise bad(f"format version {version} is newer than this boxpush ({package_version()}) reads "
                          f"(up to {newest}); upgrade boxpush")
            specs = meta.get("arrays")
            if not isinstance(specs, dict) or set(specs) != names - {"metadata"}:
                raise bad(f"the metadata lists arrays {clip(name_list(specs if isinstance(specs, dict) else ()), 200)} "
                          f"but the file holds {clip(name_list(names - {'metadata'}), 200)}")
            headers = {name: _member_header(npz, name) for name in specs}  # before reading: may ask for GBs
            check_memory(sum(math.prod(sh) * dt.itemsize for sh, dt in headers.values()), f"{path}: its arrays")
            arrays = {}
            for name, spec in specs.items():
                shape, dtype = headers[name]
                if not isinstance(spec, dict) or not isinstance(spec.get("shape"), list) \
                        or not isinstance(spec.get("dtype"), str) or not isinstance(spec.get("sha256"), str):
                    raise bad(f"the metadata of array {name!r} is malformed")
                want = (tuple(spec["shape"]), np.dtype(spec["dtype"]))
                if (shape, dtype) != want:
                    raise bad(f"array {name!r} is {dtype}{list(shape)}, its metadata says "
                              f"{want[1]}{short(list(want[0]))}")
                a = npz[name]
                if _sha256(a) != spec["sha256"]:
                    raise bad(f"array {name!r} does not match its checksum (the file is damaged)")
                if finite and a.dtype.kind == "f" and not np.isfinite(a).all():
                    raise bad(f"array {name!r} holds NaN or infinite values")
                arrays[name] = a
        except FileFormatError:
            raise
        except InputError as e:
            raise bad(str(e)) from None
        except Exception as e:  # noqa: BLE001 - zipfile, zlib, numpy's header parser (tokenize, ast)...
            raise bad(f"damaged or cut short ({error_text(e)})") from None
    return meta, arrays


def error_text(e: BaseException) -> str:
    """An exception in one line: its type and message (``"BadZipFile: File is not a zip file"``)."""
    msg = " ".join(str(e).split())
    return f"{type(e).__name__}: {msg}" if msg else type(e).__name__


def name_list(names) -> str:
    """Names sorted and comma-separated for a message ("nothing" for none)."""
    names = sorted(names)
    return ", ".join(names) if names else "nothing"
