"""Tests of boxpush.study.pretrained: `pretrained` returns a training's shipped tables only when the file is
that training's (label, learner, seeds, config, log), every decision the docs name loads, and `ship` writes
exactly the shipped files."""

import re
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from boxpush.io.archives import FileFormatError
from boxpush.io.cache import ResultCache
from boxpush.io.shipped import PRETRAINED_DIR, file_name, save_sparse
from boxpush.study import confirmatory
from boxpush.study.pretrained import pretrained, ship, training_identity
from boxpush.study.sweep import TRAIN_LOG, record_training
from boxpush.training import Tables

DOCS = Path(__file__).resolve().parents[2] / "docs" / "usage.md"


def quick_tables(label):
    """Untrained tables of the quick-scale training `label`: its learner, seeds and config."""
    job = confirmatory.training_job(label, "quick")
    return Tables.zeros(job.algo, job.config().replace(rounds=job.rounds), len(job.seeds))


@pytest.fixture
def quick_cache(tmp_path):
    """A results cache holding a (synthetic, valid) training log of the quick-scale single-agent Q training:
    every round failed at the step cap, the box 100 units from the goal."""
    job = confirmatory.training_job("single", "quick")
    seeds = np.repeat(np.asarray(job.seeds, np.int64), job.rounds)
    log = pd.DataFrame({"seed": seeds, "round": np.tile(np.arange(job.rounds, dtype=np.int64), len(job.seeds)),
                        "steps": np.full(len(seeds), job.config().max_steps, np.int64),
                        "success": np.zeros(len(seeds), bool), "return": np.zeros(len(seeds)),
                        "final_distance": np.full(len(seeds), 100.0)}).astype(TRAIN_LOG)
    cache = ResultCache(tmp_path / "cache")
    record_training(cache, job, None, log)
    return cache


def test_pretrained_names_the_trainings_it_knows_and_the_missing_file(tmp_path):
    """An unknown decision ("R2 3x" too: not shipped) lists the known ones; a missing file is named."""
    for decision in ("R9", "R2 3x"):
        with pytest.raises(ValueError, match=r"no pretrained 'team' tables for .*choose one of .*'R3'"):
            pretrained("team", decision, folder=tmp_path)
    with pytest.raises(FileFormatError, match="R3.npz: no such file"):
        pretrained("team", "R3", folder=tmp_path)


@pytest.mark.parametrize(("source", "algo", "asked", "message"), [
    ("R1", "team", "R3", "holds the tables of team 'R1', not of team 'R3'"),
    ("R3", "single", "single", "holds the tables of team 'R3', not of single 'single'"),
])
def test_a_shipped_file_under_another_trainings_name_is_refused(tmp_path, source, algo, asked, message):
    """R1's file under R3's name, and Team Q's under single-agent Q's, are refused naming the mismatch."""
    shutil.copy(PRETRAINED_DIR / file_name(source), tmp_path / file_name(asked))
    with pytest.raises(FileFormatError, match=f"{file_name(asked)}: {message}"):
        pretrained(algo, asked, folder=tmp_path)


def test_every_decision_the_docs_name_loads_as_the_training_it_names():
    """Each decision usage.md names for `pretrained` loads, checked against its training and its cached log."""
    text = DOCS.read_text(encoding="utf-8")
    paragraph = text[text.index("`boxpush.pretrained(algo, decision)`"):].split("\n\n")[0]
    named = set(re.findall(r'"([^"]+)"', paragraph)) - {"baseline"}
    assert {"single", "R1", "R2", "R3"} <= named
    assert named == {f.stem.replace("-", " ") for f in PRETRAINED_DIR.glob("*.npz")}
    for label in sorted(named):
        want = training_identity(label)
        assert want["log_sha256"] is not None  # the log it came from is at hand: checked
        tables = pretrained(want["algo"], label)
        assert (tables.algo, tables.seeds, tables.config) == (want["algo"], want["seeds"], want["config"])
    assert pretrained("team").config.glie_power == 1 / 3


def test_ship_writes_exactly_the_shipped_file_from_its_tables(tmp_path):
    """A shipped file is byte for byte what `ship` writes of its tables, identity included."""
    tables = pretrained("team", "R3")
    out = ship("R3", tables, tmp_path)
    assert out.read_bytes() == (PRETRAINED_DIR / "R3.npz").read_bytes()


def test_ship_refuses_tables_of_another_training_or_without_their_log(tmp_path, quick_cache):
    """`ship` writes a training's own tables only, with its log in the cache; `pretrained` reads them back."""
    with pytest.raises(ValueError, match="these team tables .* are not those of the training 'single'"):
        ship("single", quick_tables("R1"), tmp_path, scale="quick", cache=quick_cache)
    with pytest.raises(ValueError, match="training log of 'R1' is not in the results cache"):
        ship("R1", quick_tables("R1"), tmp_path, scale="quick", cache=ResultCache(tmp_path / "empty"))
    ship("single", quick_tables("single"), tmp_path, scale="quick", cache=quick_cache)
    assert pretrained("single", folder=tmp_path, scale="quick", cache=quick_cache).seeds == (0, 1, 2)


def test_a_file_trained_from_another_log_is_refused(tmp_path, quick_cache):
    """A file recording another log than the cached one is refused; with no log cached it cannot be checked."""
    save_sparse(tmp_path / "single.npz", quick_tables("single"), decision="single", log_sha256="cd" * 32)
    with pytest.raises(FileFormatError, match="single.npz: single 'single' was trained from another log"):
        pretrained("single", folder=tmp_path, scale="quick", cache=quick_cache)
    unchecked = pretrained("single", folder=tmp_path, scale="quick", cache=ResultCache(tmp_path / "empty"))
    assert unchecked.seeds == (0, 1, 2)


def test_a_file_with_another_config_is_refused_naming_the_fields(tmp_path):
    """R1's config under R3's label and name is refused naming the differing fields."""
    r1 = quick_tables("R1")
    save_sparse(tmp_path / "R3.npz", r1, decision="R3", log_sha256="cd" * 32)
    with pytest.raises(FileFormatError, match=r"R3.npz: team 'R3' was trained with another config .*team_exploration"):
        pretrained("team", "R3", folder=tmp_path, scale="quick", cache=ResultCache(tmp_path / "empty"))


def test_demo_with_a_mislabelled_file_exits_2_in_one_line(tmp_path, monkeypatch, capsys):
    """`demo` on Team Q's file under single-agent Q's name prints one line naming it and exits 2."""
    import boxpush.study.pretrained as module
    from boxpush.cli.app import main

    shutil.copy(PRETRAINED_DIR / "R3.npz", tmp_path / "single.npz")
    monkeypatch.setattr(module, "PRETRAINED_DIR", tmp_path)
    assert main(["demo", "--out", str(tmp_path / "demo.gif")], prog="boxpush") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "single.npz: holds the tables of team 'R3', not of single 'single'" in err[-1]
    assert not any("Traceback" in line for line in err) and not (tmp_path / "demo.gif").exists()
