"""The compiled kernels' cache folder is keyed by the compiled sources (boxpush.engine.jitcache)."""

import inspect
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numba

from boxpush.engine import fused, jitcache, loops
from boxpush.learners import single_q


def _copy_package(tmp_path):
    pkg = tmp_path / "boxpush"
    shutil.copytree(jitcache.PACKAGE, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    return pkg


def test_hash_changes_with_any_compiled_file_and_only_with_them(tmp_path):
    """Editing kernels.py, a learner or a constant a kernel reads changes the hash; a file no compiled code sees
    does not."""
    pkg = _copy_package(tmp_path)
    first = jitcache.sources_hash(pkg)
    assert first == jitcache.sources_hash(pkg)
    for name in ("notes.py", "cli/app.py", "judge/verdict.py", "figures/plotting.py"):
        path = pkg / name
        path.write_text((path.read_text() if path.exists() else "") + "\nx = 1\n")
        assert jitcache.sources_hash(pkg) == first, name
    for name in ("engine/kernels.py", "learners/single_q.py", "engine/state.py", "config.py", "engine/jitcache.py"):
        path = pkg / name
        path.write_text(path.read_text() + "\n# changed\n")
        assert jitcache.sources_hash(pkg) != first, name
        first = jitcache.sources_hash(pkg)


def test_the_hash_covers_every_compiled_module_by_construction(tmp_path):
    """A new module that compiles with `njit` is hashed with what it imports, with no list to keep."""
    pkg = _copy_package(tmp_path)
    (pkg / "engine" / "extra_consts.py").write_text("K = 3\n")
    (pkg / "learners" / "new_q.py").write_text("from ..engine.extra_consts import K\n"
                                               "from ..engine.jitcache import njit\n")
    names = {p.relative_to(pkg).as_posix() for p in jitcache.compiled_sources(pkg)}
    assert {"learners/new_q.py", "engine/extra_consts.py", "engine/kernels.py", "engine/fused.py",
            "engine/world.py", "engine/chipmunk.py", "engine/jitcache.py", "learners/single_q.py"} <= names
    assert not {n for n in names if n.startswith(("cli/", "study/", "figures/"))}, names
    compiling = {p.relative_to(jitcache.PACKAGE).as_posix() for p in jitcache.PACKAGE.rglob("*.py")
                 if "jitcache import njit" in p.read_text()}
    assert compiling and compiling <= {p.relative_to(jitcache.PACKAGE).as_posix()
                                       for p in jitcache.compiled_sources()}


def test_fused_loops_are_cached_in_this_versions_folder():
    """A learner's fused loop (which inlines the kernels) and its generated module live in the folder named by
    the hash, through boxpush's own locator; numba's process-wide cache folder is left alone."""
    folder = jitcache.folder()
    assert folder.name == jitcache.PREFIX + jitcache.sources_hash()
    advance = fused.loop(single_q.KERNELS, 7)
    assert advance.stats.cache_path.startswith(str(folder) + os.sep)
    assert type(advance._cache._impl.locator).__name__ == "BoxpushLocator"
    assert Path(inspect.getfile(advance.py_func)).parent == folder / "loops"
    assert not numba.config.CACHE_DIR.endswith(folder.name)


LOAD = """
from boxpush import Config, train
from boxpush.engine import loops
train("lenient", [0], 1, Config(max_steps=20))
print(len(loops._LOOPS), [dict(f.stats.cache_misses) for f in loops._LOOPS.values()])
"""


def test_the_generated_fused_loop_loads_from_numbas_cache():
    """The one loop, generated per pair of kernels, compiles once: a second process loads it from numba's cache."""
    for _ in range(2):  # the first may compile (and write the cache); the second must not
        out = subprocess.run([sys.executable, "-c", LOAD], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "1 [{}]"


def test_a_changed_kernel_gets_a_new_loop_file(tmp_path, monkeypatch):
    """The generated module's name changes with the text of a kernel's source file (a plugin's edit is seen)."""
    k = single_q.KERNELS
    _, before = fused.loop_source(k, 7)
    real = loops.inspect.getfile
    copy = tmp_path / "single_q.py"
    copy.write_text(Path(real(k.act.py_func)).read_text() + "\n# changed\n")
    monkeypatch.setattr(loops.inspect, "getfile", lambda f: str(copy) if f is k.act.py_func else real(f))
    assert fused.loop_source(k, 7)[1] != before


NO_SIDE_EFFECTS = """
import os, sys
before = dict(os.environ)
import boxpush
assert "numba" not in sys.modules  # import boxpush loads no numba
from boxpush import Config, train
import numba
numba_dir = numba.config.CACHE_DIR
train("single", [0], 1, Config(max_steps=5))
from boxpush.engine import jitcache
@numba.njit(cache=True)
def theirs(x):
    return x + 1
theirs(1)
print(dict(os.environ) == before, numba.config.CACHE_DIR == numba_dir, jitcache.folder())
print(theirs.stats.cache_path)
"""


def test_boxpush_changes_no_process_wide_numba_setting(tmp_path):
    """Importing boxpush and training leave the environment and numba's cache folder unchanged; another
    module's cached function stays in numba's own place; a given NUMBA_CACHE_DIR holds boxpush's version
    folder."""
    user = tmp_path / "user"
    user.mkdir()
    (user / "script.py").write_text(NO_SIDE_EFFECTS)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    env.pop("BOXPUSH_JIT_CACHE", None)
    ours = jitcache.folder()
    if ours is not None and ours.is_dir():  # this version's kernels, so the training loads them, not compiles them
        shutil.copytree(ours, tmp_path / "numba" / ours.name)
    out = subprocess.run([sys.executable, str(user / "script.py")], env=env, capture_output=True, text=True,
                         check=True)
    same_env, same_dir, folder, theirs = out.stdout.split()
    assert (same_env, same_dir) == ("True", "True")
    assert folder == str((tmp_path / "numba" / (jitcache.PREFIX + jitcache.sources_hash())).resolve())
    assert theirs.startswith(str(tmp_path / "numba")) and jitcache.PREFIX not in theirs


def test_only_other_versions_untouched_for_a_day_are_removed(tmp_path):
    """Pruning keeps this version and any folder written to within the day."""
    keep, recent, stale = (tmp_path / (jitcache.PREFIX + name) for name in ("a", "b", "c"))
    for folder in (keep, recent, stale):
        folder.mkdir()
    old = time.time() - jitcache.STALE_AFTER - 60
    os.utime(stale, (old, old))
    os.utime(keep, (old, old))
    jitcache.prune(tmp_path, keep.name)
    assert keep.exists() and recent.exists() and not stale.exists()
