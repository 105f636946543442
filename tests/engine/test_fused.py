"""Tests of boxpush.engine.fused: the fused step loop computes what the step-by-step loop computes."""

import numpy as np
import pandas as pd
import pytest

from boxpush import Config, Map, evaluate, train, training
from boxpush.engine.dynamic import Turnover
from boxpush.engine.fused import FusedLoop
from boxpush.engine.kernels import SimulationError
from boxpush.engine.world import Worlds, random_map
from boxpush.learners import get_learner
from boxpush.training import make_learner, seed_streams

SMALL = Config(max_steps=120, sync_rounds=3)


def _same_tables(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k]), k


@pytest.mark.parametrize("algo, config", [
    ("single", SMALL),
    ("single", SMALL.replace(tau_reset_each_round=False)),
    ("team", SMALL),
    ("team", SMALL.replace(team_tie_break="random")),
    ("team", SMALL.replace(n_robots=2, glie_c=0.3)),
    ("hysteretic", SMALL),
    ("distributed", SMALL),
    ("lenient", SMALL),
])
def test_training_is_bit_identical_to_the_step_by_step_loop(algo, config, both_loops):
    """Tables, exploration state and log of a training run equal the step-by-step loop's, bit for bit."""
    fused, plain = both_loops(lambda: train(algo, [4, 0, 9], 7, config))
    _same_tables(fused.tables.arrays, plain.tables.arrays)
    pd.testing.assert_frame_equal(fused.log, plain.log)
    assert len(fused.log) == 21 and fused.log.steps.max() == config.max_steps  # rounds end both ways


@pytest.mark.parametrize("turnover", [0.0, 0.05])
def test_a_step_that_needs_more_draws_than_are_left_refills_mid_step_as_before(monkeypatch, both_loops, turnover):
    """Lenient Q reads two draws a step: with an odd buffer a step straddles a refill, and equals the slow loop
    (in the dynamic world too, where such a step replaces obstacles between its push and its observation)."""
    from boxpush.learners import RobotStreams

    class Odd(RobotStreams):
        def __init__(self, generators):
            super().__init__(generators, block=7)

    monkeypatch.setattr(training, "RobotStreams", Odd)
    straddling = []
    real = FusedLoop.plain_step
    monkeypatch.setattr(FusedLoop, "plain_step", lambda self, *a: straddling.append(1) or real(self, *a))
    fused, plain = both_loops(lambda: train("lenient", [3, 8], 4, SMALL.replace(obstacle_turnover=turnover)))
    _same_tables(fused.tables.arrays, plain.tables.arrays)
    pd.testing.assert_frame_equal(fused.log, plain.log)
    assert len(straddling) > 10


DYNAMIC = Config(max_steps=300, sync_rounds=2, obstacle_turnover=0.05, n_obstacles_train=(11, 11))
"""A dynamic world where a round of 300 pushes sees ~165 turnovers (11 obstacles, λ = 0.05)."""


@pytest.mark.parametrize("algo, contacts", [("single", True), ("team", True), ("lenient", False)])
def test_the_dynamic_world_is_bit_identical_to_the_step_by_step_loop(algo, contacts, monkeypatch, both_loops):
    """At λ > 0 training (tables, log), every obstacle's replacement (where, when: the box's pose then) and test
    rounds with their contact counts equal the step-by-step loop's, bit for bit, with turnovers many times a round."""
    moves = []
    real = Worlds.move_obstacle

    def spy(self, k, j, obstacle):
        moves.append((k, j, obstacle, tuple(self.box_xy[k]), float(self.box_angle[k])))
        return real(self, k, j, obstacle)

    monkeypatch.setattr(Worlds, "move_obstacle", spy)

    def run():
        moves.clear()
        res = train(algo, [4, 0, 9], 5, DYNAMIC)
        trained = list(moves)
        tested = evaluate(res.tables, "random", 4, DYNAMIC.replace(max_steps=800, obstacle_radius_train=(10, 45)),
                          batch_size=2)
        return res, trained, tested, list(moves)

    (fused, f_moves, f_test, f_all), (plain, p_moves, p_test, p_all) = both_loops(run)
    _same_tables(fused.tables.arrays, plain.tables.arrays)
    pd.testing.assert_frame_equal(fused.log, plain.log)
    pd.testing.assert_frame_equal(f_test, p_test)
    assert f_moves == p_moves and f_all == p_all
    assert len(f_moves) > 100 * len(fused.log)  # many turnovers a round
    # rounds reach obstacles, and the counts are compared (Lenient Q's test rounds after so short a training reach
    # none: it is here for the second column of draws its step reads, which a step resumed after a turnover reads)
    assert f_test.contact_steps.sum() > 0 or not contacts


@pytest.mark.parametrize("algo", ["single", "team", "hysteretic", "distributed", "lenient"])
@pytest.mark.parametrize("exploration", ["train", "floor", "greedy"])
@pytest.mark.parametrize("learn", [True, False])
def test_evaluation_is_bit_identical_to_the_step_by_step_loop(algo, exploration, learn, both_loops):
    """Test rounds (random scenes, contact counts, every exploration mode, learning on or off) are the same."""
    tables = train(algo, [1, 2], 4, SMALL).tables
    crowded = SMALL.replace(max_steps=400, n_obstacles_train=(11, 11))
    fused, plain = both_loops(lambda: evaluate(tables, "random", 5, crowded, learn=learn,
                                                       exploration=exploration, batch_size=4))
    pd.testing.assert_frame_equal(fused, plain)
    if (algo, exploration, learn) == ("single", "train", True):
        assert fused.contact_steps.sum() > 0  # the contact counts are exercised


def test_the_fused_loop_is_used_where_it_can_be_and_not_elsewhere():
    """Learners with a fused form train fused, in the dynamic world too; a trace, a per-step hook, a greedy
    single-agent Q and a subclass that changes `update` do not."""
    config = SMALL.replace(algorithm="single")
    streams = seed_streams([0, 1], config)
    worlds = Worlds(config, 2)
    args = (worlds, True, np.zeros(2, np.int64), np.zeros(2), np.zeros(2, bool))
    assert isinstance(training.fused_loop(make_learner(config, 2, streams), *args, None, None), FusedLoop)
    assert training.fused_loop(make_learner(config, 2, streams), *args, 5, None) is None
    assert training.fused_loop(make_learner(config, 2, streams, exploration="greedy"), *args, None, None) is None
    assert training.fused_loop(make_learner(config, 2, streams), *args, None, lambda *a: None) is None
    for algo, fused in [("hysteretic", True), ("distributed", True), ("lenient", True)]:
        c = config.replace(algorithm=algo)
        loop = training.fused_loop(make_learner(c, 2, seed_streams([0, 1], c)), *args, None, None)
        assert isinstance(loop, FusedLoop) == fused, algo

    class Changed(get_learner("single")):
        def update(self, *a):
            return super().update(*a)

    assert training.fused_loop(Changed(config, 2, streams[1]), *args, None, None) is None
    team = config.replace(algorithm="team")
    learner = make_learner(team, 2, seed_streams([0, 1], team), exploration="greedy")
    assert isinstance(training.fused_loop(learner, *args, None, None), FusedLoop)
    turnover = Turnover(config, 2, worlds.max_obstacles)  # the dynamic world goes fused, with its turnover
    assert training.fused_loop(make_learner(config, 2, streams), *args, None, None, turnover).turnover is turnover
    assert training.fused_loop(make_learner(config, 2, streams), *args, None, None).turnover is None


def test_a_round_end_stops_the_fused_call_with_the_worlds_outcome():
    """advance returns at the first step where a round ends, with that step's goal flag and tallies."""
    config = Config(max_steps=5000, algorithm="single")
    easy = Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(330, 350))
    streams = seed_streams([0, 1], config)
    learner = make_learner(config, 2, streams)
    worlds = Worlds(config, 2, max_obstacles=0)
    for k in range(2):
        worlds.place(k, easy)
    steps, ret, ended = np.zeros(2, np.int64), np.zeros(2), np.zeros(2, bool)
    loop = training.fused_loop(learner, worlds, True, steps, ret, ended, None, None)
    loop.observe()
    active = np.ones(2, bool)
    n = 0
    while not n:
        n = loop.advance(active)
    assert n == ended.sum() >= 1 and (steps[ended] < 5000).all()
    assert loop.goal[ended].all() and (loop.distance2[ended] <= config.goal_tolerance).all()
    assert learner.streams.position == steps.max() % learner.streams.block  # one uniform per robot per step


def test_a_non_finite_pose_raises_simulation_error_naming_the_world():
    """A goal (or pose) that is not finite stops the fused call; the error names the world."""
    config = SMALL.replace(algorithm="team")
    streams = seed_streams([0, 1, 2], config)
    learner = make_learner(config, 3, streams)
    worlds = Worlds(config, 3)
    rng = np.random.default_rng(0)
    for k in range(3):
        worlds.place(k, random_map(rng, config))
    steps, ret, ended = np.zeros(3, np.int64), np.zeros(3), np.zeros(3, bool)
    loop = training.fused_loop(learner, worlds, True, steps, ret, ended, None, None)
    loop.observe()
    worlds.goal_xy[2] = np.nan
    with pytest.raises(SimulationError, match="world 2"):
        loop.advance(np.ones(3, bool))



def test_kernels_made_in_a_function_run_in_the_one_loop_uncached(monkeypatch, both_loops):
    """A learner's act and learn kernels that are not module-level names (a plugin made in a function) run in the
    engine's loop, compiled without numba's cache, and compute what its act and update compute."""
    from numba import njit

    from boxpush.engine import fused
    from boxpush.learners import equations
    from boxpush.learners.single_q import single_act

    @njit
    def act(s, active, u, out, rows, base, tau, *rest):
        single_act(rows, base, s, tau, u, active, out)

    @njit
    def learn(s, a, r, s2, terminal, active, u, rows, base, tau, epsilon, beta, decay, floor):
        equations.q_learn(rows, base, s, a, r, s2, terminal, active, epsilon, beta)
        equations.decay_tau(tau, active, decay, floor)

    single = get_learner("single")
    real = single.fused_step
    monkeypatch.setattr(single, "fused_step", lambda self: (fused.Kernels(act, learn), real(self)[1]))
    fused_run, plain = both_loops(lambda: train("single", [2, 6], 4, SMALL))
    _same_tables(fused_run.tables.arrays, plain.tables.arrays)
    pd.testing.assert_frame_equal(fused_run.log, plain.log)
    assert fused.loop(fused.Kernels(act, learn), 7).py_func.__code__.co_filename.startswith("<boxpush fused")
    with pytest.raises(TypeError, match="not a numba njit function"):
        fused.Kernels(act.py_func, learn)


def test_arrays_given_by_name_go_in_the_order_the_kernels_name_them():
    """A learner's arrays given as a mapping reach the loop in the order of the kernels' parameters; a missing or
    unknown name, or act and learn naming their arrays differently, is a TypeError naming the problem."""
    from boxpush.engine.fused import Kernels
    from boxpush.learners import hysteretic_q, single_q

    k = single_q.KERNELS
    assert k.array_names == ("rows", "base", "tau", "epsilon", "beta", "decay", "floor", "tied")
    given = {name: i for i, name in enumerate(reversed(k.array_names))}
    assert k.ordered(given) == tuple(given[n] for n in k.array_names)
    assert k.ordered((1, 2)) == (1, 2)  # a tuple goes by position, as it is
    with pytest.raises(TypeError, match=r"missing \['floor'\], unknown \['floors'\]"):
        k.ordered({**{n: 0 for n in k.array_names if n != "floor"}, "floors": 0})
    with pytest.raises(TypeError, match="must be the same"):
        Kernels(single_q.fused_act, hysteretic_q.fused_learn)
