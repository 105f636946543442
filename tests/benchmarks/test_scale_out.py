"""Tests of benchmarks/scale_out.py's command line: a mistake is one line and exit 2, before any work."""

import pytest

from tests.scripts import ROOT, assert_one_line_error, run_python

SCALE_OUT = ROOT / "benchmarks" / "scale_out.py"


@pytest.mark.parametrize("args, says", [
    (["--workers", "0"], "argument --workers: must be an integer in [1, 4,096], got '0'"),
    (["--check", "single", "--check-workers", "0"], "argument --check-workers: must be an integer in [1, 256]"),
    (["--check", "nope"], "--check nope: not a learner of the contest (single, team,"),
    (["--check", "confirmatory", "single"], "or give confirmatory or split alone"),
    (["--factor", "0"], "argument --factor: must be a number > 0, got '0'"),
    (["--factor", "nan"], "argument --factor: must be a number > 0, got 'nan'"),
    (["--check", "split"], "--check split needs results version 2 (BOXPUSH_RESULTS_VERSION=2)"),
])
def test_a_mistake_is_one_line_and_exit_2_before_any_work(tmp_path, args, says):
    """Zero workers (of the model or of --check), an unknown check or a factor that is not > 0: one line
    naming it, exit 2 (they were IndexError and ValueError tracebacks, or a table of NaN)."""
    line = assert_one_line_error(run_python(SCALE_OUT, *args, cwd=tmp_path, env={"BOXPUSH_RESULTS_VERSION": "1"}))
    assert line.startswith("scale_out: error: ") and says in line
