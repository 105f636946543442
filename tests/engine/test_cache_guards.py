"""Generated and cached compiled code is verified before use (boxpush.engine.loops.generated_module,
boxpush.engine.jitcache.guarded_index_class)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from boxpush.engine import fused, jitcache
from boxpush.learners import single_q


@pytest.fixture
def loop_file(tmp_path, monkeypatch):
    """Single-agent Q's generated loop (its text and name), written under a scratch cache folder."""
    monkeypatch.setattr(jitcache, "folder", lambda: tmp_path)
    text, name = fused.loop_source(single_q.KERNELS, 7)
    return text, name, fused.generated_module(name, text)


def test_an_edited_generated_loop_is_written_again_before_use(loop_file, capsys):
    """A generated loop edited so that it never learns is replaced by what boxpush generates, with one warning
    line naming it."""
    text, name, path = loop_file
    assert path.read_text() == text and capsys.readouterr().err == ""
    edited = text.replace("        if learn_on:\n", "        if False:\n")
    assert edited != text
    path.write_text(edited)
    assert fused.generated_module(name, text) == path
    assert path.read_text() == text
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and str(path) in err[0] and "writing it again" in err[0]


def test_a_cut_generated_loop_is_written_again_not_imported(loop_file, capsys):
    """A truncated generated loop (a SyntaxError at import) is written again whole, with one warning line."""
    text, name, path = loop_file
    path.write_bytes(path.read_bytes()[: len(text) // 2])
    assert fused.generated_module(name, text) == path
    compile(path.read_text(), str(path), "exec")
    assert path.read_text() == text
    assert len(capsys.readouterr().err.splitlines()) == 1


TRAIN = """
import hashlib, inspect
import numpy as np
from boxpush import Config, train
from boxpush.engine import loops
res = train("single", [0], 3, Config(max_steps=60))
(advance,) = loops._LOOPS.values()
print(hashlib.sha256(np.ascontiguousarray(res.tables.q).tobytes()).hexdigest(), inspect.getfile(advance.py_func))
"""


def _train() -> tuple[str, Path, str]:
    """Train single-agent Q briefly in a new process (its fused loop from this version's cache folder): the
    digest of its tables, the generated loop's file, stderr."""
    out = subprocess.run([sys.executable, "-c", TRAIN], capture_output=True, text=True, check=True)
    digest, path = out.stdout.split()
    return digest, Path(path), out.stderr


def test_a_process_never_runs_an_edited_or_cut_generated_loop():
    """The generated loop edited so that it never learns, or cut short, is written again by the next process,
    which learns the same tables as before the edit (no silent change, no SyntaxError), after one warning."""
    tables, path, _ = _train()
    text = path.read_text()
    for damaged in (text.replace("        if learn_on:\n", "        if False:\n"), text[: len(text) // 2]):
        assert damaged != text
        path.write_text(damaged)
        again, again_path, err = _train()
        assert (again, again_path) == (tables, path) and path.read_text() == text
        assert len(err.splitlines()) == 1 and str(path) in err, err


PROBE = """
import importlib.util, sys
from boxpush.engine import jitcache
path = jitcache.folder() / "probe" / "tiny.py"
path.parent.mkdir(exist_ok=True)
if not path.exists():
    path.write_text("from boxpush.engine.jitcache import njit\\n@njit\\ndef add(x):\\n    return x + 1\\n"
                    "@njit\\ndef sub(x):\\n    return x - 1\\n")
spec = importlib.util.spec_from_file_location("tiny", path)
module = importlib.util.module_from_spec(spec)
sys.modules["tiny"] = module
spec.loader.exec_module(module)
print(module.add(1), module.sub(1), sum(module.add.stats.cache_hits.values()), module.add.stats.cache_path)
"""


def _probe(cache_dir: Path) -> tuple[str, str, Path, str]:
    """Run two tiny compiled functions of a file in this version's cache folder (under `cache_dir`) in a new
    process: (add(1) and sub(1), add's cache hits, add's cache folder, stderr)."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    env.pop("BOXPUSH_JIT_CACHE", None)
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, check=True)
    add, sub, hits, folder = out.stdout.split()
    return f"{add} {sub}", hits, Path(folder), out.stderr


@pytest.mark.parametrize("damage", ["index", "data", "other function's data"])
def test_an_unusable_numba_cache_file_is_a_miss_with_one_warning(tmp_path, damage):
    """A garbage index (UnpicklingError), a garbage data file ("unregistered extension code 61") or another
    function's data file copied over this one's is a cache miss: the right result, one warning line naming the
    file, no traceback; the file is written again, so the next process loads from the cache."""
    results, hits, folder, _ = _probe(tmp_path)
    assert (results, hits) == ("2 0", "0")
    assert _probe(tmp_path)[:2] == ("2 0", "1")
    index, data = next(folder.glob("tiny.add-*.nbi")), next(folder.glob("tiny.add-*.1.nbc"))
    if damage == "index":
        target, why = index, "UnpicklingError"
        index.write_bytes(b"\xf4 not a pickle at all" * 4)
    elif damage == "data":
        target, why = data, "unregistered extension code 61"
        data.write_bytes(b"\x82=garbage")
    else:
        target, why = data, "another function's code"
        shutil.copyfile(next(folder.glob("tiny.sub-*.1.nbc")), data)
    results, hits, _, err = _probe(tmp_path)
    assert (results, hits) == ("2 0", "0")
    lines = err.splitlines()
    assert len(lines) == 1 and str(target) in lines[0] and why in lines[0], err
    assert _probe(tmp_path)[:2] == ("2 0", "1")
