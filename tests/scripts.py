"""Running the entry points the docs name (``python -m boxpush``, ``python -m
boxpush.study.companion``, the benchmark scripts) as real subprocesses, and the check every
mistake must pass: exit status 2 and one line on stderr, never a traceback."""

import os
import subprocess
import sys
from pathlib import Path

from boxpush.cli.support import PROGRESS_LINE

ROOT = Path(__file__).resolve().parents[1]
ENV = os.environ | {"PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
HANG = 1800.0
"""Seconds after which a subprocess counts as hung: a guard against a hang, not a time limit (a
machine three times slower under load stays far below it)."""


def run_python(*args, cwd, env: dict | None = None) -> subprocess.CompletedProcess:
    """Run ``python ARGS`` (this interpreter, this checkout first on the path) in `cwd`, stdin
    closed, output captured; `env` adds to the environment."""
    return subprocess.run([sys.executable, *map(str, args)], cwd=cwd, env=ENV | (env or {}), capture_output=True,
                          text=True, stdin=subprocess.DEVNULL, timeout=HANG)


def message_lines(stderr: str) -> list[str]:
    """The lines of `stderr` besides the progress lines (`PROGRESS_LINE`) of work done before
    them: how many appear depends on the machine's speed, so a count of lines never counts them."""
    return [line for line in stderr.splitlines() if not PROGRESS_LINE.match(line)]


def assert_one_line_error(r: subprocess.CompletedProcess, status: int = 2) -> str:
    """Exit `status`, exactly one line on stderr besides the progress lines of work done before it
    (`message_lines`), no traceback; returns that line."""
    assert r.returncode == status, (r.returncode, r.stderr)
    lines = message_lines(r.stderr)
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    return lines[0]
