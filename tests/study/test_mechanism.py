"""Tests of boxpush.study.mechanism: what trained Team Q tables have tried of the joint space."""

import numpy as np
import pytest

from boxpush import Config, Tables, train
from boxpush.study.mechanism import joint_coverage


def test_joint_coverage_counts_the_pairs_written_in_visited_states():
    """Tried = not +0.0 (a written -0.0 counts); only visited states are counted; one row per seed."""
    config = Config(algorithm="team", n_robots=2)
    q = np.zeros((2, 1, 5, 36))
    visits = np.zeros((2, 5), np.int64)
    q[0, 0, 0, :4] = 1.0          # seed 0, state 0: 4 tried
    q[0, 0, 1, :] = 2.0           # state 1: all 36
    q[0, 0, 1, 0] = -0.0
    q[0, 0, 3, :9] = 3.0          # state 3 never visited: not counted
    visits[0, :2] = (7, 3)
    visits[1, 4] = 1              # seed 1: one visited state, nothing tried
    out = joint_coverage(Tables("team", {"q": q, "visits": visits}, config, (10, 11)), "toy")
    a, b = out.iloc[0], out.iloc[1]
    assert (a["seed"], a["visited states"], a["joint actions tried (median)"]) == (10, 2, 20.0)
    assert a["states with all tried"] == 0.5 and a["visits n(s) (median)"] == 5.0
    assert a["share tried"] == pytest.approx(20 / 36)
    assert (b["visited states"], b["joint actions tried (mean)"]) == (1, 0.0) and set(out["training"]) == {"toy"}


def test_joint_coverage_of_a_short_training_is_at_most_the_steps_taken():
    """After a short Team Q training no more pairs are tried than steps were taken, and some are."""
    res = train("team", [0], rounds=2, config=Config(max_steps=50))
    out = joint_coverage(res.tables)
    tried = out["joint actions tried (mean)"].iloc[0] * out["visited states"].iloc[0]
    assert 0 < tried <= res.log["steps"].sum()
    with pytest.raises(ValueError, match="Team Q"):
        joint_coverage(train("single", [0], rounds=1, config=Config(max_steps=20)).tables)


# --------------------------------------------------------------------------- the mechanism study

import pandas as pd  # noqa: E402

from boxpush.study import mechanism, why  # noqa: E402


def test_the_learning_rule_is_the_registered_one():
    """learns: gain >= 0.1 with its interval above 0; fails: trained success <= 5% with the top below 10%."""
    assert mechanism.judge_learning((0.1, 0.01, 0.2), (0.5, 0.4, 0.6)) == "learns"
    assert mechanism.judge_learning((0.1, -0.01, 0.2), (0.5, 0.4, 0.6)) == "neither"
    assert mechanism.judge_learning((0.0, 0.0, 0.0), (0.05, 0.0, 0.09)) == "fails"
    assert mechanism.judge_learning((0.0, 0.0, 0.0), (0.05, 0.0, 0.10)) == "neither"


def _outcome(label, judged):
    return {"training": label, "judged": judged}


def test_prediction_one_is_supported_refuted_or_inconclusive_per_team_size():
    """Per n: every p <= 1/n learns and p >= 2/n fails -> supported; a low p failing or a high p learning -> refuted."""
    rows = [_outcome("n=2 p=1", "fails"), _outcome("n=2 p=1/2", "learns"), _outcome("n=2 p=1/3", "learns"),
            _outcome("n=2 p=2/3", "learns"),  # between 1/n and 2/n: either way
            _outcome("n=3 p=1", "fails"), _outcome("n=3 p=2/3", "fails"), _outcome("n=3 p=1/3", "fails"),
            _outcome("n=4 p=1", "fails"), _outcome("n=4 p=1/4", "neither"), _outcome("single", "learns")]
    out = mechanism.judge_boundary(pd.DataFrame(rows)).set_index("n")
    assert out.loc[2, "prediction 1"] == "supported" and out.loc[2, "largest p that learns"] == "2/3"
    assert out.loc[3, "prediction 1"] == "refuted" and out.loc[3, "largest p that learns"] == "none"
    assert out.loc[4, "prediction 1"] == "inconclusive" and list(out.index) == [2, 3, 4]


def test_coverage_reads_the_tries_and_the_steps_taken_at_a_low_epsilon():
    """all tried >= k over visited states; steps at ε = c/k^p < 0.01 counted exactly from n(s) (p = 1: past 100)."""
    config = Config(algorithm="team_counted", n_robots=2, glie_exponent=1.0)
    tries = np.zeros((1, 3, 36), np.int32)
    tries[0, 0] = 2                      # state 0: every pair twice (72 visits)
    tries[0, 1, :5] = 60                 # state 1: 5 pairs, 300 visits: 200 of them at ε < 0.01
    visits = tries.sum(axis=-1).astype(np.int64)
    tables = Tables("team_counted", {"q": np.zeros((1, 1, 3, 36)), "visits": visits, "tries": tries}, config, (4,))
    row = mechanism.coverage(tables, "toy").iloc[0]
    assert row["visited states"] == 2 and row["all tried >= 1"] == 0.5 and row["all tried >= 5"] == 0.0
    assert row["steps with eps < 0.01"] == pytest.approx(200 / 372)
    assert row["... at states with an untried pair"] == pytest.approx(200 / 372)
    hist = mechanism.tries_histogram(tables)
    hist = pd.Series(hist["share of pairs"].to_numpy(),
                     index=[mechanism.tries_label(a, b) for a, b in zip(hist["from"], hist["to"])])
    assert hist["0"] == pytest.approx(31 / 72) and hist["2-9"] == pytest.approx(36 / 72) and hist.sum() == 1


def test_the_pattern_share_counts_cells_showing_the_whole_fig_6_7_pattern():
    """A cell shows the pattern when single-agent Q goes from >= 4,000 to <= 1,500 steps and Team Q stays >= 4,750."""
    rows = []
    for seed in range(2):
        for m in range(2):
            good = (seed, m) != (1, 1)
            for decision, before, after in (("single", 5000, 900 if good else 2000), ("R1", 5000, 5000)):
                for a, steps in ((False, before), (True, after)):
                    rows.append({"learn": True, "decision": decision, "after": a, "seed": seed, "map": m,
                                 "steps": steps})
    out = mechanism.pattern_share(pd.DataFrame(rows), readings=("R1",)).iloc[0]
    assert out["share with the pattern"] == 0.75 and out["cells"] == 4 and out["share, team only"] == 1.0


def test_stillness_traces_rounds_and_counts_resting_steps_touching_an_obstacle():
    """One traced round per (team, map): steps match the round, rest <= steps, touching rest <= rest, spell <= that."""
    from boxpush.study.maps import test_maps

    res = train("team", [0, 1], rounds=1, config=Config(max_steps=200))
    out = mechanism.stillness(res.tables, test_maps()["random11"][:2], label="toy")
    assert len(out) == 4 and set(out["training"]) == {"toy"}
    assert (out["steps"] <= 200).all() and (out["at rest"] <= out["steps"]).all()
    assert (out["at rest touching"] <= out["at rest"]).all() and (out["longest spell"] <= out["at rest touching"]).all()
    assert ((0 < out["eps (mean)"]) & (out["eps (mean)"] <= 1)).all()  # Team Q: GLIE's ε at each step


def test_the_study_plans_the_noisy_team_only_once_single_q_gave_its_rate(tmp_path):
    """Planned against an empty cache the study has no noisy job; run through the quick results cache
    (build/quick/cache, which notebook 10 then reads), the noisy job appears once the probe's rate is cached."""
    from boxpush.io.cache import ResultCache, default_cache
    from boxpush.io.tablestore import TableStore

    empty = TableStore(tmp_path / "tables"), ResultCache(tmp_path / "cache")
    jobs, units = why.plan("quick", store=empty[0], cache=empty[1], version=1)  # the first round's plan
    assert len(jobs) == 15 + 1 + 3 + 2 + 1 and len(units) == 2 * len(jobs)
    assert not any(j.algo == "team_noisy" for j in jobs) and why.measured_noise(*empty, "quick") is None
    cache = ResultCache(default_cache("quick"))
    log = why.run("quick", cache=cache, workers=0)
    noise = why.measured_noise(TableStore(tmp_path / "empty"), cache, "quick")
    assert 0 < noise < 1 and "n=3 p=1 + peer noise" in set(log["decision"])
    assert why.missing("quick", store=TableStore(tmp_path / "empty"), cache=cache) == []  # (the rate is cached)
    assert set(mechanism.outcomes(log)["judged"]) <= {"learns", "fails", "neither"}
    got = why.derived("quick", store=TableStore(tmp_path / "empty"), cache=cache, needed=False)  # from the cache alone
    counted = {j.label for j in why.plan("quick", store=TableStore(tmp_path / "empty"), cache=cache)[0]
               if j.algo == "team_counted"}  # this version's plan (version 2 adds the second round's controls)
    assert set(got["coverage"]["training"]) == counted | {"n=3 p=1 + peer noise"}
    assert set(got["stillness"]["training"]) == set(why.TRACED) and len(got["probe"]) == 2


def test_the_traced_epsilon_is_the_c_library_pow_of_the_visit_about_to_be_counted():
    """The recorder's ε is c / pow(n(s) + 1, p) by math.pow (as the kernels), summed over active worlds only."""
    import math
    from types import SimpleNamespace

    visits = np.array([[0, 7, 41], [123456, 2, 9]], dtype=np.int64)
    learner = SimpleNamespace(arrays={"visits": visits}, act=lambda s, active: "acted")
    config = Config(glie_exponent=1 / 3)
    sums, low = mechanism.epsilon_recorder(learner, config)
    assert learner.act(np.array([2, 0]), np.array([True, False])) == "acted"
    assert learner.act(np.array([1, 0]), np.array([True, True])) == "acted"
    want0 = 1.0 / math.pow(42.0, 1 / 3) + 1.0 / math.pow(8.0, 1 / 3)
    assert sums.tolist() == [want0, 1.0 / math.pow(123457.0, 1 / 3)] and low.tolist() == [0, 0]


def test_a_probe_entry_is_read_with_its_schema_and_values_or_not_at_all(tmp_path, capsys):
    """A cached probe entry without its columns, of other seeds, or with more non-greedy actions than actions
    (a share of 2) is named in one stderr line and not used: no rate, no noisy Team Q job planned (it used to
    give KeyError 'actions', or a ConfigError when the noise was set); a sound one gives its share."""
    from boxpush.io.cache import ResultCache

    job = why.probe_job("quick")
    seeds = np.asarray(job.seeds, np.int64)
    good = pd.DataFrame({"seed": seeds, "actions": np.full(len(seeds), 40), "non_greedy": np.full(len(seeds), 10)})
    bad = {"no actions column": good.drop(columns="actions"), "other seeds": good.assign(seed=seeds + 100),
           "share of 2": good.assign(non_greedy=good["actions"] * 2), "no action": good.assign(actions=0)}
    for i, (case, frame) in enumerate([*bad.items(), ("sound", good)]):
        cache = ResultCache(tmp_path / str(i))
        path = cache.put(why.probe_key("quick"), {"probe": frame}, {"kind": "why-probe"}, job.config().to_dict())
        noise = why.measured_noise(None, cache, "quick", cached_only=True)
        planned = [j.algo for j in why.plan("quick", cache=cache)[0]]
        err = capsys.readouterr().err.strip().splitlines()
        if case == "sound":
            assert noise == 0.25 and "team_noisy" in planned and err == [], err
        else:
            assert noise is None and "team_noisy" not in planned, case
            assert len(err) == 1 and f"{path} is not used" in err[0], (case, err)


def _outcome_rows():
    """Three trainings' `mechanism.outcomes` rows, one per registered judgement."""
    return pd.DataFrame([{"training": t, "success before": b, "success after": a, "after low": a - 0.1,
                          "after high": a + 0.1, "gain": a - b, "gain low": a - b - 0.1, "gain high": a - b + 0.1,
                          "judged": j}
                         for t, b, a, j in (("single", 0.1, 0.6, "learns"), ("n=3 p=1", 0.01, 0.0, "fails"),
                                            ("n=3 p=1 R'", 0.3, 0.35, "neither"))])


def test_the_ablation_figure_draws_one_row_per_training_present():
    """Questions 3 and 4: a row per training asked for and present (a missing one is skipped), its gain written."""
    from boxpush.figures.mechanism import ablation_figure

    fig = ablation_figure(_outcome_rows(), ["single", "not run", "n=3 p=1 R'"], "t")
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["single", "n=3 p=1 R'"]
    assert any("+0.500" in t.get_text() and "learns" in t.get_text() for t in ax.texts)


def test_the_stillness_and_pattern_figures_draw_their_rows():
    """Question 3's stillness bars (touching + free = at rest) and question 5's bar per reading and protocol."""
    from boxpush.figures.mechanism import pattern_figure, stillness_figure

    summary = pd.DataFrame({"training": ["n=3 p=1", "single"], "share of steps at rest": [0.95, 0.2],
                            "share at rest touching": [0.08, 0.1]})
    bars = stillness_figure(summary).axes[0].patches
    assert [round(b.get_width(), 6) for b in bars] == [0.08, 0.1, 0.87, 0.1]
    shares = pd.DataFrame({"reading": ["R1", "R2"], "learning in tests": ["on", "on"],
                           "share with the pattern": [0.03, 0.0], "low": [0.005, 0.0], "high": [0.07, 0.0],
                           "share, single only": [0.04, 0.03], "share, team only": [0.9, 0.08]})
    ax = pattern_figure(shares).axes[0]
    assert [round(b.get_height(), 6) for b in ax.patches] == [0.03, 0.0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["R1\nlearning on", "R2\nlearning on"]
