"""Tests of the version-2 verdict's study (boxpush.study.confirmatory) and its judging
(boxpush.judge.verdict_v2.judge_claim; boxpush.judge.tables: coprimary, dashboard), on synthetic
logs and at quick scale on an exploratory family."""

import numpy as np
import pandas as pd
import pytest

from boxpush.io.tablestore import TableStore, tables_key
from boxpush.judge import tables as T
from boxpush.judge import verdict_v2 as V
from boxpush.judge.effects import normalise
from boxpush.study import confirmatory as C
from boxpush.study import multiverse as M

CAP = 5000


def _rounds(decision, algo, after, steps, *, learn=True, protocol="restart", family="f", seeds=4, maps=6,
            success=None, distance=None, rng=None):
    """A synthetic test log: `steps` per round (a number or a function of (seed, map)), success
    when steps < CAP unless given, final distance `distance` (default: 0 on success, else 500)."""
    rows = []
    for s in range(seeds):
        for m in range(maps):
            st = steps(s, m) if callable(steps) else steps
            ok = st < CAP if success is None else success
            d = (0.0 if ok else 500.0) if distance is None else (distance(s, m) if callable(distance) else distance)
            rows.append({"decision": decision, "algo": algo, "family": family, "protocol": protocol, "learn": learn,
                         "after": after, "map": m, "seed": s, "round": 0, "steps": int(st), "success": bool(ok),
                         "final_distance": float(d), "contact_steps": 0, "start_distance": 690.0})
    return pd.DataFrame(rows)


def test_plan_tests_every_training_with_learning_on_and_off_and_zero_tables_for_the_baselines():
    """Each training is tested after training with learning on and off; the four baselines also
    with zero tables; every unit is on the chosen family under the restart protocol."""
    jobs, units = C.plan("quick", "random11", version=1)
    assert [j.label for j in jobs] == list(C.TRAININGS)
    befores = {u.job.label for u in units if not u.after}
    assert befores == set(C.BASELINES) and len(units) == 2 * len(jobs) + 2 * len(C.BASELINES)
    assert {(u.family, u.protocol) for u in units} == {("random11", "restart")}
    assert C.plan("paper")[1][0].family == "heldout"


def test_trainings_that_equal_a_version_1_decision_share_its_stored_tables():
    """R1, R2 and R2's remedy are version 1's decisions' trainings (the same table keys);
    R3 differs from R1 only by the team's shared draw, and has its own key."""
    same = {"R1": "GLIE c/n(s) (p = 1)", "R2": "baseline", "R2 remedy": "more exploration"}
    for label, decision in same.items():
        assert tables_key(C.training_job(label)) == tables_key(M.training_job("team", decision))
    assert tables_key(C.training_job("single")) == tables_key(M.training_job("single", "baseline"))
    assert tables_key(C.training_job("R3")) != tables_key(C.training_job("R1"))
    assert C.training_job("R3").config().team_exploration == "team"
    with pytest.raises(ValueError, match="unknown"):
        C.training_job("R4")


def test_an_obvious_improvement_is_reproduced_and_a_small_real_one_is_smaller_than_claimed():
    """C1 on steps: 5,000 -> 1,000 in every cell is reproduced; 5,000 -> 4,500 is real but below the margin."""
    rng = np.random.default_rng(0)
    before = normalise(_rounds("single", "single", False, lambda s, m: 4990 + rng.integers(0, 10)), CAP)
    for after_steps, expected in ((1000, "reproduced"), (4500, "smaller than claimed")):
        after = normalise(_rounds("single", "single", True, lambda s, m, a=after_steps: a + 50 * m), CAP)
        got = V.judge_claim("single improves", {"single before": before, "single after": after})
        assert got["verdict"] == expected and got["ci_low"] <= got["estimate"] <= got["ci_high"]


def test_the_level_rule_judges_final_distance_when_both_conditions_sit_at_the_cap():
    """C2: both at the cap with distance unchanged is reproduced (judged on distance); trained
    Team Q that succeeds is not reproduced (judged on steps)."""
    before = normalise(_rounds("R1", "team", False, CAP, distance=lambda s, m: 400 + m), CAP)
    stuck = normalise(_rounds("R1", "team", True, CAP, distance=lambda s, m: 400 + m + s), CAP)
    got = V.judge_claim("team flat", {"team before": before, "team after": stuck})
    assert (got["metric"], got["verdict"]) == ("distance", "reproduced")
    assert got["success_high"] <= V.LEVEL_SUCCESS and got["steps_low"] >= V.LEVEL_STEPS
    learns = normalise(_rounds("R1", "team", True, lambda s, m: 1500 + 10 * m), CAP)
    got = V.judge_claim("team flat", {"team before": before, "team after": learns})
    assert (got["metric"], got["verdict"]) == ("steps", "not reproduced") and got["success_low"] > V.LEVEL_SUCCESS
    half = normalise(_rounds("R1", "team", False, lambda s, m: CAP if m % 2 else 3000), CAP)
    got = V.judge_claim("team flat", {"team before": half, "team after": learns})
    assert (got["metric"], got["verdict"]) == ("steps", "not reproduced")


def test_the_remedy_is_judged_against_the_readings_own_training_not_zero_tables():
    """C4: a remedy that does as well as the baseline training is not an improvement, however far
    both are above zero tables."""
    baseline = normalise(_rounds("R2", "team", True, lambda s, m: 1000 + 10 * m + s), CAP)
    remedy = normalise(_rounds("R2 remedy", "team", True, lambda s, m: 1000 + 10 * m + (s * 7) % 4), CAP)
    got = V.judge_claim("team improves", {"team baseline after": baseline, "team after": remedy})
    assert got["verdict"] == "not reproduced" and abs(got["estimate"]) < 0.01


def test_the_dashboard_merges_worlds_whose_rounds_are_identical():
    """Team Q's floor and restart worlds with the same rounds count once (worlds = 2), while
    single-agent Q's, whose rounds differ between them, stay two."""
    parts = []
    for protocol in ("floor", "restart"):
        shift = 100 if protocol == "floor" else 0
        parts += [_rounds("baseline", "single", False, CAP, protocol=protocol),
                  _rounds("baseline", "single", True, lambda s, m, k=shift: 1000 + k + m, protocol=protocol),
                  _rounds("baseline", "team", False, CAP, protocol=protocol),
                  _rounds("baseline", "team", True, lambda s, m: 2000 + m, protocol=protocol)]
    board = T.dashboard(pd.concat(parts, ignore_index=True), CAP, decisions=M.DECISIONS)
    team = board[board["claim"] == "team flat"]
    single = board[board["claim"] == "single improves"]
    assert len(team) == 1 and team["worlds"].iloc[0] == 2 and "restart" in team["same as"].iloc[0]
    assert len(single) == 2 and (single["worlds"] == 1).all()
    counts = T.outcome_counts(board).set_index("claim")
    assert counts.loc["team flat", "distinct worlds"] == 1 and counts.loc["team flat", "grid worlds"] == 2


@pytest.mark.slow
def test_the_study_runs_at_quick_scale_on_an_exploratory_family(tmp_path):
    """The quick confirmatory study on random11 trains, tests and gives a co-primary table with
    C1, C2-C4 per reading, learning on and off, each with an outcome of version 2."""
    log = C.run("quick", "random11", workers=0, store=TableStore(tmp_path / "t"), cache=tmp_path / "c")
    three = {C.THREE_TIMES} if C.RESULTS_VERSION >= C.SECOND_ROUND else set()  # R2's 3x, planned from version 2
    assert set(log["decision"]) == set(C.TRAININGS) | three and set(log["family"]) == {"random11"}
    table = T.coprimary(log, CAP)
    on_off = table[table["co_primary"] & table["test"].isin(["learning on", "learning off"])]
    assert len(on_off) == 2 * (1 + 3 * 3) and set(table["verdict"]) <= set(V.OUTCOMES)
    assert (~table["co_primary"]).sum() == 2 * len(three)  # R2's 3x against R2, learning on and off
    again = C.run("quick", "random11", workers=0, store=TableStore(tmp_path / "t"), cache=tmp_path / "c")
    pd.testing.assert_frame_equal(log, again)  # from the cache, the same rows


def _synthetic_study():
    """A confirmatory log of every training on 4 seeds x 6 maps, single-agent Q learning and
    Team Q stuck at the cap under every reading."""
    parts = [_rounds("single", "single", False, CAP, learn=lrn) for lrn in (True, False)]
    parts += [_rounds("single", "single", True, lambda s, m: 1200 + 30 * m + 7 * s, learn=lrn) for lrn in (True, False)]
    for label in C.TRAININGS:
        if label == "single":
            continue
        for lrn in (True, False):
            parts.append(_rounds(label, "team", True, CAP, learn=lrn, distance=lambda s, m: 400.0 + m))
            if label in C.BASELINES:
                parts.append(_rounds(label, "team", False, CAP, learn=lrn, distance=lambda s, m: 400.0 + m))
    return pd.concat(parts, ignore_index=True)


def test_the_coprimary_table_and_its_answer_on_a_clear_synthetic_study():
    """Single-agent Q 5,000 -> ~1,300 steps and Team Q stuck at the cap: C1 and C3 reproduced, C2
    reproduced by the level rule on distance, C4 not reproduced, under every reading; the answer
    has a line for C1 and one per reading that says so."""
    table = T.coprimary(_synthetic_study(), CAP)
    co = table[table["co_primary"]]
    assert set(co.loc[co["claim"] == "single improves", "verdict"]) == {"reproduced"}
    assert set(co.loc[co["claim"] == "single better", "verdict"]) == {"reproduced"}
    flat = co[co["claim"] == "team flat"]
    assert set(flat["verdict"]) == {"reproduced"} and set(flat["metric"]) == {"distance"} and len(flat) == 6
    assert set(co.loc[co["claim"] == "team improves", "verdict"]) == {"not reproduced"}
    lines = T.answer(table)
    assert len(lines) == 4 and lines[0].startswith("C1") and "reproduced with learning on" in lines[0]
    assert all(f"Team Q under {r}" in line for r, line in zip(("R1", "R2", "R3"), lines[1:]))


def test_the_forest_plot_and_the_specification_curve_draw_every_comparison_inside_the_figure():
    """coprimary_figure has a row per comparison in both panels; specification_curve a point per
    distinct world and a row per value of each world dimension; no text outside either figure."""
    from boxpush.figures import verdict as VF
    from boxpush.figures.plotting import texts_outside

    table = T.coprimary(_synthetic_study(), CAP)
    fig = VF.coprimary_figure(table)
    assert len(fig.axes[0].get_yticklabels()) == len(table) // 2 and not texts_outside(fig)
    parts = []
    for f, p in (("f", "floor"), ("f", "restart"), ("g", "floor"), ("g", "restart")):
        shift = 100 * (f == "g") + 50 * (p == "floor")  # single-agent Q's rounds differ in every world
        for algo, after, steps in (("single", False, CAP), ("single", True, lambda s, m, k=shift: 1000 + 90 * m + k),
                                   ("team", False, CAP), ("team", True, lambda s, m: 2000 + m)):
            parts.append(_rounds("baseline", algo, after, steps, protocol=p, family=f))
    board = T.dashboard(pd.concat(parts, ignore_index=True), CAP, decisions=M.DECISIONS)
    fig = VF.specification_curve(board, "single improves")
    top, bottom = fig.axes[:2]
    points = sum(len(line.get_xdata()) for line in top.lines if line.get_marker() == "o")
    assert points == (board["claim"] == "single improves").sum()
    assert len(bottom.get_yticklabels()) == 2 + 2 + 1 + 1 and not texts_outside(fig)


def test_r2s_3x_training_is_the_multiverses_and_is_tested_on_the_heldout_family():
    """R2's "3x training" is the multiverse's own job (the same stored tables), 3x the rounds,
    tested on the held-out family with learning on and off, in the study's plan from version 2 on only."""
    [job], units = C.three_times_plan("paper")
    assert job == M.training_job("team", "3x training", "paper") and job.rounds == 30_000
    assert {(u.family, u.learn, u.after) for u in units} == {("heldout", True, True), ("heldout", False, True)}
    assert C.THREE_TIMES not in {j.label for j in C.plan("paper", version=1)[0]}
    jobs, planned = C.plan("paper", version=2)
    assert C.THREE_TIMES in {j.label for j in jobs}
    assert set(units) <= set(planned) and C.THREE_TIMES not in {j.label for j in C.plan("paper", trainings=["R2"],
                                                                                           version=2)[0]}


def test_the_conditions_are_the_judges_test_modes_named_by_the_studys_protocols():
    """The confirmatory study's test conditions are `judge.tables.TEST_MODES`, whose protocols are the study's own."""
    assert C.CONDITIONS is T.TEST_MODES
    assert T.TEST_MODES == {"learning on": (C.PROTOCOL, True), "learning off": (C.PROTOCOL, False),
                            "frozen-greedy": (M.FROZEN_GREEDY, False)}
