"""Tests of boxpush.study.rerank: the contest's registered ranking rule under every test mode, and
the four best learners at 20 seeds."""

import numpy as np
import pandas as pd

from boxpush.study import contest, rerank
from boxpush.study.multiverse import FROZEN_GREEDY


def _log(rng, learners=("single", "team", "sqkf"), modes=(("restart", True), ("restart", False)), seeds=6, maps=8,
         seed0=0) -> pd.DataFrame:
    """A contest log on the held-out family: success a coin flip, steps at random."""
    return pd.DataFrame([{"decision": f"tuned {a}", "family": "heldout", "protocol": p, "learn": learn, "after": True,
                          "seed": s, "map": m, "steps": int(rng.integers(100, 5001)),
                          "success": bool(rng.random() < 0.5),
                          "final_distance": 1.0, "start_distance": 2.0, "contact_steps": 0}
                         for a in learners for p, learn in modes for s in range(seed0, seed0 + seeds)
                         for m in range(maps)])


def test_each_test_mode_is_ranked_by_the_registered_rule_on_its_own_rows():
    """A learner that always succeeds with learning off only is best there, not with learning on;
    frozen-greedy rows, once present, get their own ranking."""
    log = _log(np.random.default_rng(0), modes=(("restart", True), ("restart", False), ("frozen-greedy", False)))
    off = (log["protocol"] == "restart") & ~log["learn"]
    log.loc[off & (log["decision"] == "tuned sqkf"), "success"] = True
    log.loc[(log["protocol"] == "frozen-greedy") & (log["decision"] == "tuned single"), "success"] = True
    out = rerank.rankings(log, 5000)
    best = out.groupby("test", sort=False)["best"].first()
    assert best["learning off"] == "sqkf" and best["frozen-greedy"] == "single" and best["learning on"] != "sqkf"
    assert out[out["test"] == "learning off"]["ahead"].all()
    assert len(out) == 3 * 2


def test_top_orders_learners_by_held_out_success_with_learning_on():
    """The best four by mean success over (seed, map) cells, best first."""
    log = _log(np.random.default_rng(1), learners=("single", "team", "sqkf", "lenient", "hysteretic"))
    on = log["learn"]
    for a, p in (("team", 1.0), ("single", 0.9), ("hysteretic", 0.8), ("sqkf", 0.7), ("lenient", 0.1)):
        cut = np.random.default_rng(2).random(int((on & (log["decision"] == f"tuned {a}")).sum())) < p
        log.loc[on & (log["decision"] == f"tuned {a}"), "success"] = cut
    assert rerank.top(log) == ("team", "single", "hysteretic", "sqkf")


def test_the_twenty_seed_plan_adds_seeds_ten_to_nineteen_at_the_tuned_settings():
    """Four trainings at the contest's tuned settings and rounds, seeds 10-19, tested on the held-out family
    as the contest tests (learning on and off); the contest's seeds and these make 20."""
    jobs, units = rerank.more_seeds_plan("paper")
    assert [j.label for j in jobs] == [contest.tuned_label(a) for a in rerank.TOP_FOUR]
    assert all(j.seeds == tuple(range(10, 20)) and j.rounds == 10_000 for j in jobs)
    best = rerank.TOP_FOUR[0]
    assert set(contest.contest_job(best).seeds) | set(jobs[0].seeds) == set(range(20))
    assert jobs[0].overrides == contest.contest_job(best).overrides
    assert {(u.family, u.learn) for u in units} == {("heldout", True), ("heldout", False)} and len(units) == 8


def test_twenty_seeds_ranks_the_contests_seeds_and_the_added_ones_together():
    """The ranking reads seeds 0-5 of the contest and 6-11 added, for the four learners only."""
    rng = np.random.default_rng(4)
    contest_log = _log(rng, learners=("single", "team", "sqkf", "hysteretic", "lenient"))
    more = _log(rng, learners=rerank.TOP_FOUR, seed0=6)
    out = rerank.twenty_seeds(contest_log, more, 5000)
    assert set(out["best"]) | set(out["against"]) == set(rerank.TOP_FOUR)
    assert len(out) == 2 * 3


def test_the_second_round_plans_nothing_under_version_1_and_both_parts_under_version_2():
    """Version 2 plans every contest learner frozen-greedy on its own tables and the top four at seeds 10-19."""
    assert rerank.plan("paper", version=1) == ([], [])
    jobs, units = rerank.plan("paper", version=2)
    greedy = [u for u in units if u.protocol == FROZEN_GREEDY]
    assert [u.job for u in greedy] == [contest.contest_job(a, "paper") for a in contest.LEARNERS]
    assert {u.learn for u in greedy} == {False} and {u.family for u in units} == {"heldout"}
    added = [j for j in jobs if j.seeds == rerank.MORE_SEEDS["paper"]]
    assert [j.label for j in added] == [contest.tuned_label(a) for a in rerank.TOP_FOUR]
    assert len(units) == len(greedy) + 2 * len(added)


def test_the_registered_top_four_are_the_cached_contests_best():
    """rerank.TOP_FOUR equals top() of the cached paper-scale contest."""
    assert rerank.TOP_FOUR == rerank.top(contest.run_contest("paper", workers=0))
