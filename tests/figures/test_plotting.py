"""Tests of boxpush.figures.plotting: saving and publishing figures, and the helpers every figure uses."""

import pytest

from boxpush import figures as F


def test_save_figure_writes_png_and_deterministic_pdf(tmp_path):
    """save_figure writes NAME.png and NAME.pdf, leaves no temporary file, and the PDF bytes repeat."""
    fig = F.boltzmann_policy([1.0, 0.0], [1.0])
    png, pdf = F.save_figure(fig, "x", tmp_path / "out")
    first = pdf.read_bytes()
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and first[:5] == b"%PDF-"
    F.save_figure(fig, "x", tmp_path / "out")
    assert pdf.read_bytes() == first
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["x.pdf", "x.png"]


def test_publish_returns_an_embeddable_png(tmp_path):
    """publish saves the figure and returns an IPython PNG image of it."""
    pytest.importorskip("IPython")
    img = F.publish(F.boltzmann_policy([1.0, 0.0], [1.0]), "y", tmp_path)
    assert img.data[:4] == b"\x89PNG" and (tmp_path / "y.pdf").exists()


def test_resolve_parameters_lets_the_environment_win(monkeypatch):
    """BOXPUSH_SCALE overrides the notebook's scale; quick figures never go to ../figures."""
    monkeypatch.delenv("BOXPUSH_SCALE", raising=False)
    assert F.resolve_parameters("paper", None) == ("paper", "../figures")
    monkeypatch.setenv("BOXPUSH_SCALE", "quick")
    assert F.resolve_parameters("paper", None) == ("quick", "../build/quick/figures")
    with pytest.raises(ValueError, match="scale"):
        monkeypatch.setenv("BOXPUSH_SCALE", "huge")
        F.resolve_parameters("paper", None)


def test_percent_never_rounds_to_100_or_0():
    """A share that is not exactly 0 or 1 is shown with enough digits to not read as 0% or 100%."""
    assert F.percent(0.998) == "99.8%" and F.percent(0.9999) == "99.99%" and F.percent(1.0) == "100%"
    assert F.percent(0.004) == "0.4%" and F.percent(0.0) == "0%" and F.percent(0.5) == "50%"


def test_zoom_limits_zooms_only_onto_a_narrow_spread_and_says_so():
    """Values packed in 1% of the range are zoomed with a note; a wide or constant spread is not."""
    lo, hi, note = F.zoom_limits([4950, 5000], 0, 5000)
    assert 4900 < lo < 4950 and hi >= 5000 and note.startswith("zoomed")
    assert F.zoom_limits([100, 4000], 0, 5000)[2] == ""
    assert "nothing to zoom" in F.zoom_limits([5000, 5000], 0, 5000)[2]


def test_publish_gives_the_image_its_alt_text(fake_study, tmp_path):
    """publish embeds a PNG whose alt text is made of the figure's titles and labels."""
    fig = F.compare_conditions(fake_study()["test"])
    img = F.publish(fig, "c", tmp_path)
    assert img.alt.startswith("figure c: seeds 0-5 per condition") and "panel 1" in img.alt


def test_seeds_note_names_the_seeds():
    """seeds_note writes a run of seeds as a range and any other set as a list."""
    assert F.seeds_note(range(10)) == "seeds 0-9" and F.seeds_note([7, 0, 3]) == "seeds 0, 3, 7"
    assert F.seeds_note([4, 4]) == "seed 4" and F.seeds_note([0, 1]) == "seeds 0, 1" and F.seeds_note([]) == "no seeds"


def test_a_label_past_the_edge_is_found_and_kept_when_saved(tmp_path):
    """texts_outside names a label wider than the figure; save_figure crops to what is drawn, so the PNG keeps it."""
    from PIL import Image

    fig, ax = F.figure_grid(figsize=(3.0, 2.0))
    ax[0, 0].plot([0, 1], [0, 1])
    assert F.texts_outside(fig) == []
    label = "a label much wider than this small figure, which its canvas would cut at both edges"
    ax[0, 0].set_xlabel(label)
    assert F.texts_outside(fig) == [label]
    png, _ = F.save_figure(fig, "wide", tmp_path, dpi=100)
    assert Image.open(png).width > 3.0 * 100


def test_table_hides_the_index_rounds_and_writes_the_same_html_twice():
    """figures.table: a meaningful index becomes a column, a RangeIndex is hidden, floats are rounded (per column
    if asked), thousands separated, cells coloured by their first line, and the HTML (and its plain text) repeats."""
    import pandas as pd

    df = pd.DataFrame({"x": [1.23456, 12345.6], "verdict": ["partly\n0.1", "no"]}, index=pd.Index(["a", "b"], name="k"))
    html = F.table(df, 2, colours={"partly": "#a6d96a"}, columns=["verdict"])
    assert html.data == F.table(df, 2, colours={"partly": "#a6d96a"}, columns=["verdict"]).data
    assert repr(html) == "<IPython.core.display.HTML object>"
    assert ">k</th>" in html.data and ">1.23</td>" in html.data and ">12,345.60</td>" in html.data
    assert "background-color: #a6d96a" in html.data and 'class="boxpush-table"' in html.data
    plain = F.table(pd.DataFrame({"n": [3]})).data
    assert "row_heading" not in plain and "blank" not in plain
    assert ">4,995.2</td>" in F.table(pd.DataFrame({"steps": [4995.21]}), 3, digits={"steps": 1}).data


def test_table_folds_each_interval_into_its_value_cell():
    """X with X_low and X_high (or estimate with ci_low and ci_high) become one right-aligned 'X [95% interval]'
    cell, '0.745 [0.729, 0.760]', and the bounds' own columns go."""
    import pandas as pd

    df = pd.DataFrame({"family": ["ladder"], "steps_frac": [0.7451], "steps_frac_low": [0.72912],
                       "steps_frac_high": [0.76], "estimate": [0.1], "ci_low": [-0.05], "ci_high": [float("nan")]})
    html = F.table(df).data
    assert ">steps_frac [95% interval]</th>" in html and ">estimate [95% interval]</th>" in html
    assert ">0.745\N{NO-BREAK SPACE}[0.729,\N{NO-BREAK SPACE}0.760]</td>" in html
    assert ">0.100\N{NO-BREAK SPACE}[-0.050,\N{NO-BREAK SPACE}–]</td>" in html
    assert "steps_frac_low" not in html and "ci_high" not in html
    assert ">0.7\N{NO-BREAK SPACE}[0.7,\N{NO-BREAK SPACE}0.8]</td>" in F.table(df, digits={"steps_frac": 1}).data


def test_algo_labels_rename_columns_and_map_values():
    """`ALGO_LABELS` gives each learner's own label through pandas' rename and map alike (the notebooks use
    both), and leaves a name that is no learner as it is."""
    import pandas as pd

    from boxpush.figures.plotting import ALGO_LABELS
    frame = pd.DataFrame({"single": [1], "team": [2], "sqkf": [3], "other": [4]})
    assert list(frame.rename(columns=ALGO_LABELS).columns) == ["single-agent Q", "Team Q", "SQKF", "other"]
    assert list(pd.Series(["team", "single"]).map(ALGO_LABELS)) == ["Team Q", "single-agent Q"]
