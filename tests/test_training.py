"""Tests of boxpush.training: rounds, logs, traces, determinism and resumable chunks."""

import numpy as np
import pandas as pd
import pytest

from boxpush import Config, ConfigError, Map, Tables, Trainer, train
from boxpush.engine import RESULTS_VERSION
from boxpush.training import seed_streams

SMALL = Config(max_steps=150, sync_rounds=2)


def assert_same(a, b):
    assert np.array_equal(a.tables.q, b.tables.q)
    pd.testing.assert_frame_equal(a.log, b.log)


@pytest.mark.parametrize("algo", ["single", "team"])
def test_same_call_gives_bit_identical_tables_and_log(algo):
    """Two runs with the same seeds and config are identical to the last bit."""
    assert_same(train(algo, [3, 1], 4, SMALL), train(algo, [3, 1], 4, SMALL))


def test_log_has_one_row_per_round_with_the_documented_columns():
    """The log has seed, round, steps, success, return; steps within the limit."""
    res = train("single", [0, 1, 2], 5, SMALL)
    log = res.log
    assert list(log.columns[:5]) == ["seed", "round", "steps", "success", "return"]
    assert len(log) == 15 and log.groupby("seed")["round"].apply(list).tolist() == [list(range(5))] * 3
    assert log.steps.between(1, 150).all()
    assert (log.success == (log.final_distance <= SMALL.goal_tolerance)).all()
    assert res.tables.q.shape == (3, 3, 8192, 6) and res.tables.tau.shape == (3,)


def test_easy_map_is_solved_and_reward_flows():
    """With the goal just ahead, pushing robots reach it and collect positive return."""
    easy = Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(360, 350))
    res = train("single", [0, 1], 3, Config(max_steps=2000, map=easy))
    assert res.log.success.all() and (res.log["return"] > 0).all()


def test_seeds_own_their_scenes_and_robot_streams():
    """A seed's scene and robot generators are the same whatever other seeds run beside it."""
    c = Config()
    a = seed_streams([7], c)
    b = seed_streams([2, 7], c)
    assert a[0][0].random() == b[0][1].random()
    assert np.array_equal(a[1].next()[0], b[1].next()[1])


def test_seeds_run_separately_equal_each_seed_alone():
    """run_seeds_separately makes a seed's result independent of its batch mates."""
    both = train("single", [5, 6], 3, SMALL, run_seeds_separately=True)
    alone = train("single", [6], 3, SMALL)
    assert np.array_equal(both.tables.q[1], alone.tables.q[0])
    pd.testing.assert_frame_equal(both.log[both.log.seed == 6].reset_index(drop=True), alone.log)


@pytest.mark.parametrize("algo", ["single", "team"])
def test_resume_from_state_equals_an_unbroken_run(algo):
    """Stopping after a chunk and restoring its state ends bit-identical to a run never stopped."""
    full = train(algo, [4, 9], 5, SMALL)
    first = Trainer(algo, [4, 9], 5, SMALL)
    first.run_chunk()
    state = first.state()
    second = Trainer(algo, [4, 9], 5, SMALL)
    second.restore(state)
    assert_same(second.run(), full)


def test_trace_records_reward_pose_and_q_of_state():
    """trace_state gives one row per step with reward, pose and Q values of that state."""
    res = train("team", [0], 2, SMALL, trace_state=5)
    tr = res.trace
    assert len(tr) == res.log.steps.sum()
    assert {"seed", "round", "step", "x", "y", "angle", "reward", "state", "q"} <= set(tr.columns)
    assert tr.q.iloc[0].shape == (1, 216)


def test_bad_arguments_are_refused():
    """Unknown algorithms, empty or repeated seeds and non-positive rounds raise ConfigError."""
    for kw in ({"algo": "nash", "seeds": [0]}, {"algo": "single", "seeds": []},
               {"algo": "single", "seeds": [1, 1]}, {"algo": "single", "seeds": [0], "rounds": 0}):
        with pytest.raises(ConfigError):
            train(**{"rounds": 1, **kw})


def test_tau_persists_across_rounds_unless_reset():
    """τ restarts every round by default and carries over when tau_reset_each_round is off."""
    kept = train("single", [0], 3, SMALL.replace(tau_reset_each_round=False))
    reset = train("single", [0], 3, SMALL)
    steps = kept.log.steps.sum()
    assert kept.tables.tau[0] == pytest.approx(max(0.9 * 0.999**steps, SMALL.tau_min))
    last = reset.log.steps.iloc[-1]
    assert reset.tables.tau[0] == pytest.approx(max(0.9 * 0.999**last, SMALL.tau_min))


# Hashes of a short run per results version: version 1's computed with the code of main before
# the learners became a package (commit a71b900), version 2's with the code that made it the
# default; the refactors and every later learner must leave them unchanged.
PINNED_BY_VERSION = {
    1: {"single": {"q": "e76b85b22fa7ae72", "ex": "53406f696b20ad20", "log": "3859bbb7977ed80d",
                   "eval": "9b92934223d180d2"},
        "team": {"q": "29a23c4c15738a9c", "ex": "2188195ccfa8faf3", "log": "5902c4d498851e76",
                 "eval": "9675fed053c46d05"}},
    2: {"single": {"q": "e6a9dfc4d584328a", "ex": "53406f696b20ad20", "log": "74eb2a14674c3694",
                   "eval": "45e09a124dd77827"},
        "team": {"q": "12e0ed8f68477ac2", "ex": "2188195ccfa8faf3", "log": "7a32aa6187e4c224",
                 "eval": "9417a099673a18b9"}},
}
PINNED = PINNED_BY_VERSION[RESULTS_VERSION]


def _digest(*arrays) -> str:
    import hashlib

    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


@pytest.mark.parametrize("algo", ["single", "team"])
def test_short_run_is_bit_identical_to_the_pinned_main_results(algo):
    """2 seeds x 3 rounds of 300 steps, then 2 test rounds: tables, log and test returns hash as pinned."""
    from boxpush import evaluate

    cfg = Config(max_steps=300, sync_rounds=2)
    res = train(algo, [0, 1], rounds=3, config=cfg)
    t, log = res.tables, res.log
    ex = t.tau if algo == "single" else t.visits
    got = {"q": _digest(t.q), "ex": _digest(ex),
           "log": _digest(log[["steps"]].to_numpy(), log["success"].to_numpy(), log["return"].to_numpy(),
                          log["final_distance"].to_numpy()),
           "eval": _digest(evaluate(t, rounds=2, config=cfg)["return"].to_numpy())}
    assert got == PINNED[algo]


def test_tables_config_records_the_rounds_trained():
    """One source of truth: the config of the returned tables says how many rounds were run."""
    assert train("single", [0], rounds=2, config=Config(max_steps=20)).tables.config.rounds == 2


def test_result_copies_unless_handed_over():
    """Trainer.result() is a snapshot that later training leaves alone; handover gives the learner's own arrays."""
    cfg = Config(max_steps=60, sync_rounds=1)
    trainer = Trainer("single", [0], 2, cfg)
    trainer.run_chunk()
    snap = trainer.result()
    kept = snap.tables.q.copy()
    trainer.run_chunk()
    assert np.array_equal(snap.tables.q, kept) and not np.array_equal(trainer.result().tables.q, kept)
    assert trainer.result(handover=True).tables.q is trainer.learner.arrays["q"]


@pytest.mark.parametrize("algo", ["single", "team"])
def test_make_learner_with_teams_gathers_each_worlds_team_without_aliasing(algo):
    """make_learner(teams=) gives world b the arrays of team teams[b], as indexing would, in its own copy."""
    from boxpush.training import make_learner

    config = Config(algorithm=algo, max_steps=30)
    tables = train(algo, [0, 1, 2], 2, config).tables
    teams = np.array([2, 0, 0, 1, 2])
    streams = seed_streams([[0, k, r] for r, k in enumerate(teams)], config)
    gathered = make_learner(config, len(teams), streams, tables, teams=teams)
    indexed = make_learner(config, len(teams), streams, Tables(algo, {n: a[teams] for n, a in tables.arrays.items()},
                                                                config))
    for name, a in tables.arrays.items():
        np.testing.assert_array_equal(gathered.arrays[name], indexed.arrays[name])
        assert not np.shares_memory(gathered.arrays[name], a)
    before = tables.q.copy()
    gathered.arrays["q"][...] = 7.0
    np.testing.assert_array_equal(tables.q, before)


@pytest.mark.parametrize("algo", ["single", "team", "distributed", "hysteretic"])  # lenient never ends early here
def test_worlds_that_finish_early_leave_the_physics_without_changing_a_number(algo, monkeypatch):
    """run_rounds retires a world that has done its rounds; training and tests equal those that keep it."""
    from boxpush import evaluate
    from boxpush.engine.world import Worlds

    config = Config(max_steps=1500, sync_rounds=3, n_obstacles_train=(0, 6), min_start_goal_distance=40)
    runs = []
    for keep in (False, True):
        if keep:
            monkeypatch.setattr(Worlds, "retire", lambda self, k: None)
        res = train(algo, [5, 0, 9, 2], 3, config)
        test = evaluate(res.tables, "random", 3, config, seed=4)
        runs.append((res, test))
    (a, ta), (b, tb) = runs
    assert a.log.groupby("seed").steps.sum().nunique() > 1  # some worlds rested while others ran
    assert ta.groupby("team").steps.sum().nunique() > 1
    pd.testing.assert_frame_equal(a.log, b.log)
    pd.testing.assert_frame_equal(ta, tb)
    for name in a.tables.arrays:
        assert np.array_equal(a.tables.arrays[name], b.tables.arrays[name])


@pytest.mark.parametrize("algo", ["single", "team"])
def test_a_trainer_that_resets_its_worlds_trains_as_one_that_builds_them_anew(algo):
    """A Trainer resets its Worlds between chunks (`Worlds.reset`): over one-round chunks of
    400-step rounds, whose boxes end against walls and obstacles, its log and tables are those of
    a Trainer given new Worlds every chunk, to the bit; and each chunk's log is its rounds' rows."""
    config = Config(max_steps=400, sync_rounds=1)
    kept, fresh = Trainer(algo, [2, 7], 5, config), Trainer(algo, [2, 7], 5, config)
    while not kept.finished:
        kept.run_chunk()
        fresh.worlds = None  # new Worlds for the next chunk
        fresh.run_chunk()
        assert fresh.worlds is not kept.worlds
    assert_same(kept.run(), fresh.run())
    assert [list(c["round"]) for c in kept.chunk_logs] == [[r, r] for r in range(5)]
    assert list(kept.chunk_logs[0]["seed"]) == [2, 7]
