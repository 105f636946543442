"""Memory from the OS for the learners' tables: zero arrays mapped page by page as they are
first written (`lazy_zeros`) and copy-on-write copies of a team's tables (`cow_take`, Linux
``memfd`` and ``mmap`` through ctypes). The one module of the package that maps memory itself.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import mmap
import os
import sys

import numpy as np

LAZY_BYTES = 1 << 22
"""Zero arrays from this size (4 MiB) up come from `lazy_zeros`."""


def lazy_zeros(shape, dtype) -> np.ndarray:
    """A zero array whose memory the OS maps 4 KiB page by page as it is first written.

    A short run visits few states, so it touches few rows of its tables. ``np.zeros`` is
    lazy too (calloc), but on Linux NumPy advises huge pages for large arrays, and where
    transparent huge pages are on ("madvise", the common default) the first touch of each
    2 MiB then zeroes (and may compact memory for) the whole huge page: 64 Team Q teams
    (906 MB of tables) paid ~0.65 s of system time in a 2-round run, 40% of it
    (benchmarks/short_runs.py). A private anonymous mapping advised against huge pages
    costs one 4 KiB page per touched row instead; steady-state speed is the same
    (measured at batch 10 over 60 rounds). Small arrays, and systems without anonymous
    private mappings, get ``np.zeros``.
    """
    dtype = np.dtype(dtype)
    nbytes = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    flags = getattr(mmap, "MAP_PRIVATE", None), getattr(mmap, "MAP_ANONYMOUS", None)
    if nbytes < LAZY_BYTES or None in flags:
        return np.zeros(shape, dtype=dtype)
    buf = mmap.mmap(-1, nbytes, flags=flags[0] | flags[1])  # private: a forked worker gets its own copy
    if hasattr(mmap, "MADV_NOHUGEPAGE"):
        buf.madvise(mmap.MADV_NOHUGEPAGE)
    return np.frombuffer(buf, dtype=dtype).reshape(shape)


COW_FROM = 4
"""`cow_take` maps copy-on-write only where the copies would be at least this many times the
tables they copy (4 worlds a team on average); below, a plain copy costs less CPU."""

_MAP_FIXED = 0x10  # Linux's value; Python's mmap module does not export it


@functools.cache
def _libc_mmap():
    """libc's mmap through ctypes (Linux only), or None."""
    if sys.platform != "linux" or not hasattr(os, "memfd_create"):
        return None
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    fn = libc.mmap
    fn.restype = ctypes.c_void_p
    fn.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_long]
    return fn


def cow_take(given: np.ndarray, teams) -> np.ndarray:
    """``np.take(given, teams, axis=0)`` whose rows are copy-on-write: row b shares
    ``given[teams[b]]``'s memory until it is first written, then the OS copies the 4 KiB
    pages written (`TabularLearner` ``teams=``).

    Why: a test world learns in its own copy of its team's tables, but a test round
    touches few of their rows. 50 Team Q test worlds copied 675 MB per map (about 4 s of a
    22 s multiverse unit); now the teams' tables are written once to an in-memory file and
    each world maps its team's part privately. Where that cannot be done (not Linux, rows
    not a whole number of pages, under `LAZY_BYTES`) this is ``np.take``; so it is where
    the copies would hold less than `COW_FROM` times `given`'s bytes, where memory is no
    concern and the in-memory file's cost (the OS allocates each shared page) dominates:
    2 Team Q teams of a world each took 42 ms of CPU through the file, 4 ms by ``np.take``;
    10 teams of 5 worlds, 274 ms against 130 ms, but 708 MB of copies against the file's
    142 MB (benchmarks/table_copies.py, medians of 7 at load 4, 2026-12-24). The values are
    the same either way.
    """
    given = np.ascontiguousarray(given)
    teams = np.asarray(teams, dtype=np.int64)
    row = given[0].nbytes if len(given) else 0
    total = row * len(teams)
    shared = total >= LAZY_BYTES and total >= COW_FROM * given.nbytes and row % mmap.PAGESIZE == 0
    libc_mmap = _libc_mmap() if shared else None
    if libc_mmap is None or (teams < 0).any() or (teams >= len(given)).any():
        return np.take(given, teams, axis=0)
    fd = os.memfd_create("boxpush-tables", os.MFD_CLOEXEC)
    try:
        os.ftruncate(fd, given.nbytes)
        with mmap.mmap(fd, given.nbytes, flags=mmap.MAP_SHARED) as src:
            np.frombuffer(src, np.uint8)[:] = given.reshape(-1).view(np.uint8)
        # reserve the whole range as one Python-owned mapping (freed, overlays and all, when
        # the array's last reference goes), then map each world's team over its part
        region = mmap.mmap(-1, total, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
        anchor = ctypes.c_char.from_buffer(region)
        base = ctypes.addressof(anchor)
        del anchor  # a held export would keep `region` from ever being freed
        for b, t in enumerate(teams.tolist()):
            where = base + b * row
            got = libc_mmap(where, row, mmap.PROT_READ | mmap.PROT_WRITE, mmap.MAP_PRIVATE | _MAP_FIXED, fd, t * row)
            if got != where:
                raise OSError(ctypes.get_errno(), "mmap of a team's tables failed")
    finally:
        os.close(fd)  # the mappings keep the file alive
    return np.frombuffer(region, dtype=given.dtype).reshape((len(teams),) + given.shape[1:])
