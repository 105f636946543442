"""Tests of boxpush.study.contest: the registered tuning budget, the SQKF verdict and the contest."""

import math

import numpy as np
import pandas as pd
import pytest

from boxpush import Config
from boxpush.study import contest


def test_every_trial_draws_the_same_setting_inside_its_registered_ranges():
    """settings() is a pure function of (learner, trial); every value lies in its range; trial 0 is the defaults."""
    for learner, space in contest.SPACES.items():
        assert contest.settings(learner, 0) == {}
        for trial in range(1, 17):
            got = contest.settings(learner, trial)
            assert got == contest.settings(learner, trial)
            Config(algorithm=learner).replace(**dict(contest.overrides(got)))  # a valid config
            for name, spec in space.items():
                if spec[0] == "choice":
                    assert got[name] in spec[1:]
                elif name in got:
                    assert spec[1] * 0.9999 <= got[name] <= spec[2] * 1.0001, (learner, name, got[name])
            if "tau" in got:
                assert 0.99 - 1e-9 <= got["tau_decay"] <= 0.9999 + 1e-9 and got["tau_min"] <= got["tau"]
            if "hysteretic_decrease" in got:
                assert got["hysteretic_decrease"] <= got["hysteretic_increase"] * 1.0001
            if "lenient_min_temp" in got:
                assert got["lenient_min_temp"] <= 0.5 * got["lenient_max_temp"] * 1.0001
    assert contest.settings("team", 1) != contest.settings("team", 2) != contest.settings("single", 2)
    with pytest.raises(ValueError, match="not in the contest"):
        contest.settings("team_noisy", 1)


def test_overrides_are_sorted_and_give_the_learners_parameters_to_the_config():
    """A setting's overrides are sorted pairs; the Config they make holds the learner's parameters."""
    o = contest.overrides({"sqkf_process_var": 0.1, "epsilon": 0.5, "sqkf_observe": "all"})
    assert o == (("epsilon", 0.5), ("sqkf_observe", "all"), ("sqkf_process_var", 0.1)) and contest.overrides({}) == ()
    c = Config(algorithm="sqkf").replace(**dict(o))
    assert c.epsilon == 0.5 and dict(c.params)["sqkf_observe"] == "all"


def test_the_tuning_plan_is_default_plus_trials_per_learner_on_the_validation_family():
    """17 trainings per learner at the tuning scale, each validated on the validation family, learning on."""
    jobs, units = contest.tuning_plan("paper")
    assert len(jobs) == 6 * 17 and len(units) == len(jobs)
    assert {j.seeds for j in jobs} == {(100, 101, 102, 103)} and {j.rounds for j in jobs} == {1000}
    assert {u.family for u in units} == {"validation"} and all(u.learn and u.after for u in units)
    assert jobs[0].label == "single trial 0" and jobs[0].overrides == ()


def test_the_tuning_table_keeps_the_best_so_far_and_breaks_ties_by_steps():
    """best so far never falls; a tie in success goes to fewer steps, then to the earlier trial."""
    rows = [("single trial 0", 0.5, 3000), ("single trial 1", 0.5, 2000), ("single trial 2", 0.4, 1000),
            ("single trial 3", 0.5, 2000)]
    log = pd.DataFrame([{"decision": d, "success": s, "steps": st} for d, s, st in rows])
    t = contest.tuning_table(log)
    assert list(t["best trial so far"]) == [0, 1, 1, 1] and list(t["best so far"]) == [0.5] * 4
    assert contest.tuned(t) == {"single": contest.settings("single", 1)}


def test_the_sqkf_verdict_is_version_twos_c3_rule_against_each_learner():
    """SQKF at the cap against a learner at half of it: effect -0.5 on steps, "not reproduced"; reversed, reproduced."""
    rng = np.random.default_rng(0)
    def log(decision, steps):
        return pd.DataFrame([{"decision": decision, "learn": True, "after": True, "seed": s, "map": m,
                              "steps": steps + rng.integers(0, 10), "success": steps < 5000,
                              "final_distance": 1.0, "start_distance": 2.0, "contact_steps": 0}
                             for s in range(4) for m in range(5)])
    held = pd.concat([log("single", 2500), log("R1", 5000), log("R2", 2500)])
    out = contest.sqkf_verdict(held, log("sqkf", 5000), 5000, metrics=("steps",)).set_index("against")
    assert out.loc["single", "verdict"] == "not reproduced" and math.isclose(out.loc["single", "estimate"], -0.5,
                                                                             abs_tol=0.01)
    assert out.loc["R1", "verdict"] == "inconclusive" or out.loc["R1", "estimate"] == pytest.approx(0, abs=0.01)
    good = contest.sqkf_verdict(held, log("sqkf", 500), 5000, metrics=("steps",)).set_index("against")
    assert good.loc["R1", "verdict"] == "reproduced"


def test_the_quick_contest_runs_and_caches_every_trial(tmp_path):
    """The quick tuning runs every learner's trials into the cache; a second run computes nothing."""
    from boxpush.io.cache import ResultCache
    from boxpush.io.tablestore import TableStore

    cache, store = ResultCache(tmp_path / "cache"), TableStore(tmp_path / "tables")
    log = contest.run_tuning("quick", cache=cache, store=store, workers=0, learners=("single", "sqkf"))
    assert set(log["decision"]) == {f"{a} trial {k}" for a in ("single", "sqkf") for k in range(3)}
    n = len(list((tmp_path / "cache").glob("*.npz")))
    again = contest.run_tuning("quick", cache=cache, store=TableStore(tmp_path / "empty"), workers=0,
                               learners=("single", "sqkf"))
    assert again.equals(log) and len(list((tmp_path / "cache").glob("*.npz"))) == n


def test_the_lenient_figure_draws_one_line_per_probe_in_each_panel():
    """Four panels (success, share greedy, mean T, Q spread), one line per probe."""
    from boxpush.figures.contest import PANELS, lenient_figure

    rounds = np.arange(100, 400, 100)
    trace = pd.concat([pd.DataFrame({"training": name, "rounds": rounds, "success": 0.2, "share greedy": 0.1,
                                     "mean T": 20.0, "Q spread": 1.0}) for name in ("a", "b")])
    fig = lenient_figure(trace)
    assert len(fig.axes) == len(PANELS) == 4 and all(len(ax.lines) == 2 for ax in fig.axes)


def test_the_tuning_figure_draws_a_curve_per_learner():
    """One step curve (best so far) and one set of dots (each trial) per learner."""
    from boxpush.figures.contest import tuning_figure

    rows = [(f"{a} trial {k}", s, 3000) for a, scores in (("single", (0.2, 0.5, 0.3)), ("sqkf", (0.1, 0.1, 0.4)))
            for k, s in enumerate(scores)]
    table = contest.tuning_table(pd.DataFrame([{"decision": d, "success": s, "steps": st} for d, s, st in rows]))
    fig = tuning_figure(table)
    assert len(fig.axes[0].lines) == 4 and list(table["best so far"]) == [0.2, 0.5, 0.5, 0.1, 0.1, 0.4]


def test_the_registered_tuned_settings_are_the_tuning_trials_best():
    """contest.TUNED equals what tuned(tuning_table(...)) gives from the cached paper-scale tuning trials."""
    log = contest.run_tuning("paper", workers=0)
    assert contest.TUNED == contest.tuned(contest.tuning_table(log))


def test_the_contest_plan_trains_every_tuned_learner_and_tests_it_on_every_family():
    """Six trainings of 10 seeds x 10,000 rounds at their tuned settings; each tested on the held-out family
    first, then the exploratory ones, learning on and off, with the confirmatory protocol."""
    from boxpush.study import confirmatory

    jobs, units = contest.contest_plan("paper")
    assert [j.label for j in jobs] == [f"tuned {a}" for a in contest.LEARNERS]
    assert {j.seeds for j in jobs} == {tuple(range(10))} and {j.rounds for j in jobs} == {10_000}
    assert all(dict(j.overrides) == contest.TUNED[j.algo] for j in jobs)
    assert [u.family for u in units[:12]] == ["heldout"] * 12
    assert {u.family for u in units} == {"heldout", "fig6", "ladder", "random11", "obstacles"}
    assert len(units) == 6 * 5 * 2 and all(u.after and u.protocol == confirmatory.PROTOCOL for u in units)
    assert {u.rounds_per_map for u in units} == {confirmatory.ROUNDS_PER_MAP}
    with pytest.raises(ValueError, match="not in the contest"):
        contest.contest_job("team_noisy")


def test_the_quick_contest_runs_end_to_end_and_caches_its_units(tmp_path):
    """run_contest at quick scale tests the tuned learners on its families; a second run reads the cache."""
    from boxpush.io.cache import ResultCache
    from boxpush.io.tablestore import TableStore

    cache = ResultCache(tmp_path / "cache")
    log = contest.run_contest("quick", cache=cache, store=TableStore(tmp_path / "tables"), workers=0,
                              learners=("single", "sqkf"))
    assert set(log["decision"]) == {"tuned single", "tuned sqkf"} and set(log["learn"]) == {True, False}
    assert contest.contest_missing("quick", cache=cache) != []  # the other learners are still missing
    again = contest.run_contest("quick", cache=cache, store=TableStore(tmp_path / "empty"), workers=0,
                                learners=("single", "sqkf"))
    assert again.equals(log)


def _contest_log(rng, learners=("single", "sqkf"), families=("heldout", "random11"), seeds=3, maps=4):
    return pd.DataFrame([{"decision": f"tuned {a}", "family": f, "learn": learn, "after": True, "seed": s, "map": m,
                          "steps": int(rng.integers(100, 5001)), "success": bool(rng.random() < 0.5),
                          "final_distance": 1.0, "start_distance": 2.0, "contact_steps": 0}
                         for a in learners for f in families for learn in (True, False) for s in range(seeds)
                         for m in range(maps)])


def test_the_contest_table_has_seeds_x_maps_intervals_and_measured_memory():
    """One row per learner, family and test mode, held-out first; the interval holds the mean; memory is measured."""
    table = contest.contest_table(_contest_log(np.random.default_rng(1)))
    assert list(table["family"][:4]) == ["heldout"] * 4 and list(table["learner"][:4]) == ["single"] * 2 + ["sqkf"] * 2
    assert (table["success_low"] <= table["success"]).all() and (table["success"] <= table["success_high"]).all()
    assert set(table["seeds"]) == {3} and set(table["maps"]) == {4}
    assert contest.learner_memory("single") == pytest.approx(1.125, rel=1e-3)  # 3 robots x 8192 states x 6 x 8 B
    assert contest.learner_memory("sqkf", {"sqkf_observe": "none"}) < contest.learner_memory("sqkf")


def test_the_contest_figure_draws_every_learner_in_both_test_modes():
    """Success and steps panels: one marker pair per learner (learning on and off); the memory panel one bar each."""
    from boxpush.figures.contest import contest_figure

    fig = contest_figure(contest.contest_table(_contest_log(np.random.default_rng(2))))
    success, steps, memory = fig.axes[:3]
    assert len(success.containers) == 4 and len(memory.patches) == 2
    assert [t.get_text() for t in success.get_yticklabels()] == ["single-agent Q", "SQKF"]


def test_the_best_learner_is_ahead_only_when_its_interval_clears_zero():
    """A learner that always succeeds is best and ahead of a coin flip; two coin flips are tied."""
    log = _contest_log(np.random.default_rng(3), learners=("single", "team", "sqkf"), seeds=8, maps=10)
    log.loc[log["decision"] == "tuned sqkf", "success"] = True
    out = contest.best_learner(log, 5000).set_index("against")
    assert set(out["best"]) == {"sqkf"} and out["ahead"].all() and (out["estimate"] > 0.3).all()
    tied = contest.best_learner(log[log["decision"] != "tuned sqkf"], 5000)
    assert len(tied) == 1 and not tied["ahead"].iloc[0]
