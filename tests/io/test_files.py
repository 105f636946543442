"""Tests of boxpush.io.files: tables, logs and checkpoints round-trip and bad files are refused."""

import json

import numpy as np
import pandas as pd
import pytest

import boxpush.io.files as bf
import boxpush.io.logs as bl
from boxpush import Config, ConfigError, Tables, Trainer, train
from boxpush.io.files import FileFormatError

SMALL = Config(max_steps=30, sync_rounds=2)


@pytest.fixture(scope="module")
def trained():
    """Trained tables and logs of both algos, two seeds each."""
    return {algo: train(algo, [0, 1], 3, SMALL) for algo in ("single", "team")}


@pytest.fixture
def single_file(tmp_path, trained):
    path = tmp_path / "tables.npz"
    bf.save_tables(path, trained["single"].tables)
    return path


def assert_same_tables(a: Tables, b: Tables):
    assert a.algo == b.algo and a.seeds == b.seeds and a.config == b.config
    assert set(a.arrays) == set(b.arrays)
    for name in a.arrays:
        x, y = a.arrays[name], b.arrays[name]
        assert x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()


def refused(path, load=bf.load_tables, match=None) -> str:
    """The message of the FileFormatError that loading `path` raises; it must name the file."""
    with pytest.raises(FileFormatError) as e:
        load(path)
    msg = str(e.value)
    assert str(path) in msg and "\n" not in msg
    if match:
        assert match in msg
    return msg


# --------------------------------------------------------------------------- tables


@pytest.mark.parametrize("algo", ["single", "team"])
def test_tables_round_trip_bit_for_bit(tmp_path, trained, algo):
    """save_tables then load_tables gives the same arrays, dtypes, config, seeds and algo."""
    path = tmp_path / "t.npz"
    bf.save_tables(path, trained[algo].tables)
    assert_same_tables(bf.load_tables(path, algo=algo), trained[algo].tables)


def test_zero_tables_round_trip_and_files_are_deterministic(tmp_path):
    """Tables.zeros round-trips, and the same tables always give the same bytes."""
    z = Tables.zeros("single", k=2)
    bf.save_tables(tmp_path / "a.npz", z)
    bf.save_tables(tmp_path / "b.npz", z)
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    assert_same_tables(bf.load_tables(tmp_path / "a.npz"), z)


def test_metadata_is_plain_json_readable_without_pickle(single_file):
    """The archive's metadata entry is a JSON string with format, version, algo, seeds, config."""
    with np.load(single_file, allow_pickle=False) as npz:
        meta = json.loads(str(npz["metadata"][()]))
    assert meta["format"] == "boxpush-tables" and meta["format_version"] == 1
    assert meta["boxpush_version"] and meta["algo"] == "single" and meta["seeds"] == [0, 1]
    assert Config.from_dict(meta["config"]) == SMALL.replace(algorithm="single", rounds=3)  # the rounds run
    assert meta["arrays"]["q"]["shape"] == [2, 3, 8192, 6] and meta["arrays"]["q"]["dtype"] == "<f8"


def test_truncated_tables_are_refused(tmp_path, single_file):
    """A file cut anywhere raises FileFormatError naming the file."""
    data = single_file.read_bytes()
    cut = tmp_path / "cut.npz"
    for n in (0, 1, 4, 30, 200, len(data) // 3, len(data) // 2, len(data) - 30, len(data) - 1):
        cut.write_bytes(data[:n])
        refused(cut)


def test_flipped_bytes_never_load_as_different_tables(tmp_path, single_file, trained):
    """A flipped byte anywhere is refused, or (in bytes nothing reads) loads the very same tables."""
    data = single_file.read_bytes()
    bad = tmp_path / "bad.npz"
    n_refused = 0
    for pos in np.linspace(0, len(data) - 1, 60).astype(int):
        flipped = bytearray(data)
        flipped[pos] ^= 0xFF
        bad.write_bytes(bytes(flipped))
        try:
            t = bf.load_tables(bad)
        except FileFormatError as e:
            assert str(bad) in str(e)
            n_refused += 1
        else:
            assert_same_tables(t, trained["single"].tables)
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0x01  # inside the compressed Q table
    bad.write_bytes(bytes(flipped))
    refused(bad)
    assert n_refused > 40


def test_foreign_files_are_refused(tmp_path, single_file):
    """Another npz, a bare .npy, a text file, an empty file, a folder or no file at all is refused."""
    other = tmp_path / "other.npz"
    np.savez(other, a=np.arange(3), b=np.zeros(2))
    assert "no metadata" in refused(other)
    npy = tmp_path / "q.npy"
    np.save(npy, np.zeros(3))
    refused(npy, match="not an .npz")
    text = tmp_path / "notes.txt"
    text.write_text("hello\n")
    refused(text, match="not an .npz")
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    refused(empty, match="empty")
    refused(tmp_path, match="folder")
    refused(tmp_path / "missing.npz", match="no such file")
    log = tmp_path / "log.csv"
    bl.save_log(log, pd.DataFrame({"x": [1]}))
    refused(log)


def test_pickled_arrays_are_never_unpickled(tmp_path):
    """An npz holding an object array is refused; nothing in it is unpickled."""
    path = tmp_path / "evil.npz"
    np.savez(path, metadata=np.array(json.dumps({"format": "boxpush-tables"})), q=np.array([{"a": 1}], dtype=object))
    refused(path)


def write_tables(path, algo, arrays, **meta_changes):
    """A tables file with these arrays and metadata edited, checksums made to match."""
    config = SMALL.replace(algorithm=algo)
    meta = {"format": "boxpush-tables", "format_version": 1, "boxpush_version": "0", "algo": algo,
            "seeds": [0], "config": config.to_dict()} | meta_changes
    bf.write_npz(path, arrays, meta)
    return path


def test_mismatched_tables_are_refused(tmp_path, trained):
    """Wrong shape, dtype, algo, array set, config or a newer format version is refused by name."""
    t = trained["single"].tables.select(0)
    q, tau = t.q, t.tau
    p = tmp_path / "m.npz"
    refused(write_tables(p, "single", {"q": q[:, :, :, :5], "tau": tau}), match="shape")
    refused(write_tables(p, "single", {"q": q.astype(np.float32), "tau": tau}), match="float64")
    refused(write_tables(p, "team", {"q": q, "tau": tau}))  # single arrays labelled team
    refused(write_tables(p, "single", {"q": q}), match="tau")
    refused(write_tables(p, "single", {"q": q, "tau": tau}, seeds=[0, 1, 2]), match="seeds")
    refused(write_tables(p, "single", {"q": q, "tau": tau}, format_version=2), match="newer")
    refused(write_tables(p, "single", {"q": q, "tau": tau}, format="boxpush-checkpoint"), match="format")
    bad_config = SMALL.to_dict() | {"beta": 7}
    refused(write_tables(p, "single", {"q": q, "tau": tau}, config=bad_config), match="config")
    write_tables(p, "single", {"q": q, "tau": tau})
    bf.load_tables(p)
    refused(p, load=lambda path: bf.load_tables(path, algo="team"), match="expected 'team'")


def test_save_refuses_inconsistent_tables(tmp_path, trained):
    """save_tables raises ValueError for arrays that do not fit the algo, and writes nothing."""
    t = trained["single"].tables
    import dataclasses

    with pytest.raises(ValueError, match="expected"):
        bf.save_tables(tmp_path / "x.npz", dataclasses.replace(t, arrays=t.arrays | {"q": t.q[:, :2]}))
    assert not list(tmp_path.iterdir())


# --------------------------------------------------------------------------- atomic writes


def test_failed_write_leaves_the_old_file_intact(tmp_path, monkeypatch, trained, single_file):
    """A write that fails mid-way keeps the old file whole and leaves no temporary file."""
    before = single_file.read_bytes()
    real = np.lib.format.write_array

    def half_then_fail(fp, array, *a, **kw):
        if array.size > 1000:
            fp.write(b"\0" * 4096)
            raise OSError("disk full (simulated)")
        return real(fp, array, *a, **kw)

    monkeypatch.setattr(np.lib.format, "write_array", half_then_fail)
    with pytest.raises(OSError, match="simulated"):
        bf.save_tables(single_file, trained["team"].tables)
    monkeypatch.undo()
    assert single_file.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["tables.npz"]

    def no_sync(fd):
        raise OSError("fsync failed (simulated)")

    log = tmp_path / "log.csv"
    bl.save_log(log, trained["single"].log)
    old_log = log.read_bytes()
    monkeypatch.setattr(bf.os, "fsync", no_sync)
    with pytest.raises(OSError, match="simulated"):
        bl.save_log(log, trained["team"].log)
    with pytest.raises(OSError, match="simulated"):
        bf.save_tables(single_file, trained["team"].tables)
    assert log.read_bytes() == old_log and single_file.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.csv", "log.csv.json", "tables.npz"]


# --------------------------------------------------------------------------- logs


def test_log_round_trips_bit_for_bit_with_metadata(tmp_path, trained):
    """save_log/load_log keep columns, dtypes and every float bit; the header keeps config and seeds."""
    rng = np.random.default_rng(0)
    log = trained["team"].log.copy()
    log["return"] = rng.standard_normal(len(log)) * 10.0 ** rng.integers(-300, 300, len(log))
    log.loc[0, "return"] = -0.0
    path = tmp_path / "log.csv"
    bl.save_log(path, log, config=SMALL, seeds=[0, 1], info={"note": "x"})
    back = bl.load_log(path)
    assert list(back.columns) == list(log.columns) and (back.dtypes == log.dtypes).all()
    for c in log.columns:
        assert back[c].to_numpy().tobytes() == log[c].to_numpy().tobytes()
    meta = bl.read_log_metadata(path)
    assert meta["seeds"] == [0, 1] and Config.from_dict(meta["config"]) == SMALL and meta["info"] == {"note": "x"}
    plain = pd.read_csv(path)  # plain pandas, no options: header on line 1, the metadata beside it
    assert list(plain.columns) == list(log.columns) and plain.shape == log.shape
    assert (plain["steps"] == log["steps"]).all() and (tmp_path / "log.csv.json").exists()
    empty = log.iloc[:0]
    bl.save_log(path, empty)
    assert bl.load_log(path).dtypes.equals(empty.dtypes) and len(bl.load_log(path)) == 0


def test_damaged_logs_are_refused(tmp_path, trained):
    """A cut, edited, header-less or foreign CSV is refused with a message naming the file."""
    path = tmp_path / "log.csv"
    bl.save_log(path, trained["single"].log)
    text = path.read_text()
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    refused(bad, bl.load_log, "metadata file bad.csv.json is missing")
    (tmp_path / "bad.csv.json").write_bytes((tmp_path / "log.csv.json").read_bytes())
    bad.write_text(text[: len(text) - 10])
    refused(bad, bl.load_log, "checksum")
    bad.write_text(text.replace(",30,", ",31,", 1))
    refused(bad, bl.load_log, "checksum")
    bad.write_text(text.split("\n", 1)[1])
    refused(bad, bl.load_log, "checksum")
    (tmp_path / "bad.csv.json").write_text("{not json")
    refused(bad, bl.load_log, "not readable JSON")
    bad.write_bytes(b"\xff\xfe\x00garbage")
    refused(bad, bl.load_log)
    refused(tmp_path / "nope.csv", bl.load_log, "no such file")


def test_old_logs_with_a_json_first_line_stay_readable_and_convert(tmp_path, trained):
    """A format-1 log ('# {json}' first line) loads as before; convert_log rewrites it as plain CSV + sidecar."""
    import hashlib

    log = trained["single"].log
    body = bl.log_body(log)
    meta = {"format": "boxpush-log", "format_version": 1, "boxpush_version": "0.1.0", "config": SMALL.to_dict(),
            "seeds": [0, 1], "info": {}, "columns": [[c, log[c].dtype.str] for c in log.columns],
            "rows": len(log), "sha256": hashlib.sha256(body.encode()).hexdigest()}
    old = tmp_path / "log.csv"
    old.write_text("# " + json.dumps(meta, sort_keys=True) + "\n" + body)
    assert bl.load_log(old).equals(log) and bl.read_log_metadata(old)["format_version"] == 1
    bl.convert_log(old)
    assert not old.read_text().startswith("#") and pd.read_csv(old).shape == log.shape
    assert bl.load_log(old).equals(log) and bl.read_log_metadata(old)["format_version"] == bl.LOG_VERSION
    assert bl.read_log_metadata(old)["seeds"] == [0, 1]


# --------------------------------------------------------------------------- checkpoints


@pytest.mark.parametrize("algo", ["single", "team"])
def test_checkpoint_resumes_bit_identical_to_an_unbroken_run(tmp_path, algo):
    """A Trainer rebuilt from its checkpoint ends with the same tables and log as one never stopped."""
    full = train(algo, [4, 9], 5, SMALL)
    first = Trainer(algo, [4, 9], 5, SMALL)
    first.run_chunk()
    bf.save_checkpoint(tmp_path, first)
    state = bf.load_checkpoint(tmp_path)
    assert state["rounds_done"] == 2 and state["trainer"]["seeds"] == (4, 9)
    assert state["trainer"]["config"] == first.config and state["trainer"]["rounds"] == 5
    again = bf.trainer_from_checkpoint(tmp_path).run()
    assert again.tables.q.tobytes() == full.tables.q.tobytes()
    pd.testing.assert_frame_equal(again.log, full.log, check_exact=True)


def test_checkpoint_at_round_zero_resumes_like_a_fresh_run(tmp_path):
    """A checkpoint taken before any round (empty log) resumes into the same run."""
    bf.save_checkpoint(tmp_path, Trainer("single", [2], 3, SMALL))
    again = bf.trainer_from_checkpoint(tmp_path).run()
    full = train("single", [2], 3, SMALL)
    assert again.tables.q.tobytes() == full.tables.q.tobytes()
    pd.testing.assert_frame_equal(again.log, full.log, check_exact=True)


def test_damaged_or_inconsistent_checkpoints_are_refused(tmp_path, single_file):
    """A cut checkpoint, tables passed as a checkpoint, or a missing one raise FileFormatError."""
    tr = Trainer("single", [1, 2], 4, SMALL)
    tr.run_chunk()
    path = bf.save_checkpoint(tmp_path, tr)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    refused(path, lambda p: bf.load_checkpoint(p.parent))
    path.write_bytes(single_file.read_bytes())
    refused(path, lambda p: bf.load_checkpoint(p.parent), "format")
    path.unlink()
    refused(path, lambda p: bf.load_checkpoint(p.parent), "no such file")


def test_load_config_names_the_file(tmp_path):
    """load_config reads a subset of Config fields and refuses bad files with ConfigError naming them."""
    p = tmp_path / "c.json"
    p.write_text('{"max_steps": 77, "arena_size": [900, 600]}')
    assert bf.load_config(p) == Config(max_steps=77, arena_size=(900.0, 600.0))
    for text in ("", "[1, 2]", '{"nope": 1}', '{"beta": 3}', '{"arena_size": 5}'):
        p.write_text(text)
        with pytest.raises(ConfigError, match=str(p)):
            bf.load_config(p)
    with pytest.raises(ConfigError, match="no such"):
        bf.load_config(tmp_path / "missing.json")
