"""Tests of README.md and the book's usage pages (`DOCUMENTS`): every ``python`` and ``bash``
code block runs as pasted, at a tiny scale.

How the scale is reduced: the test rewrites each block's text with the substitutions in
`TINY` before running it (``--rounds 2000`` -> ``--rounds 2``, ``rounds=500`` ->
``rounds=2``, ``--max-steps 5000`` -> ``--max-steps 40``, ``$(seq 0 19)`` -> ``$(seq 0 1)``,
``Config()`` -> ``Config(max_steps=40)``...); nothing else changes, so a snippet whose
names, flags or files stop working fails here. Every block runs in a fresh process (a
Python block with ``python -c``-like isolation: no names carried over from another block)
in one temporary folder per document, shared by its blocks in order (the ``train`` block
makes the ``runs/`` that the ``evaluate`` block reads), with this checkout first on ``PYTHONPATH`` and
this interpreter's folder first on ``PATH`` (so ``python`` is the one running the tests).
Lines that call ``make`` are run as ``make -n`` (dry run: the target exists and its recipe
expands) in the repository, since ``make test`` runs this test and ``make reproduce`` takes
hours.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

HANG = 1800.0
"""Seconds after which a subprocess counts as hung: a guard against a hang, not a time limit (a
machine three times slower under load stays far below it)."""

pytestmark = pytest.mark.slow  # every block runs in a subprocess: `make check` leaves them to `make test`

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCUMENTS = ("README.md", "docs/usage.md", "docs/extending.md")
"""The pages whose examples are tested: the README and the book's pages of examples."""

TINY: list[tuple[str, str]] = [
    (r"--rounds \d+", "--rounds 2"),
    (r"--max-steps \d+", "--max-steps 40"),
    (r"--test-rounds \d+", "--test-rounds 1"),
    (r"--checkpoint-every \d+", "--checkpoint-every 1"),
    (r"\$\(seq 0 \d+\)", "$(seq 0 1)"),
    (r"--seeds-per-job \d+", "--seeds-per-job 2"),
    (r"\brounds=\d+", "rounds=2"),
    (r"\bConfig\(\)", "Config(max_steps=40)"),
    (r"render_mode=\"rgb_array\"\)", "render_mode=\"rgb_array\", max_steps=40)"),
]


def code_blocks(text: str) -> list[tuple[str, str]]:
    """(language, code) of every fenced ``python`` or ``bash`` block of `text`, in order."""
    return [(m[1], m[2]) for m in re.finditer(r"^```(python|bash)[^\n]*\n(.*?)^```", text, re.M | re.S)]


def tiny(code: str) -> str:
    """`code` with the scale-setting numbers of `TINY` replaced by tiny ones."""
    for pattern, repl in TINY:
        code = re.sub(pattern, repl, code)
    return code


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env["MPLBACKEND"] = "Agg"
    return env


def _run(lang: str, code: str, cwd: Path) -> subprocess.CompletedProcess:
    if lang == "python":
        cmd = [sys.executable, "-c", code]
    else:
        # a `make X` line becomes a dry run in the repository (see the module docstring)
        code = re.sub(r"^make (.*?)(\s+#.*)?$", rf"make -n -C {ROOT} \1 >/dev/null", code, flags=re.M)
        cmd = ["bash", "-euo", "pipefail", "-c", code]
    return subprocess.run(cmd, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=HANG)


BLOCKS = [(doc, lang, code) for doc in DOCUMENTS
          for lang, code in code_blocks((ROOT / doc).read_text(encoding="utf-8"))]


@pytest.mark.parametrize("doc", DOCUMENTS)
def test_each_document_has_examples(doc):
    """Each tested page shows code examples (so the test below checks something); the README both languages."""
    langs = {lang for d, lang, _ in BLOCKS if d == doc}
    assert langs == {"python", "bash"} if doc == "README.md" else langs


def test_the_readme_stays_short():
    """The README is a first page (under 200 lines, 1,000 words: five minutes); the reference lives in the book."""
    text = README.read_text(encoding="utf-8")
    assert len(text.splitlines()) < 200 and len(text.split()) < 1000


def test_the_readme_starts_with_the_robots_and_the_three_minute_road():
    """The README's order: what the robots do, a picture, make demo and make venv, the quick start, then the answer."""
    text = README.read_text(encoding="utf-8")
    marks = ("robots", "![", "\nmake demo", "\nmake venv", "## Quick start", "## The answer", "## The two commands")
    order = [text.find(mark) for mark in marks]
    assert -1 not in order and order == sorted(order), order


def test_tiny_rewrites_the_scale_and_nothing_else():
    """The substitutions shrink rounds, steps and seeds, and leave names and other flags alone."""
    code = "python -m boxpush train --rounds 2000 --max-steps 5000 --seed $(seq 0 19) --out runs/x"
    assert tiny(code) == "python -m boxpush train --rounds 2 --max-steps 40 --seed $(seq 0 1) --out runs/x"
    code = "boxpush.train('single', seeds=[0, 1], rounds=500)"
    assert tiny(code) == "boxpush.train('single', seeds=[0, 1], rounds=2)"


@pytest.fixture(scope="module")
def workdirs(tmp_path_factory):
    """One folder per document, that its blocks share, in order."""
    return {doc: tmp_path_factory.mktemp(Path(doc).stem) for doc in DOCUMENTS}


@pytest.mark.parametrize("index", range(len(BLOCKS)),
                         ids=[f"{Path(d).stem}-{i}-{lang}" for i, (d, lang, _) in enumerate(BLOCKS)])
def test_readme_block_runs_as_pasted(index, workdirs):
    """Code block `index` of the README or a usage page runs, at a tiny scale, with exit status 0."""
    doc, lang, code = BLOCKS[index]
    done = _run(lang, tiny(code), workdirs[doc])
    assert done.returncode == 0, f"{doc} block ({lang}) failed:\n{tiny(code)}\n{done.stderr[-3000:]}"
