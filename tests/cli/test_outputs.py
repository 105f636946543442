"""A command that writes several files under --out writes them as one change: a failure leaves the old set or
the new one, never a mix (boxpush.cli.runs.write_csvs, boxpush.io.archives.write_together)."""

import errno
import os

import pytest

from boxpush.cli import app as cli
from tests.cli.test_cli import boxpush

SWEEP = ["sweep", "--algo", "single", "--seed", "0", "--rounds", "1", "--max-steps", "5", "--test-rounds", "1",
         "--workers", "1", "--cache", "cache", "--out", "out"]


def fill_the_disk_for(name: str, monkeypatch) -> None:
    """Make every fsync of a temporary file of `name` fail as on a full disk (ENOSPC)."""
    real = os.fsync

    def full(fd):
        if f".{name}." in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)

    monkeypatch.setattr(os, "fsync", full)


@pytest.fixture
def swept(tmp_path):
    """A folder whose --out holds an old train.csv and test.csv of a tiny sweep, whose jobs are in its cache."""
    r = boxpush(*SWEEP, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    for name in ("train.csv", "test.csv"):
        (tmp_path / "out" / name).write_text(f"old {name}\n")
    return tmp_path


def test_sweep_force_with_a_folder_as_second_file_keeps_the_old_set(swept):
    """sweep --force whose test.csv is a folder: one error line, exit 2, and the old train.csv is still there."""
    (swept / "out" / "test.csv").unlink()
    (swept / "out" / "test.csv").mkdir()
    r = boxpush(*SWEEP, "--force", cwd=swept)
    errors = [line for line in r.stderr.splitlines() if "error" in line]
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(errors) == 1, r.stderr
    assert "Is a directory" in errors[0] and "test.csv" in errors[0]
    assert (swept / "out" / "train.csv").read_text() == "old train.csv\n"
    assert sorted(p.name for p in (swept / "out").iterdir()) == ["test.csv", "train.csv"]


def test_sweep_force_on_a_full_disk_keeps_the_old_set(swept, monkeypatch, capsys):
    """sweep --force whose writes fail (no space left): one error line, exit 2, both old files as they were and
    no temporary left; then, with space again, both new files."""
    monkeypatch.chdir(swept)
    real = os.fsync
    fill_the_disk_for("test.csv", monkeypatch)
    assert cli.main([*SWEEP, "--force"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1 and "No space left on device" in err[0]
    names = sorted(p.name for p in (swept / "out").iterdir())
    assert names == ["test.csv", "train.csv"]
    assert [(swept / "out" / n).read_text() for n in names] == ["old test.csv\n", "old train.csv\n"]
    monkeypatch.setattr(os, "fsync", real)
    assert cli.main([*SWEEP, "--force"]) == 0
    assert all(not (swept / "out" / n).read_text().startswith("old") for n in names)


@pytest.fixture
def judged(monkeypatch):
    """`verdict` (rules v2) over stand-ins for the multiverse, the confirmatory study and their judging: it
    prints and writes a one-row co-primary table and dashboard, in seconds."""
    import pandas as pd

    from boxpush.figures import verdict as FV
    from boxpush.judge import tables as T
    from boxpush.study import confirmatory
    from boxpush.study import multiverse as M

    rounds = pd.DataFrame({"seed": [0, 1], "map": ["a", "b"]})
    monkeypatch.setattr(M, "cached_decisions", lambda scale, decisions=None, **kw: [M.BASELINE])
    monkeypatch.setattr(M, "run_multiverse", lambda *a, **kw: rounds)
    monkeypatch.setattr(confirmatory, "missing", lambda scale: [])
    monkeypatch.setattr(confirmatory, "run", lambda *a, **kw: rounds)
    monkeypatch.setattr(T, "coprimary", lambda test, max_steps: pd.DataFrame({"label": ["C1"], "effect": [0.5],
                                                                             "test": ["learning on"]}))
    monkeypatch.setattr(T, "dashboard", lambda *a, **kw: pd.DataFrame({"decision": [M.BASELINE], "worlds": [1]}))
    monkeypatch.setattr(T, "outcome_counts", lambda board: board)
    monkeypatch.setattr(FV, "coprimary_table", lambda table, test: table.assign(**{"test rounds": 2}))
    return ["verdict", "--scale", "quick", "--force", "--out"]


def test_verdict_force_with_a_folder_as_second_file_keeps_the_old_set(tmp_path, judged, capsys):
    """verdict --force whose dashboard.csv is a folder: one error line, exit 2, the old coprimary.csv kept."""
    (tmp_path / "coprimary.csv").write_text("old coprimary.csv\n")
    (tmp_path / "dashboard.csv").mkdir()
    assert cli.main([*judged, str(tmp_path)]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(err) == 1 and "Is a directory" in err[0] and "dashboard.csv" in err[0]
    assert (tmp_path / "coprimary.csv").read_text() == "old coprimary.csv\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["coprimary.csv", "dashboard.csv"]


def test_verdict_force_on_a_full_disk_keeps_the_old_set(tmp_path, judged, monkeypatch, capsys):
    """verdict --force whose second write fails (no space left): exit 2, both old files as they were, no
    temporary; with space again, both new."""
    names = ["coprimary.csv", "dashboard.csv"]
    for name in names:
        (tmp_path / name).write_text(f"old {name}\n")
    real = os.fsync
    fill_the_disk_for("dashboard.csv", monkeypatch)
    assert cli.main([*judged, str(tmp_path)]) == 2
    assert "No space left on device" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == names
    assert [(tmp_path / n).read_text() for n in names] == [f"old {n}\n" for n in names]
    monkeypatch.setattr(os, "fsync", real)
    assert cli.main([*judged, str(tmp_path)]) == 0
    assert [(tmp_path / n).read_text().splitlines()[0] for n in names] == ["label,effect,test", "decision,worlds"]
