"""Tests of boxpush.evaluation: the fixed-map test protocol of Figs. 6-7."""

import numpy as np
import pandas as pd
import pytest

from boxpush import Config, Map, Tables, evaluate, fig6_map, train

EASY = Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(360, 350))


def test_untrained_robots_fail_on_the_fig6_map():
    """Before training (zero tables) neither learner brings the box home within 5,000 steps."""
    for algo in ("single", "team"):
        ev = evaluate(Tables.zeros(algo), fig6_map(), rounds=2)
        assert (ev.steps == 5000).all() and not ev.success.any()


def test_one_row_per_team_and_round():
    """evaluate returns rounds rows per team, labelled with the team's training seed."""
    res = train("single", [3, 8], 1, Config(max_steps=50))
    ev = evaluate(res.tables, EASY, rounds=3, config=Config(max_steps=300))
    assert len(ev) == 6 and ev.seed.tolist() == [3] * 3 + [8] * 3 and ev["round"].tolist() == [0, 1, 2] * 2


def test_frozen_evaluation_does_not_change_the_tables():
    """learn=False leaves the given tables untouched; every test round starts from them."""
    res = train("team", [1], 1, Config(max_steps=100))
    before = res.tables.q.copy()
    evaluate(res.tables, EASY, rounds=2, learn=False, config=Config(max_steps=200))
    evaluate(res.tables, EASY, rounds=2, learn=True, config=Config(max_steps=200))
    assert np.array_equal(before, res.tables.q)


def test_evaluation_is_deterministic_and_batch_size_free_of_streams():
    """The same call gives the same steps; round r's random streams do not depend on batching."""
    z = Tables.zeros("single")
    a = evaluate(z, EASY, rounds=4, config=Config(max_steps=400))
    b = evaluate(z, EASY, rounds=4, config=Config(max_steps=400))
    assert a.equals(b)
    c = evaluate(z, EASY, rounds=4, config=Config(max_steps=400), batch_size=1)
    assert (c.steps == a.steps).all()


@pytest.mark.parametrize("algo", ["single", "team", "distributed", "hysteretic", "lenient", "sqkf"])
@pytest.mark.parametrize("exploration", ["train", "floor", "greedy"])
def test_batch_size_changes_no_result_of_any_learner(algo, exploration):
    """Trained tables of every learner test the same, round by round, one world at a time or all in one batch."""
    config = Config(max_steps=120, team_tie_break="random" if algo == "team" else "lowest")
    tables = train(algo, [0, 3], rounds=2, config=config).tables
    one = evaluate(tables, fig6_map(), rounds=3, config=config, batch_size=1, exploration=exploration)
    all_ = evaluate(tables, fig6_map(), rounds=3, config=config, batch_size=64, exploration=exploration)
    pd.testing.assert_frame_equal(one, all_)


def test_rounds_to_success_finds_first_window_reaching_the_threshold():
    """The first round whose trailing window of successes reaches the threshold, per seed."""
    import pandas as pd

    from boxpush.evaluation import rounds_to_success

    log = pd.DataFrame({"seed": [1] * 6 + [2] * 6, "round": list(range(6)) * 2,
                        "success": [0, 0, 1, 1, 0, 1] + [0] * 6})
    got = rounds_to_success(log, window=2, threshold=1.0)
    assert got.loc[1] == 3 and np.isnan(got.loc[2])


# --------------------------------------------------------------------------- protocols, contacts (issue 9)

from boxpush.training import make_learner, run_rounds, seed_streams  # noqa: E402

LINE = Map(box_xy=(200, 350), box_angle=0.0, goal_xy=(700, 350))
WALL = Map(box_xy=(200, 350), box_angle=0.0, goal_xy=(800, 350), obstacles=((400, 350, 40),))


def test_greedy_plays_the_greedy_action_every_step():
    """Greedy, frozen: Team Q's zero table plays joint action 0 (all push forward) and every
    round is the same straight push; single-agent Q with a1 best everywhere does the same."""
    cfg = Config(max_steps=400)
    team = evaluate(Tables.zeros("team"), LINE, rounds=3, config=cfg, learn=False, exploration="greedy")
    z = Tables.zeros("single")
    z.q[..., 0] = 1.0  # a1 best in every state for every robot
    single = evaluate(z, LINE, rounds=3, config=cfg, learn=False, exploration="greedy")
    assert team.success.all() and team.steps.nunique() == 1
    assert single.steps.tolist() == team.steps.tolist()
    restart = evaluate(z, LINE, rounds=3, config=cfg, learn=False, exploration="train")
    assert (restart.steps > team.steps).all()  # τ = 0.9 explores: the straight push takes longer


def test_contact_steps_count_the_steps_touching_an_obstacle():
    """Pushing straight into an obstacle, the box touches it from the step it arrives on;
    on an empty map it never does."""
    cfg = Config(max_steps=200)
    zt = Tables.zeros("team")
    free = evaluate(zt, LINE, rounds=1, config=cfg, learn=False, exploration="greedy")
    stuck = evaluate(zt, WALL, rounds=1, config=cfg, learn=False, exploration="greedy")
    assert free.contact_steps.tolist() == [0]
    # gap 400 - 40 - (200 + 60) = 100 units at 2 units per step: contact from step ~50 to the cap
    assert not stuck.success.any() and 140 <= stuck.contact_steps[0] <= 152


def test_counting_contacts_does_not_change_the_rounds():
    """evaluate's contact hook only watches: the rounds equal run_rounds' without it."""
    cfg = Config(max_steps=300, algorithm="single")
    ev = evaluate(Tables.zeros("single"), WALL, rounds=2, config=cfg)
    keys = [[0, 0, 0], [0, 0, 1]]
    streams = seed_streams(keys, cfg)
    log, _ = run_rounds(cfg, make_learner(cfg, 2, streams, Tables.zeros("single", cfg, 2)), keys, streams[0], 1,
                        fixed_map=WALL)
    assert ev.steps.tolist() == log.steps.tolist() and ev.final_distance.tolist() == log.final_distance.tolist()
    assert (ev.contact_steps <= ev.steps).all()


def test_random_scene_tests_are_seeded_and_the_same_for_every_team():
    """scene="random": each test round on a random scene drawn from [seed, round], the same for every team."""
    config = Config(max_steps=3, n_obstacles_train=(11, 11))
    tables = Tables.zeros("team", config, k=2)  # greedy Team Q with zero tables: always joint action 0
    a = evaluate(tables, "random", rounds=2, config=config, seed=5, learn=False, exploration="greedy")
    b = evaluate(tables, "random", rounds=2, config=config, seed=5, learn=False, exploration="greedy")
    pd.testing.assert_frame_equal(a, b)
    # zero tables, greedy, frozen: a team's pushes depend only on the scene, so equal teams push alike
    # (to the last bits, which the worlds' places in the shared pymunk Space may change)
    first, second = (a[a.team == k].reset_index(drop=True) for k in (0, 1))
    np.testing.assert_allclose(first["final_distance"], second["final_distance"], rtol=1e-9)
    c = evaluate(tables, "random", rounds=2, config=config, seed=6, learn=False, exploration="greedy")
    assert c["final_distance"].tolist() != a["final_distance"].tolist()
    with pytest.raises(ValueError, match="random"):
        evaluate(tables, "nowhere", rounds=1, config=config)


def test_test_streams_are_keyed_by_place_under_version_1_and_by_training_seed_under_version_2():
    """team_stream_ids: a team's place in the tables under results version 1, its training seed
    under version 2, and its place again for tables that do not know their seeds."""
    from boxpush.evaluation import team_stream_ids

    tables = train("single", [3, 8, 5], 1, Config(max_steps=10)).tables
    assert team_stream_ids(tables, [2, 0], version=1) == [2, 0]
    assert team_stream_ids(tables, np.array([2, 0]), version=2) == [5, 3]
    assert team_stream_ids(tables.pick(np.array([1])), [0], version=2) == [8]
    assert team_stream_ids(Tables.zeros("single", k=2), [1, 0], version=2) == [1, 0]
