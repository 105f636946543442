"""Tests of boxpush.io.archives: atomic writes and checked .npz archives."""

import errno
import json
import os
import zipfile
from pathlib import Path

import numpy as np
import pytest

import boxpush.io.archives as archives
from boxpush.io.archives import FileFormatError, read_npz, write_npz
from boxpush.io.runfolder import Staging

ARRAYS = {"a": np.arange(6, dtype=np.int64).reshape(2, 3), "b": np.linspace(0, 1, 5)}


def test_interrupt_during_write_keeps_the_old_file(tmp_path, monkeypatch):
    """Even a KeyboardInterrupt inside atomic_write leaves the old content under the name."""
    path = tmp_path / "a.json"
    archives.write_json(path, {"v": 1})
    with pytest.raises(KeyboardInterrupt), archives.atomic_write(path, "w") as f:
        f.write('{"v": 2')
        raise KeyboardInterrupt
    assert json.loads(path.read_text()) == {"v": 1} and [p.name for p in tmp_path.iterdir()] == ["a.json"]


@pytest.mark.parametrize("compression", [zipfile.ZIP_DEFLATED, zipfile.ZIP_LZMA])
def test_archives_round_trip_bit_for_bit_and_deterministically(tmp_path, compression):
    """Arrays and metadata read back as written, under either compression; the same input gives the same bytes."""
    one, two = tmp_path / "one.npz", tmp_path / "two.npz"
    for path in (one, two):
        write_npz(path, ARRAYS, {"format": "test-format", "format_version": 1}, compression)
    meta, got = read_npz(one, "test-format", "test archive")
    assert meta["format"] == "test-format" and set(got) == set(ARRAYS)
    assert all(got[k].dtype == v.dtype and got[k].tobytes() == v.tobytes() for k, v in ARRAYS.items())
    assert one.read_bytes() == two.read_bytes()
    assert np.load(one)["b"].tolist() == ARRAYS["b"].tolist()  # numpy reads it as any .npz


def test_archives_of_another_format_or_with_a_changed_array_are_refused(tmp_path):
    """A foreign format name, or an array whose bytes no longer match its checksum, is refused by name."""
    path = tmp_path / "x.npz"
    write_npz(path, ARRAYS, {"format": "test-format", "format_version": 1})
    with pytest.raises(FileFormatError, match="expected 'other'"):
        read_npz(path, "other", "test archive")
    meta, _ = read_npz(path, "test-format", "test archive")
    meta.pop("arrays")
    write_npz(path, {**ARRAYS, "b": ARRAYS["b"] + 1}, meta)  # new arrays, old checksums grafted back below
    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    good = tmp_path / "good.npz"
    write_npz(good, ARRAYS, {"format": "test-format", "format_version": 1})
    with zipfile.ZipFile(good) as z:
        members["metadata.npy"] = z.read("metadata.npy")
    with zipfile.ZipFile(path, "w") as z:
        for n, data in members.items():
            z.writestr(n, data)
    with pytest.raises(FileFormatError, match=str(path)):
        read_npz(path, "test-format", "test archive")


def test_write_atomically_replaces_the_file_only_when_the_writer_succeeds(tmp_path):
    """The one atomic writer for name-taking writers (figures): the old file stays on error, no temporary is
    left, and the new one lands whole with the usual mode."""
    import os

    def failing(tmp):
        Path(tmp).write_bytes(b"half")
        raise RuntimeError("writer failed")

    path = tmp_path / "figure.png"
    path.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        archives.write_atomically(path, failing)
    assert path.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["figure.png"]
    assert archives.write_atomically(path, lambda tmp: Path(tmp).write_bytes(b"new")) == path
    assert path.read_bytes() == b"new" and [p.name for p in tmp_path.iterdir()] == ["figure.png"]
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_public_helpers_name_errors_and_lists_in_one_line():
    """error_text and name_list, shared by the file formats, say a failure and a set of names in one line."""
    assert archives.error_text(ValueError("bad\n  value")) == "ValueError: bad value"
    assert archives.error_text(KeyError()) == "KeyError"
    assert archives.name_list({"b", "a"}) == "a, b" and archives.name_list(()) == "nothing"
    assert archives.package_version() == __import__("boxpush").__version__


def test_a_stop_inside_a_write_waits_for_the_file_to_be_complete(tmp_path):
    """A SIGINT whose handler defers (`defer_stop`) inside `atomic_write` is raised again only after the rename."""
    import signal

    from boxpush.io.archives import atomic_write
    from boxpush.io.stops import defer_stop

    seen = []

    def handler(signum, frame):
        if not defer_stop(signum):
            seen.append((signum, (tmp_path / "f.txt").read_text()))

    old = signal.signal(signal.SIGINT, handler)
    try:
        with atomic_write(tmp_path / "f.txt", "w") as f:
            f.write("first half ")
            signal.raise_signal(signal.SIGINT)  # blocked in this thread: waits for the block's end
            f.write("second half")
        for _ in range(100):  # the Python handler runs at the next bytecode boundary
            if seen:
                break
    finally:
        signal.signal(signal.SIGINT, old)
    assert seen == [(signal.SIGINT, "first half second half")]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


def test_write_together_with_a_folder_as_second_target_leaves_the_old_set(tmp_path):
    """A rename that fails (the second target is a folder) puts the first file back: old set, no temporary."""
    first, second = tmp_path / "a.csv", tmp_path / "b.csv"
    first.write_text("old a\n")
    second.mkdir()
    with pytest.raises(IsADirectoryError):
        archives.write_together([(first, "new a\n"), (second, "new b\n")])
    assert first.read_text() == "old a\n" and second.is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.csv"]


def test_write_together_on_a_full_disk_leaves_the_old_set(tmp_path, monkeypatch):
    """A write that fails (no space left on the second file) touches no old file and leaves no temporary."""
    files = [(tmp_path / "a.csv", "new a\n"), (tmp_path / "b.csv", "new b\n")]
    for path, _ in files:
        path.write_text(f"old {path.name}\n")
    calls = []

    def full(fd):
        calls.append(fd)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(OSError, match="No space left"):
        archives.write_together(files)
    assert [p.read_text() for p, _ in files] == ["old a.csv\n", "old b.csv\n"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.csv"]


def test_a_staged_swap_that_fails_midway_puts_the_first_files_back(tmp_path):
    """--force's swap (`Staging.swap_in`) whose second target is a folder leaves the old first file in place."""
    staging = Staging(tmp_path)
    work = staging.fresh()
    (tmp_path / "tables.npz").write_text("old tables")
    (tmp_path / "log.csv").mkdir()
    for name in ("tables.npz", "log.csv"):
        (work / name).write_text(f"new {name}")
    with pytest.raises(IsADirectoryError):
        staging.swap_in(["tables.npz", "log.csv"], stale=())
    assert (tmp_path / "tables.npz").read_text() == "old tables" and (tmp_path / "log.csv").is_dir()
