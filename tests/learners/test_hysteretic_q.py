"""Hysteretic Q-learning (Matignon et al. 2007) on the Claus & Boutilier games and its update rule."""

import numpy as np
import pytest

from boxpush import Config
from boxpush.figures import CLIMBING, climbing_game
from boxpush.learners import get_learner
from boxpush.learners.hysteretic_q import HystereticParams
from boxpush.training import seed_streams

PENALTY = np.array([[10.0, 0.0, -100.0], [0.0, 2.0, 0.0], [-100.0, 0.0, 10.0]])  # k = -100
# the paper's rates; Boltzmann exploration long enough for payoffs of order 10
GAME = Config(params=HystereticParams(increase=0.1, decrease=0.01), epsilon=0.1, tau=10.0, tau_decay=0.999,
              tau_min=0.05)


def optimal_share(algo, payoff, optima, runs=100):
    """Share of runs whose final greedy joint action is an optimum of the game."""
    own = GAME.params if algo == "hysteretic" else ()  # single-agent Q reads no hysteretic rate (refused)
    a = climbing_game(algo, GAME.replace(algorithm=algo, params=own), runs=runs, steps=3000, payoff=payoff)
    return np.mean([tuple(x) in optima for x in a])


def test_hysteretic_q_finds_the_optimum_of_the_climbing_and_penalty_games():
    """Matignon et al. (2007) report hysteretic Q (alpha 0.1, beta 0.01) converging to the
    optimal joint action in 100% of runs of the climbing and penalty (k = -100) games, where
    independent Q-learners often do not. We compare with 100% (>= 98 of 100 runs here)."""
    assert optimal_share("hysteretic", CLIMBING, {(0, 0)}) >= 0.98
    assert optimal_share("hysteretic", PENALTY, {(0, 0), (2, 2)}) >= 0.98
    assert optimal_share("single", CLIMBING, {(0, 0)}) < 0.9  # same exploration, one rate


@pytest.mark.parametrize("r, expected", [(4.0, 0.4), (-4.0, -0.04)])
def test_negative_td_errors_use_the_smaller_rate(r, expected):
    """Q ← Q + α·δ for δ ≥ 0 and Q + β·δ for δ < 0 (one-shot game: no bootstrap)."""
    config = GAME.replace(algorithm="hysteretic", n_robots=1)
    learner = get_learner("hysteretic")(config, 1, seed_streams([0], config)[1], n_states=1, n_actions=2)
    s, on = np.zeros(1, np.int64), np.ones(1, bool)
    learner.update(s, np.array([[1]]), np.array([r]), s, on, on)
    assert learner.q[0, 0, 0].tolist() == pytest.approx([0.0, expected])


def test_equal_rates_give_single_agent_q():
    """With β = α = ε hysteretic Q learns what single-agent Q learns (to rounding)."""
    from boxpush import train

    config = Config(max_steps=150, params={"hysteretic_decrease": 0.8})
    a = train("hysteretic", [0], rounds=2, config=config)
    b = train("single", [0], rounds=2, config=Config(max_steps=150))  # (single-agent Q reads no hysteretic rate)
    np.testing.assert_allclose(a.tables.q, b.tables.q, rtol=1e-9, atol=1e-12)
    assert a.log.steps.tolist() == b.log.steps.tolist()
