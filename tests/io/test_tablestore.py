"""Tests of boxpush.io.tablestore: trained tables kept outside git, found by key."""

from pathlib import Path

from boxpush.io import tablestore as T


def test_tables_store_location_comes_from_the_environment(tmp_path, monkeypatch):
    """$BOXPUSH_TABLES names the store; without it the store is under ~/.cache/boxpush."""
    monkeypatch.setenv(T.TABLES_ENV, str(tmp_path))
    assert T.TableStore().folder == tmp_path
    monkeypatch.delenv(T.TABLES_ENV)
    assert T.tables_dir().parts[-3:] == (".cache", "boxpush", "tables")


def test_the_tests_keep_their_tables_out_of_the_home_folder():
    """The test session's store is $BOXPUSH_TABLES (tests/conftest.py or `make test`), never ~/.cache/boxpush."""
    from tests.conftest import TABLES_ENV

    assert TABLES_ENV == T.TABLES_ENV
    assert not T.tables_dir().is_relative_to(Path.home() / ".cache")


def test_a_corrupt_stored_table_is_not_used(tmp_path):
    """A damaged file under a key reads as missing (so it is recomputed), never as tables."""
    store = T.TableStore(tmp_path)
    store.path("ab" * 12).write_bytes(b"not an npz")
    assert store.has("ab" * 12) and store.get("ab" * 12) is None
