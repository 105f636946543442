"""Reading untrusted input with limits: regular files of bounded size, JSON of bounded depth.

Every reader of the package (maps, configs, tables and checkpoint metadata, logs, run
records, cache entries) goes through these, so a hostile file is refused by name with one
line instead of a hang (a FIFO or a device opened for reading), a memory blow-up (``/dev/zero``,
a huge file), a crash deep in the standard library (``RecursionError`` on 100,000 nested
brackets, ``OverflowError`` on a 400-digit integer) or a non-finite number that would reach
the numba kernels (JSON's ``NaN`` and ``Infinity``).

The limits (documented in docs/decisions.md, "Hostile input"):

* `MAX_JSON_BYTES`: a JSON file or string holds at most 16 MB (a paper-scale checkpoint's
  metadata is ~40 kB);
* `MAX_JSON_DEPTH`: at most 64 nested arrays/objects (the deepest file written here has 6);
* `MAX_INT_DIGITS`: integers have at most 40 digits (a 128-bit PCG64 state word has 39);
* floats must be finite; ``NaN``, ``Infinity`` and literals that overflow (``1e400``) are refused.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path

import numpy as np

MAX_JSON_BYTES = 16 * 2**20
MAX_JSON_DEPTH = 64
MAX_INT_DIGITS = 40


class InputError(ValueError):
    """Untrusted input is unreadable or beyond a limit; the message names what and why."""


def memory_bytes() -> int | None:
    """Physical memory of the machine in bytes (None where it cannot be known)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_memory(nbytes: int, what: str) -> None:
    """Refuse (`InputError`) to allocate more than 90% of the machine's physical memory for `what`:
    better one line now than the out-of-memory killer later."""
    total = memory_bytes()
    if total is not None and nbytes > 0.9 * total:
        raise InputError(f"{what} needs {nbytes / 2**30:,.1f} GiB, more than this machine's "
                         f"{total / 2**30:,.1f} GiB of memory")


def short(v, limit: int = 60) -> str:
    """`repr(v)` cut to `limit` characters, so an error line stays one short line."""
    text = repr(v)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def clip(text: str, limit: int = 300) -> str:
    """`text` on one line, cut to `limit` characters."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_regular_file(path: str | Path, max_bytes: int | None = None) -> int:
    """Size of `path` if it is a regular file of at most `max_bytes`; else `InputError`.

    Uses ``os.stat`` before anything opens the file, so a FIFO or a device is refused
    without blocking and ``/dev/zero`` is never read.
    """
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as e:
        raise InputError(f"{path}: cannot be read ({e.strerror or type(e).__name__})") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{path}: is a folder, expected a file")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"{path}: is not a regular file (a FIFO, socket or device)")
    if max_bytes is not None and st.st_size > max_bytes:
        raise InputError(f"{path}: is {st.st_size:,} bytes, more than the {max_bytes:,} a file of this kind may hold")
    return st.st_size


def read_bytes(path: str | Path, max_bytes: int) -> bytes:
    """The bytes of a regular file of at most `max_bytes` (checked before and while reading)."""
    check_regular_file(path, max_bytes)
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except OSError as e:
        raise InputError(f"{path}: cannot be read ({e.strerror or type(e).__name__})") from None
    if len(data) > max_bytes:  # it grew after the stat
        raise InputError(f"{path}: holds more than the {max_bytes:,} bytes a file of this kind may hold")
    return data


def _depth(text: str) -> int:
    """Deepest nesting of arrays/objects in JSON text, strings aside (vectorised, linear time)."""
    b = np.frombuffer(text.encode("utf-8", "surrogatepass"), np.uint8)
    if not len(b):
        return 0
    # a quote is a string delimiter unless preceded by an odd run of backslashes
    quote = b == ord('"')
    if quote.any():
        back = b == ord("\\")
        # run length of backslashes ending at each position
        idx = np.arange(len(b))
        last_non = np.maximum.accumulate(np.where(~back, idx, -1))
        run_before = np.empty(len(b), np.int64)
        run_before[0] = 0
        run_before[1:] = idx[:-1] - last_non[:-1]
        quote &= run_before % 2 == 0
        inside = (np.cumsum(quote) - quote) % 2 == 1  # after an odd number of delimiters
    else:
        inside = np.zeros(len(b), bool)
    step = (((b == ord("[")) | (b == ord("{"))).astype(np.int64)
            - ((b == ord("]")) | (b == ord("}"))).astype(np.int64))
    step[inside | quote] = 0
    return int(np.cumsum(step).max(initial=0))


def _reject_constant(name: str):
    raise InputError(f"holds {name}: only finite numbers are allowed")


def _finite_float(text: str) -> float:
    v = float(text)
    if not np.isfinite(v):
        raise InputError(f"holds the number {short(text)}, beyond the range of a double")
    return v


def _bounded_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise InputError(f"holds an integer of {len(text.lstrip('-'))} digits (at most {MAX_INT_DIGITS})")
    return int(text)


def loads(text: str | bytes, what: str = "JSON"):
    """`json.loads` with limits: size, depth, integer digits, finite floats. `InputError` names `what`."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8-sig")  # (a byte-order mark, as some editors write, is dropped)
        except UnicodeDecodeError as e:
            raise InputError(f"{what}: not UTF-8 text (byte {e.start})") from None
    if len(text) > MAX_JSON_BYTES:
        raise InputError(f"{what}: {len(text):,} characters of JSON, more than {MAX_JSON_BYTES:,}")
    depth = _depth(text)
    if depth > MAX_JSON_DEPTH:
        raise InputError(f"{what}: JSON nested {depth} deep, more than {MAX_JSON_DEPTH}")
    try:
        return json.loads(text, parse_constant=_reject_constant, parse_float=_finite_float, parse_int=_bounded_int)
    except InputError as e:
        raise InputError(f"{what}: {e}") from None
    except json.JSONDecodeError as e:
        where = f"at line {e.lineno} column {e.colno}"  # (some of json's messages end in "at" already)
        raise InputError(f"{what}: not valid JSON ({e.msg.removesuffix(' at')} {where})") from None
    except (ValueError, RecursionError, OverflowError, MemoryError) as e:
        raise InputError(f"{what}: not valid JSON ({type(e).__name__})") from None


def load_json_file(path: str | Path, what: str = "JSON file", max_bytes: int = MAX_JSON_BYTES):
    """Parse a JSON file with the limits of `loads`; every failure is an `InputError` naming `path`."""
    data = read_bytes(path, max_bytes)
    return loads(data, f"{path}: not a valid {what}" if what else str(path))
