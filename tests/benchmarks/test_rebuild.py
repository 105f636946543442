"""Tests of benchmarks/rebuild.py's command line: a mistake is one line and exit 2, before any work."""

import pytest

from tests.scripts import ROOT, assert_one_line_error, run_python

REBUILD = ROOT / "benchmarks" / "rebuild.py"


@pytest.fixture
def inputs(tmp_path):
    """A file where a folder is wanted, and a ledger cut in the middle of its first line."""
    (tmp_path / "file").write_text("not a folder\n")
    (tmp_path / "cut.json").write_text('[\n {"phase": "tuning", "sca')
    (tmp_path / "not-lines.json").write_text('{"phase": "tuning"}')
    return tmp_path


@pytest.mark.parametrize("args, says", [
    (["--phases", "tuning", "--scratch", "{d}/file"], "--scratch {d}/file: exists and is not a folder"),
    (["--phases", "tuning", "--scratch", "{d}/file/new"], "--scratch {d}/file: is not a folder"),
    (["--report", "--ledger", "{d}/cut.json"], "{d}/cut.json: not a valid rebuild ledger: not valid JSON"),
    (["--phases", "tuning", "--scratch", "{d}/new", "--ledger", "{d}/cut.json"], "{d}/cut.json: not a valid"),
    (["--report", "--ledger", "{d}/not-lines.json"], "{d}/not-lines.json: not a rebuild ledger"),
    (["--phases", "tuning", "--scratch", "{d}/new", "--workers", "0"], "argument --workers: must be an integer"),
    (["--phases", "everything", "--scratch", "{d}/new"], "unknown phase(s) ['everything']"),
])
def test_a_mistake_is_one_line_and_exit_2_before_any_work(inputs, args, says):
    """A scratch path that is a file (or under one), a cut or foreign ledger, zero workers or an unknown phase:
    one line naming it, exit 2, nothing made (the scratch folder, the ledger untouched)."""
    ledger = (inputs / "cut.json").read_bytes()
    line = assert_one_line_error(run_python(REBUILD, *[a.format(d=inputs) for a in args], cwd=inputs))
    assert line.startswith("rebuild: error: ") and says.format(d=inputs) in line
    assert not (inputs / "new").exists() and (inputs / "cut.json").read_bytes() == ledger


def test_a_resumed_rebuild_runs_a_phase_again_only_when_its_plan_grew():
    """A phase an earlier segment ended is skipped on resume unless its study lacks a result (its plan grew)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("rebuild", REBUILD)
    rebuild = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(rebuild)
    log = "rebuild: phase 'sweeps': 30.4 min, 1 pieces\nrebuild: phase 'confirmatory': 56.2 min, 36 pieces\n"
    lacks = {"sweeps": [], "confirmatory": ["the confirmatory test R2 3x heldout unit"], "contest": []}
    assert rebuild.ended_phases(["sweeps", "confirmatory", "contest"], log, lacks.get) == {"sweeps"}
    assert rebuild.ended_phases(["sweeps", "contest"], log, lambda n: []) == {"sweeps"}
