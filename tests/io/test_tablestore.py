"""Tests of boxpush.io.tablestore: trained tables kept outside git, found by key."""

import os
import subprocess
import sys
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


def test_a_run_of_the_tests_tools_writes_nothing_into_home(tmp_path):
    """With HOME an empty folder, what the suite runs (a training, a figure saved, a notebook kernel) writes
    nothing there: matplotlib, IPython and Jupyter keep their caches where tests/conftest.py points them."""
    from tests.conftest import HOME_CACHES

    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith("XDG_")} | {"HOME": str(home)}
    assert all(name in env for name in HOME_CACHES)
    script = """if True:
        import sys, nbformat, nbclient
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from boxpush.cli.app import main
        main(["train", "--algo", "single", "--rounds", "2", "--max-steps", "50", "--out", sys.argv[1] + "/run"],
             prog="train")
        plt.plot([0, 1]); plt.savefig(sys.argv[1] + "/f.png")
        nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("import matplotlib.pyplot as plt; 1 + 1")])
        nbclient.NotebookClient(nb, kernel_name="python3").execute()
    """
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path)], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / "f.png").exists()
    assert sorted(str(p.relative_to(home)) for p in home.rglob("*")) == []


def test_a_corrupt_stored_table_is_not_used(tmp_path):
    """A damaged file under a key reads as missing (so it is recomputed), never as tables."""
    store = T.TableStore(tmp_path)
    store.path("ab" * 12).write_bytes(b"not an npz")
    assert store.has("ab" * 12) and store.get("ab" * 12) is None
