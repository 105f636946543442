"""Tests of boxpush.study.companion: the experiments behind the notebooks' figures."""

import pytest

from boxpush.study import companion, experiments, multiverse


def test_study_is_the_papers_protocol_at_paper_scale():
    """The Figs. 6-7 study trains 10 seeds x 10,000 rounds per algorithm and tests before and after."""
    jobs = experiments.study_jobs("paper")
    assert [j.algo for j in jobs] == ["single", "team"]
    assert all(len(j.seeds) == 10 and j.rounds == 10_000 and j.test_before and j.test_rounds == 50 for j in jobs)


def test_sensitivity_changes_one_decision_per_labelled_job():
    """Each sensitivity job carries its decision's label and only that decision's overrides."""
    jobs = experiments.sensitivity_jobs("paper")
    labels = {j.label for j in jobs}
    assert labels == set(experiments.SENSITIVITY)
    for j in jobs:
        algos, overrides, learn = experiments.SENSITIVITY[j.label]
        assert j.algo in algos and dict(j.overrides) == overrides and j.test_learn == learn


def test_robots_study_covers_two_to_five_robots_for_both_algorithms():
    """The n-robot study has one job per algorithm and robot count."""
    jobs = experiments.robots_jobs("paper")
    assert sorted((j.algo, dict(j.overrides)["n_robots"]) for j in jobs) == sorted(
        (a, n) for a in ("single", "team") for n in (2, 3, 4, 5))


def test_beyond_trains_notebook_09s_learners_at_the_papers_scale_and_tests_on_random_scenes():
    """Notebook 09's experiment: its five learners (a learner registered later, sqkf, is not added by
    registering it), 10 seeds x 10,000 rounds, 50 test rounds on random scenes with 11 obstacles."""
    jobs = experiments.beyond_jobs("paper")
    assert [j.algo for j in jobs] == ["single", "team", "distributed", "hysteretic", "lenient"]
    assert all(len(j.seeds) == 10 and j.rounds == 10_000 and j.test_rounds == 50 and j.test_obstacles == 11
               for j in jobs)
    assert "beyond" in experiments.EXPERIMENTS


def test_unknown_scale_is_refused():
    """A scale that is not defined raises a ValueError naming the choices."""
    with pytest.raises(ValueError, match="unknown"):
        experiments.study_jobs("huge")


@pytest.mark.slow
def test_quick_study_returns_labelled_train_and_test_logs():
    """run('study', 'quick') gives both logs, the algorithm on every row (build/quick/cache; computed if missing)."""
    res = experiments.run("study", "quick")
    assert set(res) == {"train", "test"}
    assert set(res["train"].algo) == {"single", "team"} and set(res["test"].after) == {False, True}


@pytest.mark.parametrize("multiverse", [False, True])
def test_run_all_runs_the_multiverse_unless_told_not_to(monkeypatch, multiverse):
    """run_all sweeps every experiment's jobs, then runs every other study in order (the default)
    unless multiverse=False; a study's progress goes to run_all's stream."""
    import dataclasses
    import io

    calls, seen = [], {}
    monkeypatch.setattr(experiments, "run_sweep", lambda jobs, **kw: calls.append(("sweep", len(jobs))))
    for name, study in list(companion.STUDIES.items())[1:]:
        def compute(scale, _n=name, **kw):
            calls.append((_n, scale))
            seen.setdefault(_n, kw)
        monkeypatch.setitem(companion.STUDIES, name, dataclasses.replace(study, compute=compute))
    stream = io.StringIO()
    companion.run_all("quick", stream=stream, multiverse=multiverse)
    expected = len(dict.fromkeys(j for make in experiments.EXPERIMENTS.values() for j in make("quick")))
    others = [(n, "quick") for n in list(companion.STUDIES)[1:]]
    assert calls == [("sweep", expected)] + (others if multiverse else [])
    if multiverse:  # its progress (plan, a line per piece with an ETA, the tail) goes to the same stream
        assert seen["multiverse"]["progress"].stream is stream


@pytest.mark.slow
def test_missing_names_what_run_all_would_compute(tmp_path):
    """companion.missing: nothing at paper scale (data/cache is complete); for an empty cache every job,
    multiverse decision, confirmatory test unit and piece of the mechanism study."""
    assert companion.missing("paper") == []
    gaps = companion.missing("quick", cache=tmp_path / "empty")
    jobs = experiments.all_jobs("quick")
    from boxpush.study import confirmatory, contest, lenient, rerank, why

    units = confirmatory.plan("quick")[1]
    mechanism_gaps = why.missing("quick", cache=tmp_path / "empty")
    sqkf_gaps = contest.missing("quick", cache=tmp_path / "empty")
    tuning_gaps = contest.tuning_missing("quick", cache=tmp_path / "empty")
    contest_gaps = contest.contest_missing("quick", cache=tmp_path / "empty")
    again_gaps = rerank.missing("quick", tmp_path / "empty")  # none under results version 1
    assert len(gaps) == (len(jobs) + len(multiverse.available_decisions()) + len(units) + len(mechanism_gaps)
                         + len(sqkf_gaps) + len(tuning_gaps) + len(lenient.LENIENT_PROBES) + len(contest_gaps)
                         + len(again_gaps))
    assert gaps[-1].startswith("the contest's") and len(mechanism_gaps) > 2 * 21
    assert len(sqkf_gaps) == 2 and len(tuning_gaps) == 6 * 3 and len(contest_gaps) == 6 * 2 * 2


def test_cached_only_computes_nothing_and_exits_2_naming_a_gap(tmp_path, monkeypatch, capsys):
    """`boxpush.study.companion --cached-only` exits 0 when all is cached, else 2 in one line, no compute."""
    monkeypatch.setattr(companion, "run_all", lambda *a, **k: pytest.fail("--cached-only computed"))
    assert companion.main(["--scale", "paper", "--cached-only"]) == 0
    monkeypatch.setattr(companion, "default_cache", lambda scale: tmp_path / "empty")
    assert companion.main(["--scale", "quick", "--cached-only"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "result(s) at quick scale are not in" in err[1]


def test_run_all_runs_the_named_phases_in_order_and_refuses_unknown_ones(monkeypatch):
    """run_all(phases=...) runs just those STUDIES, in STUDIES' order whatever the order asked, and
    names an unknown phase; the phases are the ones the scale-out model prices, in its order."""
    import dataclasses

    from boxpush.study import scaleout

    calls = []
    for name, study in companion.STUDIES.items():
        monkeypatch.setitem(companion.STUDIES, name, dataclasses.replace(
            study, compute=lambda scale, _n=name, **kw: calls.append(_n)))
    companion.run_all("quick", phases=["contest", "tuning"])
    assert calls == ["tuning", "contest"]
    with pytest.raises(ValueError, match="unknown phase"):
        companion.run_all("quick", phases=["tuning", "everything"])
    modelled = [p.name for p in scaleout.rebuild_phases("quick")]
    assert [n for n in modelled if n != "mechanism paper points"] == list(companion.STUDIES)


def test_the_study_command_takes_the_registrys_names_and_refuses_others(monkeypatch, capsys):
    """`boxpush study --phases` runs the named studies of STUDIES; an unknown name is one line, exit 2."""
    from boxpush.cli.app import main

    seen = []
    monkeypatch.setattr(companion, "run_all", lambda scale, **kw: seen.append(kw["phases"]))
    assert main(["study", "--scale", "quick", "--phases", "tuning", "contest"]) == 0
    assert seen == [["tuning", "contest"]]
    assert main(["study", "--phases", "tuning", "everything"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'everything' is not a study; the studies are 'sweeps'" in err[0]


COMPANION = ("-m", "boxpush.study.companion")


@pytest.mark.parametrize("args, says", [
    (["--scale", "junk"], "argument --scale: invalid choice: 'junk'"),
    (["--workers", "-1"], "argument --workers: must be an integer in [1, 256], got '-1'"),
    (["--scheduler", "nonsense"], "--scheduler 'nonsense': expected tcp://HOST:PORT"),
])
def test_companion_refuses_a_bad_flag_in_one_line(tmp_path, args, says):
    """`python -m boxpush.study.companion` with a bad --scale, --workers or --scheduler: one line, exit 2."""
    from tests.scripts import assert_one_line_error, run_python

    line = assert_one_line_error(run_python(*COMPANION, *args, cwd=tmp_path))
    assert line.startswith("python -m boxpush.study.companion: error: ") and says in line


def test_companion_refuses_an_unreachable_scheduler_before_any_work(tmp_path):
    """A --scheduler where nothing listens, or where a listener never answers the handshake: one line
    naming the address, exit 2, and nothing computed (the results cache is not made)."""
    import socket

    from tests.scripts import assert_one_line_error, run_python

    with socket.socket() as s:  # a port that was free a moment ago: nothing accepts there
        s.bind(("127.0.0.1", 0))
        free = s.getsockname()[1]
    line = assert_one_line_error(run_python(*COMPANION, "--scale", "quick", "--scheduler", f"tcp://127.0.0.1:{free}",
                                            cwd=tmp_path, env={"BOXPUSH_TABLES": str(tmp_path / "t")}))
    assert f"--scheduler tcp://127.0.0.1:{free}: no Dask scheduler answers there" in line
    with socket.socket() as silent:  # accepts the connection, never answers: distributed's time limit, set short
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        address = f"tcp://127.0.0.1:{silent.getsockname()[1]}"
        r = run_python(*COMPANION, "--scale", "quick", "--scheduler", address, cwd=tmp_path,
                       env={"DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s", "BOXPUSH_TABLES": str(tmp_path / "t")})
    assert f"--scheduler {address}: accepted the connection but no Dask scheduler answered" in assert_one_line_error(r)
    assert not (tmp_path / "t").exists()


def test_companion_and_study_refuse_a_table_store_that_is_a_file_before_any_job(tmp_path):
    """$BOXPUSH_TABLES naming a file: the companion module and `boxpush study` each exit 2 with one line
    naming the store, before any job runs (every job used to fail twice on it, then a traceback)."""
    from tests.scripts import assert_one_line_error, run_python

    (tmp_path / "file").write_text("not a folder\n")
    for entry in (COMPANION, ("-m", "boxpush", "study")):
        r = run_python(*entry, "--scale", "quick", "--workers", "1", cwd=tmp_path,
                       env={"BOXPUSH_TABLES": str(tmp_path / "file")})
        line = assert_one_line_error(r)
        assert "the table store ($BOXPUSH_TABLES" in line and f"{tmp_path / 'file'}: exists and is not a folder" in line


def test_companion_reports_jobs_that_failed_twice_in_one_line(monkeypatch, capsys):
    """A study whose pieces failed twice (`SweepError`) ends the companion module with one line and exit 2."""
    import dataclasses

    from boxpush.study.runner import SweepError

    def fail(scale, **kw):
        raise SweepError({"piece": ValueError("bad\nthings")}, describe=lambda p: f"the {p}")

    for name, study in companion.STUDIES.items():
        monkeypatch.setitem(companion.STUDIES, name, dataclasses.replace(study, compute=fail))
    assert companion.main(["--scale", "quick"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "1 job(s) failed twice, e.g. the piece: ValueError: bad things" in err[0]
