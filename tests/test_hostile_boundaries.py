"""Hostile input at the package's trust boundaries (issue 26): what a plugin learner returns,
what a cache entry holds, values of the wrong type, a verdict without its comparison
decision, and a read-only install. Each case ends in one clear error line (exit 2 from the
CLI), in a recomputation, or reads back identical."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import boxpush

PACKAGE = Path(boxpush.__file__).resolve().parent


# --------------------------------------------------------------------------- read-only install


def test_a_read_only_install_imports_and_compiles_without_a_cache(tmp_path):
    """With the package folder, NUMBA_CACHE_DIR and HOME unwritable, import, --version and a kernel
    work, after one warning line (no cache)."""
    # As root, permission bits do not stop a write; a regular file where a folder should be does:
    # the package's __pycache__, HOME and NUMBA_CACHE_DIR's parent are files.
    shutil.copytree(PACKAGE, tmp_path / "pkg" / "boxpush", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "pkg" / "boxpush" / "__pycache__").write_text("")
    (tmp_path / "home").write_text("")
    env = os.environ | {"HOME": str(tmp_path / "home"), "NUMBA_CACHE_DIR": str(tmp_path / "home" / "numba"),
                        "PYTHONPATH": str(tmp_path / "pkg"), "MPLCONFIGDIR": str(tmp_path / "home" / "mpl")}
    env.pop("BOXPUSH_JIT_CACHE", None)
    code = ("import numpy as np, boxpush, boxpush.jitcache as j\n"
            "from boxpush import kernels\n"
            "out = np.zeros(1)\n"
            "kernels.goal_distance(np.zeros((1, 2)), np.array([[3.0, 4.0]]), out)\n"
            "print(boxpush.__file__, j.CACHE, out[0])\n")
    got = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tmp_path)
    assert got.returncode == 0, got.stderr
    assert got.stdout.split() == [str(tmp_path / "pkg" / "boxpush" / "__init__.py"), "False", "5.0"]
    warnings = got.stderr.strip().splitlines()
    assert len(warnings) == 1 and "compiling them without one" in warnings[0], got.stderr
    got = subprocess.run([sys.executable, "-m", "boxpush", "--version"], env=env, capture_output=True, text=True,
                         cwd=tmp_path)
    assert got.returncode == 0 and got.stdout.startswith("boxpush "), got.stderr
    assert len(got.stderr.strip().splitlines()) == 1
