"""Tests of the "greedy_random" exploration mode (the frozen-greedy protocol), `Config.q_init`
(the optimism-matched control) and ``single_shifted`` (the correlated-noise control)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from boxpush import Config, evaluate, train
from boxpush.checks import ConfigError
from boxpush.engine.fused import FusedLoop
from boxpush.engine.world import Worlds
from boxpush.study import why
from boxpush.training import Tables, fused_loop, make_learner, seed_streams

ROOT = Path(__file__).resolve().parents[2]
SMALL = Config(max_steps=120, sync_rounds=3)
WORLDS = 3000


def _zero_table_actions(algo, exploration, config=SMALL):
    """Every robot's first action in WORLDS worlds of zero tables (of 4 states) at state 0."""
    config = config.replace(algorithm=algo)
    learner = make_learner(config, WORLDS, seed_streams(list(range(WORLDS)), config), exploration=exploration,
                           n_states=4)
    return learner.act(np.zeros(WORLDS, np.int64), np.ones(WORLDS, bool))


@pytest.mark.parametrize("algo", ["single", "team", "team_counted", "team_noisy", "single_probed", "single_shared",
                                  "single_shifted", "distributed", "hysteretic", "lenient", "sqkf"])
def test_zero_tables_under_greedy_random_push_uniformly_at_random(algo):
    """Under "greedy_random" zero tables give every robot each of the six actions about equally often."""
    a = _zero_table_actions(algo, "greedy_random")
    for i in range(a.shape[1]):
        share = np.bincount(a[:, i], minlength=6) / len(a)
        assert np.abs(share - 1 / 6).max() < 0.03, (algo, i, share)


def test_team_q_greedy_breaks_ties_to_the_lowest_index_and_greedy_random_from_each_robot_stream():
    """Zero Team Q tables: "greedy" plays joint action 0 everywhere; "greedy_random" robots pick on their own."""
    assert (_zero_table_actions("team", "greedy") == 0).all()
    a = _zero_table_actions("team", "greedy_random")
    assert np.mean(a[:, 0] == a[:, 1]) < 0.25  # independent robots agree 1/6 of the time


def test_greedy_random_picks_the_kth_maximal_action_with_the_robot_uniform():
    """Single-agent Q with two maximal entries plays the first for u < 1/2, the second above: the tie rule."""
    config = SMALL.replace(algorithm="single")
    tables = Tables.zeros("single", config, 2)
    tables.arrays["q"][:, :, 5, [1, 4]] = 1.0
    learner = make_learner(config, 2, seed_streams([0, 1], config), tables, exploration="greedy_random")
    u = learner.streams.fill()[:, :, learner.streams.position]
    a = learner.act(np.full(2, 5), np.ones(2, bool))
    assert np.array_equal(a, np.where(u[:, :3] < 0.5, 1, 4))


def test_single_agent_q_plays_the_same_under_greedy_and_greedy_random():
    """Single-agent Q's "greedy" already breaks ties from the robot's stream: both modes give the same rounds."""
    tables = train("single", [1, 2], 3, SMALL).tables
    a, b = (evaluate(tables, "random", 3, SMALL, learn=False, exploration=e, batch_size=4)
            for e in ("greedy", "greedy_random"))
    pd.testing.assert_frame_equal(a, b)


@pytest.mark.parametrize("algo", ["single", "team", "team_counted", "team_noisy", "single_probed", "single_shifted",
                                  "distributed", "hysteretic", "lenient", "sqkf"])
def test_greedy_random_runs_fused_and_equals_the_step_by_step_loop(algo, both_loops):
    """Frozen-greedy test rounds take the fused loop and equal the step-by-step loop's, bit for bit."""
    config = SMALL.replace(algorithm=algo)
    learner = make_learner(config, 2, seed_streams([0, 1], config), exploration="greedy_random")
    args = (Worlds(config, 2), False, np.zeros(2, np.int64), np.zeros(2), np.zeros(2, bool), None, None)
    assert isinstance(fused_loop(learner, *args), FusedLoop)
    tables = train(algo, [1, 2], 3, SMALL).tables
    crowded = SMALL.replace(max_steps=300, n_obstacles_train=(11, 11))
    fused, plain = both_loops(lambda: evaluate(tables, "random", 4, crowded, learn=False,
                                               exploration="greedy_random", batch_size=4))
    pd.testing.assert_frame_equal(fused, plain)


BATCH_FREE = """
import hashlib, json, sys
from boxpush import Config, evaluate, train
from boxpush.engine import RESULTS_VERSION
config = Config(max_steps=300, sync_rounds=2)
out = {"version": RESULTS_VERSION}
for algo in sys.argv[1:]:
    every = train(algo, list(range(6)), rounds=2, config=config).tables
    rows = []
    for teams, batch in (([2], 1), ([2, 0, 5], 32), ([0, 1, 2], 2), (list(range(6)), 32)):
        ev = evaluate(every.pick(teams), "random", 3, config.replace(n_obstacles_train=(11, 11)), learn=False,
                      exploration="greedy_random", batch_size=batch)
        mine = ev[ev.seed == 2].drop(columns="team").reset_index(drop=True)
        rows.append(hashlib.sha256(mine.to_csv(index=False).encode()).hexdigest())
    out[algo] = rows
print(json.dumps(out))
"""


@pytest.mark.slow
def test_frozen_greedy_rounds_are_batch_free_under_results_version_2():
    """Under version 2 a team's frozen-greedy test rows do not depend on the teams tested beside it."""
    env = {**os.environ, "BOXPUSH_RESULTS_VERSION": "2", "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", BATCH_FREE, "single", "team", "single_shifted"], env=env,
                          capture_output=True, text=True, check=True, timeout=3600, cwd=ROOT)
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out.pop("version") == 2
    for algo, rows in out.items():
        assert len(set(rows)) == 1, algo


def test_q_init_starts_every_q_entry_there_and_changes_no_existing_key():
    """Config.q_init fills the "q" tables of single-agent Q and Team Q; at 0 it leaves the config's dict as it was."""
    q0 = why.optimistic_start()
    assert q0 == pytest.approx(2.55) and why.at_rest_reward() == -why.AT_REST_SHIFT
    assert why.optimistic_start(Config(beta=0.8)) == pytest.approx(0.255 / 0.2)  # derived from the config
    for algo in ("single", "team", "single_probed", "team_counted"):
        q = Tables.zeros(algo, SMALL.replace(n_robots=2, q_init=q0), 1).arrays["q"]
        assert (q == q0).all(), algo
    assert Config(q_init=0.0).to_dict() == Config().to_dict() and Config(q_init=q0).to_dict()["q_init"] == q0


def test_a_learner_without_a_q_init_refuses_one_in_one_line():
    """Distributed Q (its own q0), Lenient Q and SQKF refuse a q_init other than 0, naming it."""
    for algo in ("distributed", "lenient", "sqkf"):
        with pytest.raises(ConfigError, match=f"q_init = 2.5 is invalid for learner '{algo}'"):
            Tables.zeros(algo, SMALL.replace(q_init=2.5), 1)


def test_r_from_q0_and_r_prime_from_zero_make_the_same_choices_up_to_the_goal():
    """Single-agent Q under R from Q0 and under R' from zero tables: same log but for the returns, and
    Q tables that differ by Q0 exactly where no goal step was learned; they part only after a goal step."""
    q0 = why.optimistic_start()
    shifted = train("single", [0, 1], 3, SMALL.replace(reward_offset=why.AT_REST_SHIFT)).log
    optimistic = train("single", [0, 1], 3, SMALL.replace(q_init=q0)).log
    assert not shifted["success"].any()  # no goal reached: the claim holds throughout
    cols = ["seed", "round", "steps", "success", "final_distance"]
    pd.testing.assert_frame_equal(shifted[cols], optimistic[cols], check_exact=False, rtol=1e-9)
    returns = optimistic["return"] - shifted["return"]
    assert np.allclose(returns, -why.AT_REST_SHIFT * optimistic["steps"], rtol=1e-9)


def test_single_shifted_robot_i_draws_from_the_shared_uniform_shifted_by_i_over_n():
    """single_shifted's robot i acts as single-agent Q with the uniform (u0 + i/n) mod 1; single_shared's with u0."""
    from boxpush.learners import ablations

    config = SMALL.replace(algorithm="single_shifted")
    learner = make_learner(config, 4, seed_streams([0, 1, 2, 3], config))
    u = learner.streams.fill()[:, :, learner.streams.position].copy()
    a = learner.act(np.zeros(4, np.int64), np.ones(4, bool))
    expected = np.minimum(((u[:, :1] + np.arange(3) / 3) % 1.0 * 6).astype(int), 5)  # zero rows: uniform, INT(6u)
    assert np.array_equal(a, expected)
    out = np.empty((4, 3))
    ablations.shared_uniforms(u, np.zeros(3), out)
    assert np.array_equal(out, np.repeat(u[:, :1], 3, axis=1))  # the shared stream's draws, to the bit
    assert len(set(map(tuple, a))) > 1 and (a[:, 0] != a[:, 1]).all()  # never the same action on equal rows
