"""Tests of the book's build helpers: docs/check_html.py and the Sphinx configuration."""

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _check_html():
    spec = importlib.util.spec_from_file_location("check_html", ROOT / "docs" / "check_html.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_check_html_reports_images_without_alt_text(tmp_path):
    """An <img> with no or blank alt is reported by page and src; one with alt text is not."""
    (tmp_path / "a.html").write_text('<p><img src="x.png" alt="a plot"><img src="y.png"></p>')
    (tmp_path / "b.html").write_text('<img src="z.png" alt="  ">')
    count, missing = _check_html().check(tmp_path)
    assert count == 3 and missing == ["a.html: y.png", "b.html: z.png"]
    assert _check_html().main([str(tmp_path)]) == 1


def test_the_book_lists_every_notebook_and_the_bibliography():
    """The book's table of contents globs the notebooks, and every cited key is in references.bib."""
    index = (ROOT / "docs" / "index.md").read_text()
    assert "notebooks/[0-9][0-9]_*" in index and (ROOT / "docs" / "notebooks").resolve() == ROOT / "notebooks"
    bib = set(re.findall(r"^@\w+\{(\w+),", (ROOT / "docs" / "references.bib").read_text(), re.M))
    cited = set()
    for page in (ROOT / "docs").glob("*.md"):
        cited |= set(re.findall(r"\{cite:[pt]\}`([\w,]+)`", page.read_text()))
    assert cited and cited <= bib


# --------------------------------------------------------------------------- times and help texts

DURATION = re.compile(r"\b\d+ h \d+ min\b|\b\d+ min \d+ s\b")
"""A stated duration of minutes or hours, as `boxpush.cli.times.duration` writes it."""


def _known_durations() -> set[str]:
    from boxpush.cli.times import duration, load_times

    t = load_times()
    return {duration(v["seconds"]) for v in t["times"].values()} | \
        {duration(s) for kind in ("rebuild", "rebuild split by seed") for s in t["predicted"][kind].values()}


def test_the_readme_states_the_measured_times_and_no_others():
    """The README's durations of minutes or hours are all times.json's, and its headline ones are there."""
    from boxpush.cli.times import duration, measured

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert set(DURATION.findall(readme)) <= _known_durations()
    for what in ("make demo, fresh clone", "make venv, after make demo", "make test", "make reproduce", "rebuild"):
        t = measured(what)
        assert f"{duration(t['seconds'])}" in readme and f"load {t['load'].split(' ')[0]}" in readme, what


def test_the_books_table_of_times_is_the_times_file():
    """docs/speed.md's table of the commands' times has one row per entry of the times file, as `stated` writes it."""
    from boxpush.cli.times import load_times, stated

    speed = (ROOT / "docs" / "speed.md").read_text(encoding="utf-8")
    for what in load_times()["times"]:
        assert f"| {what} | {stated(what)} |" in speed, what


def test_duration_writes_seconds_minutes_and_hours():
    """Durations read as the pages write them: seconds under a minute, minutes and seconds, hours and minutes."""
    from boxpush.cli.times import duration

    assert [duration(10.6), duration(139), duration(15342)] == ["10.6 s", "2 min 19 s", "4 h 16 min"]


def _help(*command: str) -> str:
    import contextlib
    import io

    from boxpush.cli.app import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        main([*command, "--help"], prog="boxpush")
    return " ".join(out.getvalue().split())


def test_study_help_quotes_the_measured_rebuild():
    """`study --help` gives the empty-cache rebuild's measured time, not an estimate of its own."""
    from boxpush.cli.times import duration, measured

    text = _help("study")
    assert duration(measured("rebuild")["seconds"]) in text
    assert set(DURATION.findall(text)) <= _known_durations()


def test_verdict_help_describes_what_the_default_prints():
    """`verdict --help` names the default rules' tables, which the v2 printer prints, and the files --out writes."""
    import inspect

    from boxpush.cli import runs

    text, printer = _help("verdict"), inspect.getsource(runs.verdict_v2)
    assert "--rules v2" in text or "(default)" in text
    for heading in ("co-primary comparisons", "exploratory dashboard"):
        assert heading in text and heading in printer, heading
    for name in (*runs.VERDICT_FILES_V2, *runs.VERDICT_FILES):
        assert name in text, name


def test_evaluate_defaults_agree_with_the_api():
    """`evaluate --rounds` defaults to `boxpush.evaluate`'s; its help says the robots learn unless --no-learn."""
    import inspect

    from boxpush.cli.app import EVALUATE_ROUNDS, build_parser
    from boxpush.evaluation import evaluate

    assert EVALUATE_ROUNDS == inspect.signature(evaluate).parameters["rounds"].default
    args = build_parser().parse_args(["evaluate", "--zero-tables", "single", "--map", "fig5", "--out", "x"])
    assert args.rounds == EVALUATE_ROUNDS and not args.no_learn
    assert "go on learning" in _help("evaluate")


def test_train_and_evaluate_name_every_file_they_write(tmp_path):
    """train's and evaluate's result lines name every file they write; evaluate's says whether robots learned."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))

    def run(*args):
        done = subprocess.run([sys.executable, "-m", "boxpush", *args], capture_output=True, text=True,
                              cwd=tmp_path, env=env)
        assert done.returncode == 0, done.stderr
        return " ".join(done.stdout.split())

    said = run("train", "--algo", "single", "--rounds", "2", "--max-steps", "40", "--out", "t")
    assert all(f"t/{p.name}" in said.replace(" ", "") for p in (tmp_path / "t").iterdir()), said
    said = run("evaluate", "--tables", "t/tables.npz", "--map", "fig5", "--rounds", "1", "--max-steps", "40",
               "--out", "e")
    assert all(f"e/{p.name}" in said.replace(" ", "") for p in (tmp_path / "e").iterdir()), said
    assert "learning" in said


def test_a_closed_pipe_ends_the_command_quietly():
    """A reader that closes stdout before the command writes (`| head -1`): status 0, nothing on stderr."""
    import subprocess
    import sys

    p = subprocess.Popen([sys.executable, "-m", "boxpush", "verdict", "--help"], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # before the interpreter has started: the command's first write meets a closed pipe
    err = p.stderr.read()
    assert p.wait() == 0 and err == b""


def test_the_commands_output_fits_100_columns():
    """Every help text fits 100 columns, and `say` wraps a long result line to fit."""
    import contextlib
    import io

    from boxpush.cli.support import WIDTH, say

    assert WIDTH == 100
    for command in ("train", "evaluate", "render", "demo", "sweep", "study", "verdict"):
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
            from boxpush.cli.app import main

            main([command, "--help"], prog="python -m boxpush")
        assert max(map(len, out.getvalue().splitlines())) <= WIDTH, command
    out = io.StringIO()
    say("word " * 100, file=out)
    assert max(map(len, out.getvalue().splitlines())) <= WIDTH


def test_piped_progress_prints_a_line_per_tenth_that_a_reader_can_tell_from_errors():
    """Off a terminal, progress is a line at each tenth (and at the end), each matching `PROGRESS_LINE`."""
    import io

    from boxpush.cli.support import PROGRESS_LINE, PipedProgress

    out = io.StringIO()
    bar = PipedProgress(20, "round", "train single (1 team)", file=out)
    for _ in range(20):
        bar.last -= 2  # as if two seconds had passed: past the one-a-second limit, short of the minute
        bar.update(1)
    lines = out.getvalue().splitlines()
    assert len(lines) == 10 and all(PROGRESS_LINE.match(line) for line in lines), lines
    assert lines[-1].startswith("train single (1 team): 20 of 20 rounds (100%), ")
    assert not PROGRESS_LINE.match("python -m boxpush train: error: out of memory")


def test_every_line_of_progress_fits_100_columns():
    """The progress of `study`, `sweep`, `verdict` and `train` (piped lines, stages, jobs) and of `make
    reproduce`'s notebooks wraps at 100 columns, its words whole and its first line still a progress line."""
    import contextlib
    import io

    from boxpush.cli.support import PROGRESS_LINE, WIDTH, PipedProgress, Stages
    from boxpush.study.schedule import Progress

    long = "a description " * 12
    out = io.StringIO()
    bar = PipedProgress(2, "round", "train single (1 team)", file=out)
    bar.set_postfix({"success (last chunk)": "0.50", "steps (last chunk)": "1,234", "more": long})
    bar.update(2)
    Stages("python -m boxpush verdict", 1, file=out).begin(long)
    jobs = Progress(out, describe=lambda job: long)
    jobs.plan(["j"], ["j"], {"j": 60.0}, 2, what=long)
    jobs.done("j", "ran", {"start": 0.0, "end": 70.0, "worker": "w"})
    spec = importlib.util.spec_from_file_location("nbtools", ROOT / "notebooks" / "nbtools.py")
    nbtools = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(nbtools)
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        nbtools.announce("07_verdict", str(ROOT / "notebooks"), "paper", ROOT / "build" / "no-such-record.json")
    lines = (out.getvalue() + err.getvalue()).splitlines()
    assert PROGRESS_LINE.match(lines[0]) and len(lines) > 6
    assert max(map(len, lines)) <= WIDTH, [line for line in lines if len(line) > WIDTH]
    assert " ".join(out.getvalue().split()).count(long.strip()) == 4  # wrapped, nothing cut


def test_verdict_announces_each_stage():
    """`Stages` prints a numbered line per stage on stderr, in a log as on a terminal."""
    import io

    from boxpush.cli.support import Stages

    out = io.StringIO()
    stages = Stages("python -m boxpush verdict", 2, file=out)
    stages.begin("reading")
    stages.begin("judging")
    assert [line.split(" (")[0] for line in out.getvalue().splitlines()] == [
        "python -m boxpush verdict: [1/2] reading", "python -m boxpush verdict: [2/2] judging"]
