"""Where numba keeps boxpush's compiled functions: one folder per version of the compiled sources,
for boxpush's own functions only.

Why a folder per version: numba's cache (``cache=True``) checks only the file of the function
it loads, not the files of the functions compiled into it nor of the globals it froze. A
learner's fused loop (`fused.loop`) inlines `kernels.observe`, `envstep.env_step` and
`world.unpack`; after a change to kernels.py numba still loaded the loop compiled against the
old kernels (seen on 2026-12-17: a speed-up of `kernels.observe` reached the direct calls but
not the fused loops, until the cache was cleared). So the folder is keyed by a hash of every
file a compiled function can see (`compiled_sources`, found by construction: every module of
the package that imports `njit` (or `unrefcounted`) from here, and every package module those
import at module level, transitively): a changed kernel or constant can never be loaded in its old form.

Why only boxpush's functions: the folder is given to numba through a cache locator
(`locator_class`) that serves the files of this package and the generated fused loops
(``FOLDER/loops``) and nothing else, put first in numba's list of locators when the first
function is compiled. Nothing process-wide changes: ``NUMBA_CACHE_DIR`` and numba's
``config.CACHE_DIR`` are read, never written, so every other numba user of the process keeps
its cache where it was, and worker processes (`sweep`, Dask) find the same folder because
they compute the same hash. Nothing happens at ``import boxpush``: the folder is chosen,
and numba imported, by the first `njit` call.

The folder is ``$NUMBA_CACHE_DIR/boxpush-<hash>`` when NUMBA_CACHE_DIR is set (``make test``'s
bounds-checked run sets its own), else ``boxpush/__pycache__/numba/boxpush-<hash>``, or
``~/.cache/boxpush/numba/boxpush-<hash>`` where the package folder is not writable (each
candidate is tried in that order).

A read-only install: where none of them can be written (the package folder, NUMBA_CACHE_DIR
and HOME read-only), the kernels compile without a cache (`cache_enabled` is False), after one
warning line on stderr; ``BOXPUSH_JIT_CACHE=off`` in the environment asks for the same
without the warning. That case sets ``BOXPUSH_JIT_CACHE=off`` for the worker processes it
starts: the one environment variable boxpush writes, its own, so that each worker does not
warn again.
In the package's own folder, the folders of other versions are removed once a day has
passed since they were last written (~7.5 MB each); ``make clean`` removes them all.

A cache file that cannot be read: numba unpickles its index (``.nbi``) and data (``.nbc``)
files as they are, so a cut or damaged one ended a run in an ``UnpicklingError`` or
"unregistered extension code" traceback naming no file, and a data file copied over another
function's would have been run as that function. Every function `njit` compiles reads its
cache through `guarded_index_class` (numba's ``IndexDataCacheFile`` with its two readers
overridden, the one override of numba here besides the locator): a file that cannot be read,
or data that is not the compiled form of this function for this signature, is a cache miss
after one warning line naming the file, and the compiled result is written over it.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import os
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent
"""The package folder (``boxpush/``): the files `BoxpushLocator` serves."""
PREFIX = "boxpush-"
STALE_AFTER = 86_400.0
SWITCH = "BOXPUSH_JIT_CACHE"
"""Environment variable: "off" compiles without a cache (set for the workers of a process
that found no writable folder)."""


def _module_name(path: Path, package: Path) -> str:
    rel = path.relative_to(package.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


COMPILERS = ("njit", "unrefcounted")
"""The decorators of this module a compiling module imports."""


def _module_level_imports(path: Path, package: Path) -> tuple[set[str], bool]:
    """The package modules `path` imports at module level (absolute names), and whether it
    imports `njit` or `unrefcounted` from this module (it compiles)."""
    me = _module_name(path, package)
    here = me if path.name == "__init__.py" else me.rpartition(".")[0]
    root = package.name
    found, compiles = set(), False
    for node in ast.parse(path.read_bytes()).body:
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == root}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")[: len(here.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.split(".")[0] != root:
                continue
            found.add(module)
            found |= {f"{module}.{a.name}" for a in node.names}  # `from . import kernels`: a module
            compiles |= module == f"{root}.engine.jitcache" and any(a.name in COMPILERS for a in node.names)
    return found, compiles


def compiled_sources(package: Path | None = None) -> list[Path]:
    """Every file of the package a compiled function can see: the modules that compile (they
    import `njit` from here), this module, and every package module they import at module
    level, transitively (with the packages on the way), sorted."""
    package = PACKAGE if package is None else package
    files = {_module_name(p, package): p for p in package.rglob("*.py") if "__pycache__" not in p.parts}
    graph, todo = {}, []
    for name, path in files.items():
        imports, compiles = _module_level_imports(path, package)
        graph[name] = imports
        if compiles or path.resolve() == Path(__file__).resolve():
            todo.append(name)
    seen = set()
    while todo:
        name = todo.pop()
        if name in seen or name not in files:
            continue
        seen.add(name)
        parts = name.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]  # a package's __init__ runs first
        todo += graph[name]
    return sorted((files[n] for n in seen), key=lambda p: p.relative_to(package).as_posix())


def sources_hash(package: Path | None = None) -> str:
    """16 hex digits of the SHA-256 of `compiled_sources`, in a fixed order."""
    package = PACKAGE if package is None else package
    h = hashlib.sha256()
    for path in compiled_sources(package):
        h.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()[:16]


def _writable(folder: Path) -> bool:
    """Whether `folder` exists or can be made, and a file can be made in it: what numba's cache
    needs (as root, permission bits do not stop a write, so the write itself is tried)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        return False
    return True


def prune(root: Path, keep: str) -> None:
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


def choose_folder() -> Path | None:
    """This version's folder (the first writable candidate), or None when no candidate can be
    written or ``BOXPUSH_JIT_CACHE=off`` (then nothing is cached). Writes no environment
    variable but ``BOXPUSH_JIT_CACHE=off``, and that only when no folder can be written."""
    if os.environ.get(SWITCH, "").lower() == "off":
        return None
    folder_name = PREFIX + sources_hash()
    given = os.environ.get("NUMBA_CACHE_DIR")
    package_root = PACKAGE / "__pycache__" / "numba"
    candidates = [Path(given) / folder_name] if given else []
    candidates += [package_root / folder_name, Path.home() / ".cache" / "boxpush" / "numba" / folder_name]
    folder = next((c for c in candidates if _writable(c)), None)
    if folder is None:
        print(f"boxpush: warning: no writable folder for the compiled kernels' cache (tried "
              f"{', '.join(str(c.parent) for c in candidates)}); compiling them without one, at every start",
              file=sys.stderr)
        os.environ[SWITCH] = "off"  # worker processes: the same, without the warning
        return None
    if folder.parent == package_root:
        prune(package_root, folder_name)
    return folder.resolve()


_CHOSEN: list = []
_CHOOSING = threading.Lock()


def folder() -> Path | None:
    """This version's cache folder, chosen once per process (`choose_folder`), with
    `BoxpushLocator` put first in numba's locators; None: no cache."""
    with _CHOOSING:
        if not _CHOSEN:
            chosen = choose_folder()
            if chosen is not None:
                _register_locator()
            _CHOSEN.append(chosen)
    return _CHOSEN[0]


def cache_enabled() -> bool:
    """Whether the compiled functions are cached (a writable folder was found)."""
    return folder() is not None


def _inside(path: str, root: Path) -> bool:
    try:
        Path(path).resolve().relative_to(root)
    except (ValueError, OSError):
        return False
    return True


def _register_locator() -> None:
    """Put `locator_class` first in numba's cache locators (``numba.core.caching``'s
    ``CacheImpl._locator_classes``, the list numba tries in order; numba is pinned to the
    tested minor version in pyproject.toml); it answers only for boxpush's files, so every
    other function keeps numba's own locators."""
    from numba.core import caching

    locators = caching.CacheImpl._locator_classes
    if locator_class() not in locators:
        locators.insert(0, locator_class())


@functools.cache
def locator_class() -> type:
    """numba's cache locator for boxpush's files and generated loops (a subclass of numba's
    ``UserProvidedCacheLocator``, made on first use: numba is imported by the first compile,
    not by ``import boxpush``): their compiled forms go under this version's folder
    (`folder`), by their source folder, as numba's own NUMBA_CACHE_DIR locator would put
    them; for any other file it gives None, and numba asks its own locators."""
    from numba.core.caching import UserProvidedCacheLocator

    class BoxpushLocator(UserProvidedCacheLocator):
        __doc__ = locator_class.__doc__

        def __init__(self, py_func, py_file):
            super().__init__(py_func, py_file)
            self._cache_path = os.path.join(str(_CHOSEN[0]), self.get_suitable_cache_subpath(py_file))

        @classmethod
        def from_function(cls, py_func, py_file):
            if not _CHOSEN or _CHOSEN[0] is None or not (_inside(py_file, PACKAGE) or _inside(py_file, _CHOSEN[0])):
                return None
            return super(UserProvidedCacheLocator, cls).from_function(py_func, py_file)

    return BoxpushLocator


@functools.cache
def guarded_index_class() -> type:
    """numba's reader of a function's cache files (``IndexDataCacheFile``, made on first use as
    `locator_class` is) with its two readers overridden: an index that cannot be read is an
    empty one, a data file that cannot be read or holds another function's code (another
    name, module or signature) is a miss; each after one warning line on stderr naming the
    file. An empty index is what numba then saves over, so the next process finds the cache."""
    from numba.core.caching import IndexDataCacheFile

    class GuardedIndex(IndexDataCacheFile):
        __doc__ = guarded_index_class.__doc__

        def __init__(self, cache, py_func):
            super().__init__(cache.cache_path, cache._impl.filename_base, cache._impl.locator.get_source_stamp())
            self._owner = (py_func.__module__, py_func.__qualname__)
            self._warned = set()

        def _unreadable(self, path, why):
            if path not in self._warned:
                self._warned.add(path)
                print(f"boxpush: warning: the compiled-code cache file {path} cannot be used ({why}); "
                      f"compiling the function again", file=sys.stderr)

        def _load_index(self):
            try:
                overloads = super()._load_index()
                if not isinstance(overloads, dict):
                    raise TypeError(f"its index is a {type(overloads).__name__}, not a dict")
            except Exception as error:  # unpickling garbage can raise any exception
                self._unreadable(self._index_path, f"{type(error).__name__}: {error}")
                return {}
            return overloads

        def load(self, key):
            try:
                data = super().load(key)  # numba's: a miss (None) for a data file removed meanwhile
            except Exception as error:
                self._unreadable(self._data_path(self._load_index()[key]), f"{type(error).__name__}: {error}")
                return None
            if data is not None and not self._holds_owner(data, key):
                self._unreadable(self._data_path(self._load_index()[key]), "it holds another function's code")
                return None
            return data

        def _holds_owner(self, data, key) -> bool:
            """Whether `data` (``CompileResult._reduce``'s tuple) is the owner's, for key's signature."""
            if not (isinstance(data, tuple) and len(data) == 9):
                return False
            fndesc, signature = data[1], data[3]
            return ((getattr(fndesc, "modname", None), getattr(fndesc, "qualname", None)) == self._owner
                    and tuple(getattr(signature, "args", ())) == tuple(key[0]))

    return GuardedIndex


def _guard(dispatcher):
    """Read `dispatcher`'s cache through `guarded_index_class` (numba's dispatcher keeps its
    cache as ``_cache``, its index reader as that cache's ``_cache_file``)."""
    cache = getattr(dispatcher, "_cache", None)
    if hasattr(cache, "_cache_file"):
        cache._cache_file = guarded_index_class()(cache, dispatcher.py_func)
    return dispatcher


def njit(function=None, **options):
    """The decorator of every compiled function of the package: ``numba.njit(cache=...,
    nogil=True, **options)`` (``@njit``, or ``njit(inline="always")`` for a decorator with
    options), cached in this version's folder (`folder`) when one can be written, its cache
    read through `guarded_index_class`; numba is imported by the first module that compiles,
    not by ``import boxpush``. It counts references (``_nrt=True``) unless told otherwise
    (`unrefcounted`): said, not inherited, so that a function first compiled for a caller that
    does not count them is still compiled as for any other (numba passes that choice on to the
    functions a function calls, unless they say their own)."""
    import numba

    decorate = numba.njit(cache=cache_enabled(), nogil=True, **{"_nrt": True, **options})

    def compiled(f):
        return _guard(decorate(f))

    return compiled if function is None else compiled(function)


def unrefcounted(function):
    """`njit` without numba's reference counting (``_nrt=False``), for the functions of a
    step that only read and write arrays their caller holds.

    Why: numba counts the references of every array a compiled function is given, a field of
    a tuple it reads and a view it makes, with an atomic add and subtract each. A function
    given the fused step's record of 34 arrays (`envstep.Env`) counted all of them on entry
    and exit, and once more at each use, a few hundred atomic operations a step that change
    no number (tests/engine/test_envstep.py counts them). Such a function may not allocate
    (numba refuses to compile one that does: a slice copy allocates a temporary, so copies
    go element by element); the `njit` functions it calls count their own, and callers that
    count references call it as any other."""
    return njit(_nrt=False)(function)
