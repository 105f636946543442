"""Tests of the dynamic world's study (boxpush.study.dynamic), its judging (boxpush.judge.dynamic)
and its README sentence (boxpush.study.dynamic_answer): the declaration, a quick run cached and
resumable, the transfer pairs, and each prediction's outcome words on synthetic effects."""

import pandas as pd
import pytest

from boxpush.config import Config
from boxpush.io.cache import ResultCache
from boxpush.io.tablestore import TableStore
from boxpush.judge import dynamic as J
from boxpush.study import companion, confirmatory, contest
from boxpush.study import dynamic as D
from boxpush.study import dynamic_answer as A
from boxpush.study.multiverse import run_plan


def test_the_registered_rates_and_the_declared_scales():
    """λ = 0, 1/2000, 1/500, 1/100; paper: 10 seeds x 10,000 rounds on all 20 maps; the sweep's rates
    hold the registered ones; quick caps rounds at 200 steps on two maps."""
    assert D.RATES == (0.0, 1 / 2000, 1 / 500, 1 / 100)
    paper, quick = D.SCALES["paper"], D.SCALES["quick"]
    assert paper["seeds"] == tuple(range(10)) and paper["rounds"] == 10_000 and paper["maps"] is None
    assert paper["overrides"] == {} and set(D.RATES) <= set(paper["sweep"]["rates"])
    assert paper["sweep"]["rounds"] < paper["rounds"] and quick["overrides"] == {"max_steps": 200}
    assert [D.rate_text(r) for r in D.RATES] == ["0", "1/2000", "1/500", "1/100"]


def test_the_study_is_two_phases_not_yet_in_the_companion():
    """The dynamic study and its sweep are two declared phases, not yet among the companion's (whose
    committed cache stays complete until their results exist)."""
    assert (D.STUDY.name, D.SWEEP.name) == ("dynamic", "dynamic sweep")
    assert not {"dynamic", "dynamic sweep"} & set(companion.STUDIES)


def test_static_trainings_are_the_confirmatory_and_contest_jobs():
    """At λ = 0 and paper scale the co-primary and tuned trainings are the confirmatory study's and
    the contest's jobs (so their stored tables are shared); at λ > 0 only the rate differs."""
    assert D.training_job("R3", 0.0) == confirmatory.training_job("R3")
    assert D.training_job("tuned team", 0.0) == contest.contest_job("team")
    moving = D.training_job("single", 1 / 500)
    assert dict(moving.overrides) == {"obstacle_turnover": 1 / 500}
    with pytest.raises(ValueError, match="unknown"):
        D.training_job("nobody", 0.0)


def test_under_version_1_the_best_two_are_the_registered_pair():
    """Without version 2's contest the lookup gives tuned Team Q, then tuned single-agent Q."""
    assert D.best_two("quick", cache=ResultCache("unused")) == D.VERSION1_BEST_TWO == ("team", "single")
    assert D.learners("quick")[-2:] == ("tuned team", "tuned single")


def test_transfer_pairs_are_what_they_say():
    """The first unit of a pair holds the static tables tested at λ, the second λ's tables tested at
    0; each labelled so, and each keyed apart from the same-rate units."""
    rate = 1 / 500
    static_at, moving_at_0 = D.transfer_units("single", rate, "quick")
    assert static_at.job == D.training_job("single", 0.0, "quick") and static_at.test_config().obstacle_turnover == rate
    assert moving_at_0.job == D.training_job("single", rate, "quick")
    assert moving_at_0.test_config().obstacle_turnover == 0.0
    assert static_at.job.label == "single trained 0 tested 1/500"
    assert moving_at_0.job.label == "single trained 1/500 tested 0"
    same = [u for r in (0.0, rate) for u in D.same_rate_units(D.training_job("single", r, "quick"), "quick")]
    keys = {u.key() for u in (static_at, moving_at_0, *same)}
    assert len(keys) == 6


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The quick study computed once into a fresh cache and table store."""
    folder = tmp_path_factory.mktemp("dynamic")
    cache, store = ResultCache(folder / "cache"), TableStore(folder / "tables")
    return D.run("quick", cache=cache, store=store, workers=0), cache, store


def test_the_quick_study_is_cached_and_labelled(quick):
    """Every unit is in the cache after a run; the log names learner, trained and tested rates."""
    log, cache, store = quick
    assert D.missing("quick", cache=cache) == []
    assert set(log["learner"]) == set(D.learners("quick"))
    assert set(zip(log["trained"], log["tested"])) >= {(0.0, 1 / 100), (1 / 100, 0.0), (1 / 500, 1 / 500)}
    assert log.groupby(["learner", "trained", "tested", "after"]).ngroups == 6 * (4 * 2 + 3 * 2)
    seen = []
    D.run("quick", cache=cache, store=store, workers=0, on_done=lambda kind, what: seen.append(kind))
    assert seen == []  # nothing recomputed


def test_a_stopped_run_resumes_where_it_stopped(tmp_path):
    """Units computed before a stop stay cached: after single-agent Q's part alone, only the other
    learners' units are missing."""
    cache, store = ResultCache(tmp_path / "cache"), TableStore(tmp_path / "tables")
    jobs, units = D.plan("quick", names=("single",))
    run_plan(jobs, units, cache=cache, store=store, workers=0)
    gaps = D.missing("quick", cache=cache)
    assert gaps and all(not u.job.label.startswith("single ") for u in gaps)
    assert len(gaps) == len(D.plan("quick")[1]) - len(units)


def test_the_predictions_are_judged_to_registered_words(quick):
    """The six predictions of the quick log each get one of the registered outcome words."""
    log, cache, _ = quick
    table = J.predictions(log, 200, ("tuned team", "tuned single"))
    assert list(table["prediction"]) == [1, 2, 3, 4, 5, 6] and set(table["outcome"]) <= set(J.WORDS)


def test_the_readme_sentence_reads_the_cache_and_refuses_without_it(quick, tmp_path):
    """The sentence quotes λ = 1/100's numbers from the cache; an empty cache is MissingResults."""
    _, cache, _ = quick
    assert "λ = 1/100" in A.readme_dynamic(A.load("quick", cache))
    with pytest.raises(A.MissingResults, match="dynamic-world unit"):
        A.load("quick", ResultCache(tmp_path / "empty"))


# --------------------------------------------------------------------------- judging on synthetic effects

def _t(rows, columns):
    return pd.DataFrame([dict(zip(columns, r)) for r in rows])


C1 = ("rate", "verdict", "estimate", "ci_low", "ci_high")


STATIC = (0, "reproduced", .5, .45, .55)


@pytest.mark.parametrize("rows, outcome", [
    ([STATIC, (1 / 2000, "size unresolved", .4, .3, .5), (1 / 500, "size unresolved", .3, .2, .5),
      (1 / 100, "not reproduced", .1, .05, .2)], "supported"),
    ([STATIC, (1 / 500, "inconclusive", .3, -.1, .5), (1 / 100, "size unresolved", .3, .1, .5)], "refuted"),
    ([STATIC, (1 / 500, "size unresolved", .3, .2, .5), (1 / 100, "not reproduced", 0, -.1, .1)], "neither"),
])
def test_prediction_1_words(rows, outcome):
    """C1 resolved at λ ≤ 1/500 and shrinking, positive at 1/100: supported; inconclusive at 1/500:
    refuted; not above 0 at 1/100: neither."""
    assert J.judge_training_helps(_t(rows, C1)) == outcome


@pytest.mark.parametrize("r1_high, r2_ci, outcome", [(0.02, (-.05, .05), "supported"), (0.02, (.12, .3), "refuted"),
                                                     (0.2, (-.05, .05), "neither")])
def test_prediction_2_words(r1_high, r2_ci, outcome):
    """R1/R3 at most 5% and R2 within 0.1: supported; R2's drift wholly beyond 0.1: refuted; an R1
    interval straddling 5%: neither."""
    levels = _t([("R1", r, 0.0, r1_high) for r in D.RATES] + [("R3", r, 0.0, 0.01) for r in D.RATES],
                ("learner", "rate", "success_low", "success_high"))
    drift = _t([(r, *r2_ci) for r in D.RATES[1:]], ("rate", "ci_low", "ci_high"))
    assert J.judge_team_as_static(levels, drift) == outcome


def test_prediction_3_and_the_abstract_words():
    """C3 kept at every λ ≤ 1/500: supported, else refuted; the abstract: refuted where C3 is not
    reproduced, supported where reproduced or size unresolved, else neither."""
    kept = _t([("R1", r, "reproduced") for r in D.RATES] + [("R2", r, "not reproduced") for r in D.RATES],
              ("reading", "rate", "verdict"))
    assert J.judge_comparison_kept(kept) == "supported"
    kept.loc[(kept["reading"] == "R1") & (kept["rate"] == 1 / 500), "verdict"] = "size unresolved"
    assert J.judge_comparison_kept(kept) == "refuted"
    assert [J.judge_abstract(v) for v in ("not reproduced", "reproduced", "size unresolved", "smaller than claimed")] \
        == ["refuted", "supported", "supported", "neither"]


@pytest.mark.parametrize("single, r1, outcome", [((-.05, .05), (-.05, .05), "supported"),
                                                 ((-.3, -.15), (-.05, .05), "refuted"),
                                                 ((-.05, .05), (-.3, -.15), "neither")])
def test_prediction_4_words(single, r1, outcome):
    """Every transfer within 0.1: supported; single-agent Q's beyond: refuted; only R1's beyond: neither."""
    rows = [(a, r, *ci) for a, ci in (("single", single), ("R1", r1)) for r in D.RATES[1:3]]
    assert J.judge_transfer(_t(rows, ("learner", "rate", "ci_low", "ci_high"))) == outcome


@pytest.mark.parametrize("slow, fast, outcome", [((.04, .01, .07), (.02, -.05, .09), "supported"),
                                                 ((-.1, -.15, -.05), (.02, -.05, .09), "refuted"),
                                                 ((.04, .01, .07), (.05, -.05, .2), "neither")])
def test_prediction_5_words(slow, fast, outcome):
    """Order kept and within 0.1 at 1/100: supported; reversed at λ ≤ 1/500: refuted; 1/100 unresolved: neither."""
    rows = [(r, *slow) for r in D.RATES[:3]] + [(1 / 100, *fast)]
    assert J.judge_best_two(_t(rows, ("rate", "estimate", "ci_low", "ci_high"))) == outcome


@pytest.mark.parametrize("fast, other, outcome", [((.6, .3, .2, .4), (.5, .2, .1, .3), "supported"),
                                                  ((.6, .3, .2, .4), (.1, -.2, -.3, -.1), "refuted"),
                                                  ((.4, .3, .2, .4), (.5, .2, .1, .3), "neither")])
def test_prediction_6_words(fast, other, outcome):
    """Both at least 0.5 and 0.1 above zero tables at 1/100: supported; a gain below 0 anywhere:
    refuted; single-agent Q under 0.5 at 1/100: neither."""
    rows = [("single", 1 / 100, *fast), ("tuned team", 1 / 100, .7, .4, .3, .5), ("tuned team", 0.0, *other)]
    assert J.judge_learning_copes(_t(rows, ("learner", "rate", "success", "estimate", "ci_low", "ci_high"))) == outcome


def test_a_unit_at_another_rate_keeps_every_other_config_field():
    """A transfer unit's test config is its training's with only the rate changed."""
    unit = D.transfer_units("tuned team", 1 / 100, "quick")[0]
    assert unit.test_config() == unit.job.config(Config()).replace(obstacle_turnover=1 / 100)
