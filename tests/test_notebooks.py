"""Tests of the companion notebooks as files: pairing, parameters, outputs fit to commit.

Executing them is nbval's job (`make test`: ``BOXPUSH_SCALE=quick pytest --nbval-lax
notebooks``); these tests only read the files, so they are fast.
"""

import json
import re
from pathlib import Path

import pytest

jupytext = pytest.importorskip("jupytext")  # the `notebooks` extra
nbformat = pytest.importorskip("nbformat")

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
SOURCES = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))
ROOT = NOTEBOOKS.parent


def cells(nb, kind):
    """Sources of the cells of one kind, papermill's injected cell aside."""
    return [c.source.strip() for c in nb.cells
            if c.cell_type == kind and "injected-parameters" not in c.metadata.get("tags", [])]


def test_there_are_ten_notebooks_each_with_its_ipynb():
    """notebooks/ holds the ten NN_*.py sources, and every source has an .ipynb twin and vice versa."""
    assert len(SOURCES) == 10
    assert {p.stem for p in SOURCES} == {p.stem for p in NOTEBOOKS.glob("[0-9][0-9]_*.ipynb")}


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_py_and_ipynb_agree_in_code(source):
    """The code cells of the .py source and of its paired .ipynb are the same, in order."""
    text = jupytext.read(source)
    stored = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
    assert cells(text, "code") == cells(stored, "code"), (
        f"{source.name} and its .ipynb differ in code: rerun `make reproduce` (or, for a change that "
        f"cannot alter outputs, `jupytext --update --to ipynb notebooks/{source.name}`)")


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_py_and_ipynb_agree_in_text(source):
    """The markdown cells of the .py source and of its .ipynb are the same (the HTML site shows the .ipynb)."""
    text = jupytext.read(source)
    stored = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
    assert cells(text, "markdown") == cells(stored, "markdown"), (
        f"run `jupytext --update --to ipynb notebooks/{source.name}` to copy the text into the .ipynb")


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_paired_as_ipynb_and_py_percent(source):
    """Both files carry the jupytext pairing ipynb,py:percent."""
    for nb in (jupytext.read(source), nbformat.read(source.with_suffix(".ipynb"), as_version=4)):
        assert nb.metadata["jupytext"]["formats"] == "ipynb,py:percent"


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_first_code_cell_is_the_papermill_parameters_cell(source):
    """The first code cell is tagged `parameters`, defines scale from BOXPUSH_SCALE and figures_dir."""
    nb = jupytext.read(source)
    first = next(c for c in nb.cells if c.cell_type == "code")
    assert "parameters" in first.metadata.get("tags", [])
    assert 'scale = os.environ.get("BOXPUSH_SCALE", "paper")' in first.source
    assert re.search(r"^figures_dir = None", first.source, re.M)
    assert "resolve_parameters(scale, figures_dir)" in "\n".join(cells(nb, "code"))


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_stored_notebook_ran_cleanly_and_is_fit_to_commit(source):
    """The stored .ipynb is executed, without errors, without papermill's injected cell or
    timings, and without absolute paths of this machine (tracebacks, warnings) in its outputs."""
    path = source.with_suffix(".ipynb")
    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in code), "not executed: run `make reproduce`"
    assert not [o for c in code for o in c.outputs if o.output_type == "error"]
    assert not [c for c in nb.cells if "injected-parameters" in c.metadata.get("tags", [])]
    assert "start_time" not in nb.metadata.get("papermill", {})
    raw = path.read_text(encoding="utf-8")
    for leak in (str(ROOT), "site-packages", "/home/", "/tmp/", "/root/"):
        assert leak not in raw, f"{path.name} contains {leak!r}"


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_checked_cells_print_only_text(source):
    """Cells whose output nbval compares (NBVAL_CHECK_OUTPUT) print text only: no figures, no stderr."""
    nb = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
    for c in nb.cells:
        if c.cell_type == "code" and "NBVAL_CHECK_OUTPUT" in c.source:
            for o in c.outputs:
                assert o.output_type == "stream" and o.name == "stdout", json.dumps(o)[:200]


def _nbtools():
    import importlib.util

    spec = importlib.util.spec_from_file_location("nbtools", NOTEBOOKS / "nbtools.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _write_notebook(path: Path, outputs: list, source: str = "print(1)") -> None:
    nb = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell(source)
    cell.outputs = [nbformat.from_dict(o) for o in outputs]
    cell.metadata["papermill"] = {"duration": 1.0}
    nb.cells = [nbformat.v4.new_markdown_cell("# t"), cell]
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)


def test_compare_finds_changed_outputs_and_figures_and_ignores_metadata(tmp_path):
    """nbtools.compare: equal outputs (metadata aside, the figures folder renamed) pass; another output,
    another figure's bytes, a figure drawn but not committed, or one committed but not drawn, are named."""
    compare = _nbtools().compare
    out = {"output_type": "stream", "name": "stdout", "text": "figures: ../figs\n"}
    _write_notebook(tmp_path / "kept" / "01_a.ipynb", [out])
    fresh_out = dict(out, text="figures: ../new/figs\n")
    _write_notebook(tmp_path / "new" / "01_a.ipynb", [fresh_out])
    for folder in ("figs", "new/figs"):
        (tmp_path / folder).mkdir(parents=True, exist_ok=True)
        (tmp_path / folder / "f.png").write_bytes(b"png")
    import os

    here = os.getcwd()
    os.chdir(tmp_path)  # the figures folder is named relative to notebooks/, as the notebooks print it
    (tmp_path / "notebooks").mkdir()
    try:
        assert compare("kept", "new", "figs", "new/figs") == []
        _write_notebook(tmp_path / "new" / "01_a.ipynb", [dict(out, text="figures: ../new/figs\nmore\n")])
        (tmp_path / "new" / "figs" / "f.png").write_bytes(b"other")
        (tmp_path / "new" / "figs" / "g.png").write_bytes(b"png")
        (tmp_path / "figs" / "h.png").write_bytes(b"png")
        problems = compare("kept", "new", "figs", "new/figs")
    finally:
        os.chdir(here)
    assert len(problems) == 4
    assert "cell 1" in problems[0] and "f.png: differs" in problems[1]
    assert "g.png: written by the notebooks but not committed" in problems[2] and "h.png: committed" in problems[3]


def test_compare_reads_a_cells_printing_whole_however_the_kernel_cut_it(tmp_path):
    """nbtools.compare: one printed text in one stream chunk equals the same text cut into two (how the
    kernel flushes is timing); other text, or the same on stderr, still differs."""
    compare = _nbtools().compare
    whole = [{"output_type": "stream", "name": "stdout", "text": "a\nb\n"}]
    cut = [{"output_type": "stream", "name": "stdout", "text": "a\n"},
           {"output_type": "stream", "name": "stdout", "text": "b\n"}]
    _write_notebook(tmp_path / "kept" / "01_a.ipynb", whole)
    for folder in ("figs", "new/figs"):
        (tmp_path / folder).mkdir(parents=True, exist_ok=True)
    import os

    here = os.getcwd()
    os.chdir(tmp_path)
    (tmp_path / "notebooks").mkdir()
    try:
        _write_notebook(tmp_path / "new" / "01_a.ipynb", cut)
        assert compare("kept", "new", "figs", "new/figs") == []
        _write_notebook(tmp_path / "new" / "01_a.ipynb", [cut[0], dict(cut[1], name="stderr")])
        assert len(compare("kept", "new", "figs", "new/figs")) == 1
    finally:
        os.chdir(here)


def test_make_test_checks_the_committed_outputs():
    """`make test` runs check-outputs, which executes the notebooks from the committed cache without computing."""
    makefile = (ROOT / "Makefile").read_text()
    def recipe(target):
        return makefile.split(f"\n{target}: ", 1)[1].split("\n\n", 1)[0]

    assert "test-beside" in recipe("test") and "test-outputs" in recipe("test-beside")
    assert "check-outputs" in recipe("test-outputs")
    assert "COMPANION_FLAGS=--cached-only" in makefile.split("\ncheck-outputs:", 1)[1].split("\n\n", 1)[0]


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_the_book_collapses_every_code_cell(source):
    """Every code cell carries MyST-NB's hide-input tag, in the jupytext source and in the stored notebook."""
    for nb in (jupytext.read(source), nbformat.read(source.with_suffix(".ipynb"), as_version=4)):
        untagged = [c.source[:60] for c in nb.cells
                    if c.cell_type == "code" and "hide-input" not in c.metadata.get("tags", [])]
        assert not untagged, f"{source.name}: code cells without hide-input: {untagged}"


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_the_book_shows_no_two_collapsed_cells_with_nothing_between(source):
    """In the book (cells tagged remove-cell left out), a code cell without output is followed by prose, not by
    another collapsed code cell; the parameters cell, which only papermill needs, is left out of the book."""
    nb = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
    first = nb.cells[[c.cell_type for c in nb.cells].index("code")]
    assert "remove-cell" in first.metadata.get("tags", []), f"{source.name}: the parameters cell is in the book"
    shown = [c for c in nb.cells if "remove-cell" not in c.metadata.get("tags", [])
             and "injected-parameters" not in c.metadata.get("tags", [])]
    bare = [a.source[:60] for a, b in zip(shown, shown[1:])
            if a.cell_type == b.cell_type == "code" and not a.get("outputs")]
    assert not bare, f"{source.name}: collapsed cells with nothing between them (merge them, or add prose): {bare}"
    assert not any("scale: paper; figures:" in "".join(o.get("text", "")) for c in shown
                   for o in c.get("outputs", [])), f"{source.name}: opens with the scale and figures folder"


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: p.stem)
def test_stored_tables_are_formatted_not_raw_dataframes(source):
    """No stored output is a raw pandas DataFrame (its index shown, numbers unrounded): tables go through
    figures.table, whose HTML carries the boxpush-table class."""
    nb = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
    for c in nb.cells:
        for o in c.get("outputs", []):
            html = "".join(o.get("data", {}).get("text/html", ""))
            assert 'class="dataframe"' not in html, f"{source.name}: a raw DataFrame in {c.source[:60]!r}"
            if "<table" in html:
                assert "boxpush-table" in html


def test_each_notebook_run_announces_its_place_and_eta(tmp_path, capsys):
    """nbtools says which notebook of how many starts, with an ETA: its last run's time once one is recorded."""
    nbtools = _nbtools()
    record = tmp_path / nbtools.RECORD
    nbtools.announce("07_verdict", str(NOTEBOOKS), "paper", record)
    first = " ".join(capsys.readouterr().err.split())  # wrapped at 100 columns
    sources = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.py"))
    assert f"notebook 07_verdict ({[p.stem for p in sources].index('07_verdict') + 1} of {len(sources)})" in first
    assert "share of make reproduce's" in first
    nbtools.remember(record, "paper/07_verdict", 83.4)
    nbtools.announce("07_verdict", str(NOTEBOOKS), "paper", record)
    assert "about 1 min 23 s, as its last run here" in " ".join(capsys.readouterr().err.split())
