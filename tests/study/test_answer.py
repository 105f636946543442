"""Tests of boxpush.study.answer: the README's and findings' numbers are the committed results cache's."""

import re
from pathlib import Path

import pytest

from boxpush.study import answer as A

ROOT = Path(__file__).resolve().parents[2]


def test_the_generator_reproduces_the_committed_fragments(results):
    """Every fragment in README.md and docs/findings.md is what data/cache gives, to the character."""
    assert A.differing(ROOT, A.render(results)) == []


def test_check_names_the_fragment_edited_in_a_copy_of_the_readme(results, tmp_path, monkeypatch, capsys):
    """--check exits 1 with one line naming the one fragment whose number was edited in a copy of the README."""
    for path in A.FRAGMENTS:
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / path).write_text((ROOT / path).read_text(encoding="utf-8"), encoding="utf-8")
    readme = tmp_path / "README.md"
    text = readme.read_text(encoding="utf-8")
    start = text.index("<!--answer:contest-->")
    readme.write_text(text[:start] + text[start:].replace("24.8%", "25%", 1), encoding="utf-8")
    monkeypatch.setattr(A, "load", lambda scale, cache: results)
    assert A.main(["--check", "--root", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "README.md:contest differs" in err[0]


def test_every_file_using_the_results_fixture_goes_to_one_worker():
    """The test files whose tests take the `results` fixture are exactly those `make test`'s pytest-xdist
    sends to one worker together (tests/conftest.py, `ONE_WORKER`), so the results are read once."""
    from tests.conftest import ONE_WORKER

    users = {p.relative_to(ROOT).as_posix() for p in (ROOT / "tests").rglob("test_*.py")
             if re.search(r"^def test_\w+\([^)]*\bresults\b", p.read_text(encoding="utf-8"), re.M)}
    assert users == {path for path, fixture in ONE_WORKER.items() if fixture == "tests/study/conftest.py::results"}


def test_a_missing_result_is_one_line_and_exit_2(tmp_path, capsys):
    """With an empty results cache --check computes nothing: one line saying what is missing, exit status 2."""
    assert A.main(["--check", "--cache", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not in" in err[0] and "confirmatory" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_each_number_is_rounded_once_from_its_decimal_form():
    """Distributed Q's 0.6045 is 60.5% (not 60.4% from the binary value, nor 61% rounded twice); signs and powers."""
    assert A.percent(0.6045) == "60.5%" and A.percent(0.0) == "0.0%" and A.percent(1.0) == "100.0%"
    assert A.effect(-0.006364) == "−0.006" and A.effect(0.0) == "+0.000" and A.effect(-0.0) == "+0.000"
    assert A.interval(0.01563, 0.33854) == "[+0.016, +0.339]" and A.share(0.33817) == "0.338"
    assert A.count(2987.6525) == "2,988" and A.power(1 / 6) == "1/6" and A.power(1.0) == "1"


def test_splice_replaces_only_the_marked_span_and_refuses_a_missing_marker():
    """A fragment's markers stay and only what lies between them changes; a file without them is one clear error."""
    text = "a\n<!--answer:x-->\nold\n<!--/answer:x-->\nb\n"
    assert A.splice(text, {"x": "new"}, "f.md") == "a\n<!--answer:x-->\nnew\n<!--/answer:x-->\nb\n"
    with pytest.raises(ValueError, match="answer:y"):
        A.splice(text, {"y": "new"}, "f.md")


def test_a_verdict_that_changes_under_multiplicity_is_marked_in_the_tables_and_named(results):
    """The committed cache's co-primary rows whose Bonferroni verdict differs carry the mark in findings'
    table, and the multiplicity sentence names each with both verdicts."""
    from boxpush.judge.secondary import CHANGES
    from boxpush.study import findings

    moved = results.coprimary[results.coprimary["multiplicity"] == CHANGES]
    table, said = A.findings_coprimary(results), findings.findings_multiplicity(results)
    assert table.count(CHANGES) == len(moved) and f"{len(moved)} of the " in said
    for _, r in moved.iterrows():
        assert f"*{r['verdict']}* → *{r['adjusted_verdict']}*" in said


def test_fine_percent_keeps_two_decimals_for_small_shares():
    """Shares near zero stay visible: 0.0001 is 0.01%, not 0.0%."""
    from boxpush.study.findings import fine_percent

    assert fine_percent(0.0001) == "0.01%" and fine_percent(0.0) == "0.00%"
