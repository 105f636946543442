"""Distributed Q-learning (Lauer & Riedmiller 2000) on the Claus & Boutilier games and its update rules."""

import numpy as np

from boxpush import Config
from boxpush.figures import CLIMBING, climbing_game
from boxpush.learners import get_learner
from boxpush.training import seed_streams

PENALTY = np.array([[10.0, 0.0, -100.0], [0.0, 2.0, 0.0], [-100.0, 0.0, 10.0]])  # k = -100


def optimal_share(algo, config, payoff, optima, runs=100):
    """Share of runs whose final greedy joint action is an optimum of the game."""
    a = climbing_game(algo, config, runs=runs, steps=3000, payoff=payoff)
    return np.mean([tuple(x) in optima for x in a])


def test_distributed_q_finds_the_optimum_of_the_climbing_and_penalty_games_in_every_run():
    """Lauer & Riedmiller prove convergence to an optimal joint policy in deterministic
    cooperative games; Matignon et al. (2007, 2012) report 100% of runs optimal for
    Distributed Q on the climbing and penalty (k = -100) games. We compare with 100%."""
    config = Config(algorithm="distributed", glie_exponent=0.25)
    assert optimal_share("distributed", config, CLIMBING, {(0, 0)}) == 1.0
    assert optimal_share("distributed", config, PENALTY, {(0, 0), (2, 2)}) == 1.0


def test_values_never_decrease_and_the_policy_moves_only_on_strict_improvement():
    """q_i(s, a) = max(q, r + 0) in a one-shot game; π_i(s) changes only when max_a q_i(s, a) rises."""
    config = Config(algorithm="distributed", n_robots=1)
    learner = get_learner("distributed")(config, 1, seed_streams([0], config)[1], n_states=1, n_actions=3)
    s, on = np.zeros(1, np.int64), np.ones(1, bool)
    for action, r, q_after, policy_after in [(1, 5.0, [0, 5, 0], 1), (1, -3.0, [0, 5, 0], 1),
                                             (2, 5.0, [0, 5, 5], 1), (0, 7.0, [7, 5, 5], 0)]:
        learner.update(s, np.array([[action]]), np.array([r]), s, on, on)
        assert learner.q[0, 0, 0].tolist() == q_after and learner.policy[0, 0, 0] == policy_after
