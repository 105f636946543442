"""Tests of boxpush.figures.learning: the worked examples of Secs. II-III and their figures."""

import numpy as np
import pytest
from matplotlib.figure import Figure

from boxpush import Config
from boxpush import figures as F
from boxpush.learners import table_bytes

CFG = Config()


def test_worked_example_figures():
    """The Sec. II-III figures run on their worked examples and return Figures; the learned ones name runs and seed."""
    T, R = np.array([[0, 1], [0, 1]]), np.array([[0.0, 1.0], [0.5, 2.0]])
    qstar = F.value_iteration(T, R, 0.9)
    assert qstar == pytest.approx(np.array([[17.1, 19.0], [17.6, 20.0]]))
    history = F.learn_tiny_mdp(T, R, Config(n_robots=1, tau=20.0, tau_min=10.0), 200, n_worlds=2)
    assert history.shape == (201, 2, 2, 2)
    taus = F.tau_history(CFG, [50, 30])
    assert taus[0][0] == CFG.tau and taus[0][50] == CFG.tau and taus[1].tolist() == [0, 50]
    n = [1, 2, 3]
    games = {"team": F.climbing_game("team", CFG, runs=4, steps=50),
             "single": F.climbing_game("single", CFG, runs=4, steps=50)}
    assert all(g.shape == (4, 2) for g in games.values())
    figs = [F.mdp_convergence(history, qstar), F.boltzmann_policy([1.0, 0.0, 0.5], [1.0, 0.1]),
            F.tau_schedule(taus, F.tau_history(CFG.replace(tau_reset_each_round=False), [50, 30]), CFG.tau_min),
            F.table_growth(n, [table_bytes("single", k) for k in n], [table_bytes("team", k) for k in n]),
            F.glie_schedules(np.arange(1, 1000), 1.0, 3), F.climbing_outcomes(games)]
    assert all(isinstance(f, Figure) for f in figs)
    assert "2 independent copies" in figs[0]._suptitle.get_text() and "seed 0" in figs[0]._suptitle.get_text()
    assert "4 independent pairs" in figs[-1]._suptitle.get_text() and "seed 1" in figs[-1]._suptitle.get_text()
