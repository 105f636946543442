"""Tests of the second referee round's declarations (docs/decisions.md): the frozen-greedy
condition of the confirmatory study, the mechanism study's new controls, frozen-greedy tests
and paper-scale points, planned under results version 2 only, and their registered judging."""

import pandas as pd
import pytest

from boxpush.io.cache import ResultCache
from boxpush.io.tablestore import TableStore
from boxpush.judge import verdict_v2 as V
from boxpush.study import confirmatory as C
from boxpush.study import contest, mechanism, why
from boxpush.study.multiverse import FROZEN_GREEDY, run_plan

from .test_confirmatory import CAP, _synthetic_study


def test_the_confirmatory_plan_adds_the_frozen_greedy_condition_under_version_2_only():
    """Version 2 tests every training (and the baselines' zero tables) frozen-greedy with learning off;
    version 1's plan is version 2's restart units but R2's "3x training", unchanged."""
    v1, v2 = C.plan("quick", version=1)[1], C.plan("quick", version=2)[1]
    assert v1 == [u for u in v2 if u.protocol == C.PROTOCOL and u.job.label != C.THREE_TIMES]
    frozen = [u for u in v2 if u.protocol == FROZEN_GREEDY]
    assert {u.learn for u in frozen} == {False} and {u.job.label for u in frozen} == set(C.TRAININGS)
    assert {u.job.label for u in frozen if not u.after} == set(C.BASELINES)


def test_the_coprimary_table_gets_a_frozen_greedy_column_never_pooled_with_learning_off():
    """With frozen-greedy rounds in the log, every co-primary comparison is judged under three conditions; the
    learning-off verdicts are those of a log without them, and the frozen-greedy ones differ where its rounds do."""
    log = _synthetic_study()
    frozen = log[~log["learn"]].assign(protocol=FROZEN_GREEDY)
    frozen.loc[frozen["decision"] == "single", "steps"] = CAP  # frozen single-agent Q does not learn here
    frozen.loc[frozen["decision"] == "single", "success"] = False
    table = C.coprimary_by_protocol(pd.concat([log, frozen], ignore_index=True), CAP)
    alone = C.coprimary_by_protocol(log, CAP)
    assert list(C.outcome_columns(table).columns) == ["label", "reading", *C.CONDITIONS]
    wide, before = C.outcome_columns(table), C.outcome_columns(alone)
    assert len(wide) == 10 and set(wide[list(C.CONDITIONS)].stack()) <= set(V.OUTCOMES)
    assert wide["learning off"].tolist() == before["learning off"].tolist()
    c1 = wide[wide["label"].str.startswith("C1")]
    assert c1["learning off"].iloc[0] == "reproduced" and c1["frozen-greedy"].iloc[0] != "reproduced"


@pytest.mark.parametrize("first, second, word", [
    ((0.02, -0.05, 0.08), (0.4, 0.3, 0.5), "an optimistic start"),
    ((0.4, 0.3, 0.5), (0.01, -0.06, 0.07), "the at-rest reward"),
    ((0.05, -0.05, 0.15), (0.4, 0.3, 0.5), "inconclusive"),
    ((0.0, -0.05, 0.05), (0.02, -0.04, 0.08), "inconclusive"),
])
def test_the_optimism_control_gives_each_registered_word(first, second, word):
    """Within 0.1 of R' only: an optimistic start; of R only: the at-rest reward; neither or both: inconclusive."""
    assert mechanism.judge_optimism(first, second) == word


@pytest.mark.parametrize("first, second, word", [
    ((0.03, -0.02, 0.08), (-0.55, -0.65, -0.45), "coordination"),
    ((0.55, 0.45, 0.65), (-0.02, -0.09, 0.06), "dependence"),
    ((0.2, 0.05, 0.35), (-0.4, -0.5, -0.3), "inconclusive"),
])
def test_the_correlated_noise_control_gives_each_registered_word(first, second, word):
    """Within 0.1 of independent Q only: coordination; of the shared stream only: dependence; else inconclusive."""
    assert mechanism.judge_correlated_noise(first, second) == word


def _success_rounds(decision, after, rate, protocol="restart", seeds=6, maps=8):
    """20 rounds per (seed, map), the first `rate` of them succeeding: every cell's success is `rate`."""
    return pd.DataFrame([{"decision": decision, "protocol": protocol, "after": after, "seed": s, "map": m,
                          "success": k < round(20 * rate)} for s in range(seeds) for m in range(maps)
                         for k in range(20)])


def test_control_outcomes_judge_each_control_from_a_test_log_and_read_one_protocol():
    """A Q0 control as good as R' reads "an optimistic start"; a shifted stream at the independent learner's zero-table
    success reads "coordination"; frozen-greedy rounds of the same trainings are judged apart."""
    parts = [_success_rounds("single Q0", True, 0.75), _success_rounds("single R'", True, 0.75),
             _success_rounds("single", True, 0.1), _success_rounds("single shifted stream", False, 0.08),
             _success_rounds("single", False, 0.08), _success_rounds("single shared stream", False, 0.66),
             _success_rounds("single Q0", True, 0.1, FROZEN_GREEDY), _success_rounds("single R'", True, 0.75,
                                                                                    FROZEN_GREEDY),
             _success_rounds("single", True, 0.1, FROZEN_GREEDY)]
    log = pd.concat(parts, ignore_index=True)
    out = mechanism.control_outcomes(log).set_index("control")["outcome"]
    assert out.to_dict() == {"optimism, single-agent Q": "an optimistic start", "correlated noise": "coordination"}
    frozen = mechanism.control_outcomes(log, FROZEN_GREEDY).set_index("control")["outcome"]
    assert frozen.to_dict() == {"optimism, single-agent Q": "the at-rest reward"}


def _judged(rows):
    return pd.DataFrame([{"training": t, "judged": j} for t, j in rows])


def test_the_boundary_rises_with_team_size_only_as_registered():
    """Supported only if n = 4 learns at some p >= 1/2, n = 3 fails at p = 1 and single-agent Q learns at n = 2."""
    rows = [("n=3 p=1", "fails"), ("n=4 p=1/2", "learns"), ("n=4 p=2/3", "fails"), ("single n=2", "learns")]
    assert mechanism.judge_team_size(_judged(rows)) == {"rises with team size": "supported", "n = 2": "unconfounded"}
    confounded = mechanism.judge_team_size(_judged(rows[:3] + [("single n=2", "neither")]))
    assert confounded == {"rises with team size": "not supported", "n = 2": "confounded"}
    ceiling = mechanism.judge_team_size(_judged([rows[0], ("n=4 p=1/2", "neither"), rows[2], rows[3]]))
    assert ceiling["rises with team size"] == "not supported"


def test_the_mechanism_plan_adds_the_controls_frozen_greedy_tests_and_points_under_version_2_only(tmp_path):
    """Version 2 adds the Q0 and shifted-stream controls (Q0 from the config), frozen-greedy units of the ablations and
    their references, and the n = 4 (p = 1/2, 2/3) and single n = 2 paper-scale points; version 1's are unchanged."""
    empty = ResultCache(tmp_path / "empty")  # no measured noise rate: the peer-noise job is not planned
    (j1, u1), (j2, u2) = why.plan("quick", cache=empty, version=1), why.plan("quick", cache=empty, version=2)
    assert set(j1) <= set(j2) and set(u1) <= set(u2)
    added = {j.label: j for j in j2 if j not in j1}
    assert set(added) == {"single Q0", "n=3 p=1 Q0", "single shifted stream"}
    assert dict(added["single Q0"].overrides)["q_init"] == why.optimistic_start()
    assert added["single shifted stream"].algo == "single_shifted"
    frozen = {u.job.label for u in u2 if u.protocol == FROZEN_GREEDY}
    assert frozen == set(why.FROZEN_TESTED) - {"n=3 p=1 + peer noise"}  # (planned once its rate is known)
    assert all(not u.learn for u in u2 if u.protocol == FROZEN_GREEDY)
    p1, p2 = why.paper_points("paper", 1)[0], why.paper_points("paper", 2)[0]
    new = [j for j in p2 if j not in p1]
    assert [j.label for j in new] == ["n=4 p=1/2", "n=4 p=2/3", "single n=2"]
    assert all(j.seeds == tuple(range(10)) and j.rounds == 10_000 for j in new)


@pytest.mark.slow
def test_the_new_controls_run_at_quick_scale_under_both_protocols(tmp_path):
    """The shifted-stream and Q0 single-agent Q controls train and test at quick scale, restart and frozen-greedy."""
    jobs, units = why.plan("quick", version=2)
    keep = {"single shifted stream", "single Q0"}
    jobs = [j for j in jobs if j.label in keep]
    units = [u for u in units if u.job.label in keep]
    log = run_plan(jobs, units, store=TableStore(tmp_path / "t"), cache=why.ResultCache(tmp_path / "c"), workers=0)
    assert set(log["protocol"]) == {"restart", FROZEN_GREEDY} and set(log["decision"]) == keep
    for protocol in ("restart", FROZEN_GREEDY):
        table = mechanism.outcomes(log, protocol)
        assert set(table["training"]) == keep and set(table["judged"]) <= {"learns", "fails", "neither"}


def _with_frozen_greedy(log: pd.DataFrame, steps: int) -> pd.DataFrame:
    """`log` and a frozen-greedy copy of its learning-off rows, every round at `steps` and failing."""
    frozen = log[~log["learn"]].assign(protocol=FROZEN_GREEDY, steps=steps, success=False)
    return pd.concat([log.assign(protocol="restart"), frozen], ignore_index=True)


def test_test_modes_select_their_own_rows_and_never_pool_learning_off_with_frozen_greedy():
    """in_mode and with_mode tell learning off from frozen-greedy (both learn=False); no protocol column: restart."""
    from boxpush.judge import tables as T

    log = _synthetic_study()
    both = _with_frozen_greedy(log, CAP)
    assert len(T.in_mode(both, "learning off")) == len(T.in_mode(log, "learning off")) == (~log["learn"]).sum()
    assert (T.in_mode(both, "frozen-greedy")["steps"] == CAP).all() and not len(T.in_mode(log.drop(
        columns="protocol", errors="ignore"), "frozen-greedy"))
    on, off = log["learn"].sum(), (~log["learn"]).sum()
    assert T.with_mode(both)["test"].value_counts().to_dict() == {"learning on": on, "learning off": off,
                                                                  "frozen-greedy": off}
    assert T.modes_held(both) == list(T.TEST_MODES) and T.modes_held(log) == ["learning on", "learning off"]


def test_the_contest_and_sqkf_tables_keep_a_row_per_test_mode():
    """With frozen-greedy rounds, the contest table and the SQKF verdict get their own rows for them; learning off's
    rows are those of the log without them."""
    import numpy as np

    from boxpush.figures.contest import contest_figure
    from tests.study.test_contest import _contest_log

    log = _contest_log(np.random.default_rng(3))
    table, alone = contest.contest_table(_with_frozen_greedy(log, 5000)), contest.contest_table(log)
    assert table["test"].value_counts().to_dict() == {m: len(alone) // 2 for m in
                                                     ("learning on", "learning off", "frozen-greedy")}
    off = table[table["test"] == "learning off"].reset_index(drop=True)
    pd.testing.assert_frame_equal(off, alone[alone["test"] == "learning off"].reset_index(drop=True))
    assert (table.loc[table["test"] == "frozen-greedy", "success"] == 0).all()
    success = contest_figure(table).axes[0]
    assert len(success.containers) == 2 * 3  # two learners x three modes
    held = _with_frozen_greedy(log[log["decision"] == "tuned single"].assign(decision="single"), 5000)
    sqkf = _with_frozen_greedy(log[log["decision"] == "tuned sqkf"].assign(decision="sqkf"), 100)
    verdict = contest.sqkf_verdict(held, sqkf, 5000, metrics=("steps",), against=("single",))
    assert verdict["test"].tolist() == ["learning on", "learning off", "frozen-greedy"]
    assert verdict.set_index("test").loc["frozen-greedy", "estimate"] == pytest.approx((5000 - 100) / 5000)


def test_the_verdict_tables_and_figure_show_each_test_mode_apart():
    """The co-primary table per mode and the forest plot's panels follow the modes the table holds."""
    from boxpush.figures import verdict as VF
    from boxpush.judge import tables as T

    table = T.coprimary(_with_frozen_greedy(_synthetic_study(), CAP), CAP)
    shown = {m: VF.coprimary_table(table, test=m) for m in T.modes_held(table)}
    assert list(shown) == list(T.TEST_MODES) and all(set(t["test rounds"]) == {m} for m, t in shown.items())
    assert [ax.get_title() for ax in VF.coprimary_figure(table).axes[:3]] == [
        f"test rounds: {m}" for m in T.TEST_MODES]
    assert [ax.get_title() for ax in VF.coprimary_figure(T.coprimary(_synthetic_study(), CAP)).axes[:2]] == [
        "test rounds: learning on", "test rounds: learning off"]


def test_the_pattern_share_reads_each_test_mode_apart():
    """Frozen-greedy rounds get rows of their own; the learning-off shares are those of the log without them."""
    log = _synthetic_study()
    alone = mechanism.pattern_share(log)
    both = mechanism.pattern_share(_with_frozen_greedy(log, CAP))
    assert list(dict.fromkeys(both["learning in tests"])) == ["off", "on", "frozen-greedy"]
    pd.testing.assert_frame_equal(both[both["learning in tests"] != "frozen-greedy"].reset_index(drop=True), alone)
    greedy = both[both["learning in tests"] == "frozen-greedy"]
    assert (greedy["share with the pattern"] == 0).all()  # frozen-greedy single-agent Q stays at the cap here
