"""Lenient Q-learning (LMRL2, Wei & Luke 2016) on the Claus & Boutilier games and its update rules."""

import numpy as np

from boxpush import Config
from boxpush.figures import CLIMBING, climbing_game
from boxpush.learners import get_learner
from boxpush.learners.lenient_q import LenientParams, cooled_temperature, lenient_update, update_probability
from boxpush.training import seed_streams

PENALTY = np.array([[10.0, 0.0, -10.0], [0.0, 2.0, 0.0], [-10.0, 0.0, 10.0]])  # k = -10: games/penalty.json
PENALTY_100 = np.array([[10.0, 0.0, -100.0], [0.0, 2.0, 0.0], [-100.0, 0.0, 10.0]])  # C&B's harshest k = -100


def optimal_share(config, payoff, optima, runs=100):
    """Share of runs whose final greedy joint action is an optimum of the game."""
    a = climbing_game("lenient", config, runs=runs, steps=3000, payoff=payoff)
    return np.mean([tuple(x) in optima for x in a])


def test_lmrl2_with_the_papers_climbing_theta_finds_the_climbing_optimum():
    """Wei & Luke (2016) report LMRL2 near 100% correct policies in the deterministic climbing
    game with its per-game lenience θ = 10^7 (θ as in the implementation cited in lenient_q; the
    exact percentage of their table could not be read here). We measure 100% of 100 runs of
    3,000 plays (α 0.1, other parameters the defaults) and pin >= 95%; also in the penalty game
    with k = -100."""
    config = Config(algorithm="lenient", params=LenientParams(alpha=0.1, theta=1e7))
    assert optimal_share(config, CLIMBING, {(0, 0)}) >= 0.95
    assert optimal_share(config, PENALTY_100, {(0, 0), (2, 2)}) >= 0.95


def test_lmrl2_with_default_parameters_solves_the_penalty_game_but_not_the_climbing_game():
    """With every default (θ = 1) LMRL2 finds a penalty-game optimum (k = -10, the authors' game
    file) in 100% of 100 runs, matching the near-100% Wei & Luke report; the climbing game needs
    the paper's tuned θ (28% at θ = 1, pinned <= 60% so a change of the rule is seen)."""
    config = Config(algorithm="lenient", params=LenientParams(alpha=0.1))
    assert optimal_share(config, PENALTY, {(0, 0), (2, 2)}) >= 0.95
    assert optimal_share(config, CLIMBING, {(0, 0)}) <= 0.6


def test_hot_pairs_forgive_negative_updates_and_cool_after_each_update():
    """A negative δ at T = 50 is applied with prob. 1 - exp(-1/50) ≈ 0.02, a positive one always;
    T ← 0.995·T for the updated pair only; a cold pair (T = 0) applies every negative δ."""
    config = Config(algorithm="lenient", n_robots=1, params=LenientParams(alpha=0.5))
    learner = get_learner("lenient")(config, 1, seed_streams([0], config)[1], n_states=1, n_actions=2)
    s, on = np.zeros(1, np.int64), np.ones(1, bool)
    learner.streams.next = lambda: np.array([[0.5]])  # u = 0.5 > 0.0198: the negative δ is forgiven
    learner.update(s, np.array([[0]]), np.array([-10.0]), s, on, on)
    assert learner.q[0, 0, 0, 0] == 0.0 and learner.temperature[0, 0, 0, 0] == 50.0 * 0.995
    learner.update(s, np.array([[0]]), np.array([4.0]), s, on, on)
    assert learner.q[0, 0, 0, 0] == 2.0 and learner.temperature[0, 0, 0, 1] == 50.0
    learner.temperature[...] = 0.0  # cold: no leniency left
    learner.update(s, np.array([[0]]), np.array([-10.0]), s, on, on)
    assert learner.q[0, 0, 0, 0] == -4.0


def test_kernel_computes_the_pure_lmrl2_rule():
    """The compiled update equals `lenient_update` + `cooled_temperature` on random batches
    (non-terminal steps fold in τ·T̄(s'); terminal ones only decay)."""
    rng = np.random.default_rng(3)
    config = Config(algorithm="lenient", n_robots=2, params=LenientParams(alpha=0.3, theta=0.5))
    n_worlds, n_states, m = 64, 4, 3
    learner = get_learner("lenient")(config, n_worlds, seed_streams(list(range(n_worlds)), config)[1],
                                     n_states=n_states, n_actions=m)
    learner.q[...] = rng.normal(0, 5, learner.q.shape)
    learner.temperature[...] = rng.uniform(0, 3, learner.temperature.shape)
    q0, t0 = learner.q.copy(), learner.temperature.copy()
    s, s2 = rng.integers(0, n_states, n_worlds), rng.integers(0, n_states, n_worlds)
    a = rng.integers(0, m, (n_worlds, 2))
    r, terminal = rng.normal(0, 5, n_worlds), rng.random(n_worlds) < 0.3
    u = rng.random((n_worlds, 2))
    learner.streams.next = lambda: u
    learner.update(s, a, r, s2, terminal, np.ones(n_worlds, bool))
    b, i = np.arange(n_worlds)[:, None], np.arange(2)[None, :]
    q_sa, t_sa = q0[b, i, s[:, None], a], t0[b, i, s[:, None], a]
    target = r[:, None] + np.where(terminal[:, None], 0.0, config.beta * q0[b, i, s2[:, None]].max(-1))
    expect_q = lenient_update(q_sa, target, t_sa, u, 0.3, 0.5)
    expect_t = cooled_temperature(t_sa, t0[b, i, s2[:, None]].mean(-1), terminal[:, None], 0.995, 0.1)
    np.testing.assert_allclose(learner.q[b, i, s[:, None], a], expect_q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(learner.temperature[b, i, s[:, None], a], expect_t, rtol=0, atol=1e-12)


def test_update_probability_rises_as_the_pair_cools():
    """1 - exp(-1/(θ·T)): ≈ 0.0198 at T = 50, θ = 1; larger θ is more lenient; 1 at T = 0."""
    p = update_probability(np.array([50.0, 2.0, 0.5, 0.0]), 1.0)
    np.testing.assert_allclose(p[:3], 1 - np.exp(-1 / np.array([50.0, 2.0, 0.5])))
    assert p[3] == 1.0 and np.all(np.diff(p) > 0)
    assert update_probability(2.0, 1e7) < 1e-7
