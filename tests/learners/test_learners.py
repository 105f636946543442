"""Tests of boxpush.learners: Boltzmann Q (Sec. II) and Team Q with GLIE (Sec. III)."""

import os

import numpy as np
import pytest

from boxpush import Config, ConfigError, SingleQ, TeamQ, boltzmann_probabilities, glie_epsilon, q_update
from boxpush.engine.memory import COW_FROM, cow_take, lazy_zeros
from boxpush.learners import RobotStreams, joint_actions, joint_index


def streams(n_worlds, n_robots, seed=0):
    ss = np.random.SeedSequence(seed).spawn(n_worlds * n_robots)
    gens = [np.random.default_rng(s) for s in ss]
    return RobotStreams([gens[b * n_robots:(b + 1) * n_robots] for b in range(n_worlds)])


def test_boltzmann_matches_formula_and_is_stable_at_tiny_tau():
    """P(a) = exp(Q/τ)/Σexp(Q/τ), with no overflow when Q/τ is huge."""
    q = np.array([1.0, 2.0, 0.5])
    p = boltzmann_probabilities(q, 0.9)
    e = np.exp(q / 0.9)
    assert p == pytest.approx(e / e.sum())
    p = boltzmann_probabilities(np.array([1000.0, 999.0]), 1e-6)
    assert np.isfinite(p).all() and p[0] == 1.0


def test_q_update_rule():
    """(1-ε)Q + ε(r + β max Q'), without bootstrap at a terminal step."""
    assert q_update(2.0, 1.0, 5.0, False, 0.8, 0.9) == pytest.approx(0.2 * 2 + 0.8 * (1 + 4.5))
    assert q_update(2.0, 1.0, 5.0, True, 0.8, 0.9) == pytest.approx(0.2 * 2 + 0.8 * 1)


def test_glie_epsilon_decays_as_c_over_a_power_of_visits():
    """ε(s) = c / n(s)^p, 1 at the first visit with c = 1; p defaults to 1/n_robots."""
    assert glie_epsilon(np.array([1, 2, 10]), 1.0, 1.0).tolist() == [1.0, 0.5, 0.1]
    assert glie_epsilon(np.array([1, 4, 100]), 1.0, 0.5).tolist() == [1.0, 0.5, 0.1]
    assert Config(n_robots=3).glie_power == pytest.approx(1 / 3)
    assert Config(glie_exponent=1.0).glie_power == 1.0


def test_joint_index_round_trips():
    """Joint actions map to 6^n indices and back."""
    a = np.array([[0, 0, 0], [5, 5, 5], [1, 2, 3]])
    idx = joint_index(a)
    assert idx.tolist() == [0, 215, 1 * 36 + 2 * 6 + 3]
    assert (joint_actions(idx, 3) == a).all()


def test_single_q_reaches_known_values_of_a_tiny_mdp():
    """On a 2-state, 2-action deterministic MDP, SingleQ converges to Q* from value iteration."""
    # T[s, a] -> s', R[s, a]
    T = np.array([[0, 1], [0, 1]])
    R = np.array([[0.0, 1.0], [0.5, 2.0]])
    c = Config(n_robots=1, tau=20.0, tau_min=10.0)  # Q* is about 20: keep exploring
    qstar = np.zeros((2, 2))
    for _ in range(2000):
        qstar = R + c.beta * qstar.max(axis=1)[T]
    B = 4
    learner = SingleQ(c, B, streams(B, 1), n_states=2, n_actions=2)
    s = np.zeros(B, np.int64)
    on = np.ones(B, bool)
    for _ in range(6000):
        a = learner.act(s, on)
        s2 = T[s, a[:, 0]]
        learner.update(s, a, R[s, a[:, 0]], s2, np.zeros(B, bool), on)
        s = s2
    assert learner.q[:, 0] == pytest.approx(np.broadcast_to(qstar, (B, 2, 2)), abs=1e-6)


def test_tau_decays_per_step_to_its_floor():
    """τ ← 0.999·τ each step, never below tau_min."""
    c = Config(n_robots=1)
    learner = SingleQ(c, 1, streams(1, 1), n_states=1, n_actions=2)
    s, on = np.zeros(1, np.int64), np.ones(1, bool)
    for _ in range(10):
        learner.update(s, learner.act(s, on), np.zeros(1), s, np.zeros(1, bool), on)
    assert learner.tau[0] == pytest.approx(0.9 * 0.999**10)
    for _ in range(10000):
        learner.update(s, learner.act(s, on), np.zeros(1), s, np.zeros(1, bool), on)
    assert learner.tau[0] == c.tau_min


CLIMBING = np.array([[11.0, -30.0, 0.0], [-30.0, 7.0, 6.0], [0.0, 0.0, 5.0]])


def play_climbing(learner, B, steps):
    s = np.zeros(B, np.int64)
    on = np.ones(B, bool)
    for _ in range(steps):
        a = learner.act(s, on)
        learner.update(s, a, CLIMBING[a[:, 0], a[:, 1]], s, np.ones(B, bool), on)


def test_team_q_finds_the_optimum_of_the_climbing_game_where_independent_learners_may_not():
    """Team Q greedy joint action is (a0, a0) = 11 in every run; independent Q misses it in some."""
    B = 20
    c = Config(n_robots=2)
    # a GLIE schedule whose joint exploration does not die out: c / n(s)^(1/4)
    team = TeamQ(c.replace(glie_exponent=0.25), B, streams(B, 2, seed=1), n_states=1, n_actions=3)
    play_climbing(team, B, 3000)
    greedy = joint_actions(team.q[:, 0, 0].argmax(axis=-1), 2, 3)
    assert (greedy == 0).all()
    indep = SingleQ(c.replace(tau=10.0, tau_decay=0.998, tau_min=0.05), B, streams(B, 2, seed=1),
                    n_states=1, n_actions=3)
    play_climbing(indep, B, 3000)
    own_greedy = indep.q[:, :, 0].argmax(axis=-1)  # (B, 2)
    payoff = CLIMBING[own_greedy[:, 0], own_greedy[:, 1]]
    assert (payoff < 11).any()


def test_team_q_copies_stay_identical_across_robots():
    """With one table per robot, every robot's Team Q table stays equal (licenses sharing)."""
    B, c = 3, Config(n_robots=3)
    learner = TeamQ(c, B, streams(B, 3, seed=2), n_states=4, n_actions=6, share_tables=False)
    rng = np.random.default_rng(0)
    s = np.zeros(B, np.int64)
    on = np.ones(B, bool)
    for _ in range(500):
        a = learner.act(s, on)
        s2 = rng.integers(0, 4, B)
        learner.update(s, a, rng.normal(size=B), s2, np.zeros(B, bool), on)
        s = s2
    assert np.abs(learner.q).sum() > 0
    for i in range(1, 3):
        assert np.array_equal(learner.q[:, 0], learner.q[:, i])


def test_team_q_robots_explore_independently_then_turn_greedy():
    """Early on robots' actions vary (GLIE explores); after many visits they play greedily."""
    B, c = 1, Config(n_robots=2)
    learner = TeamQ(c, B, streams(B, 2, seed=4), n_states=1, n_actions=3)
    learner.q[0, 0, 0, 4] = 1.0  # joint action (1, 1) is greedy
    s, on = np.zeros(1, np.int64), np.ones(1, bool)
    early = [tuple(learner.act(s, on)[0]) for _ in range(20)]
    assert len(set(early)) > 1
    for _ in range(5000):
        learner.act(s, on)
    late = [tuple(learner.act(s, on)[0]) for _ in range(200)]
    assert late.count((1, 1)) >= 195


def test_robot_streams_do_not_depend_on_the_batch():
    """A robot's uniforms come from its own generator whatever other worlds exist."""
    g = lambda seed: np.random.default_rng(seed)  # noqa: E731
    one = RobotStreams([[g(1), g(2)]], block=8)
    two = RobotStreams([[g(9), g(9)], [g(1), g(2)]], block=8)
    a = np.array([one.next()[0] for _ in range(20)])
    b = np.array([two.next()[1] for _ in range(20)])
    assert np.array_equal(a, b)


def test_table_bytes_grow_as_six_to_the_n_for_team_q_only():
    """Team Q's table grows as 6^n per team; single-agent Q's per robot stays fixed."""
    from boxpush.learners import table_bytes

    assert table_bytes("team", 3) == 8192 * 216 * 8
    assert table_bytes("team", 5) == 8192 * 6**5 * 8  # 510 MB: fits shared
    assert table_bytes("team", 3, shared=False) == 3 * table_bytes("team", 3)
    assert table_bytes("single", 5) / 5 == table_bytes("single", 1)


def _team(config, n_worlds, seed=0, **kw):
    from boxpush.training import seed_streams

    return TeamQ(config, n_worlds, seed_streams([[seed, k] for k in range(n_worlds)], config)[1], **kw)


def test_floor_mode_starts_every_round_at_tau_min_and_greedy_mode_plays_the_argmax():
    """Single-agent Q: "floor" holds τ at τ_min from the round start; "greedy" never draws a worse action."""
    c = Config(n_robots=2)
    floor = SingleQ(c, 3, streams(3, 2), exploration="floor", n_states=2, n_actions=3)
    floor.new_round(np.ones(3, bool))
    assert (floor.tau == c.tau_min).all()
    greedy = SingleQ(c, 3, streams(3, 2), exploration="greedy", n_states=2, n_actions=3)
    greedy.q[:, :, 1] = [0.0, 2.0, 1.0]
    s, on = np.ones(3, np.int64), np.ones(3, bool)
    assert all((greedy.act(s, on) == 1).all() for _ in range(20))
    ties = np.concatenate([greedy.act(np.zeros(3, np.int64), on).ravel() for _ in range(30)])
    assert set(ties.tolist()) == {0, 1, 2}  # a zero row: ties broken at random from the robots' streams
    with pytest.raises(ValueError, match="exploration"):
        SingleQ(c, 1, streams(1, 2), exploration="nope")


def test_team_q_greedy_mode_never_explores():
    """Team Q in "greedy" mode plays the greedy joint action even at a first visit (GLIE ε = 1 there)."""
    c = Config(n_robots=2)
    learner = _team(c, 4, exploration="greedy", n_states=1, n_actions=3)
    learner.q[:, 0, 0, 5] = 1.0  # joint action 5 = (1, 2)
    a = learner.act(np.zeros(4, np.int64), np.ones(4, bool))
    assert (a == [1, 2]).all() and (learner.visits[:, 0] == 1).all()


def test_random_team_tie_break_is_common_to_the_team_and_seeded():
    """With team_tie_break="random" the robots of a world play one tied joint action, drawn from a
    team stream: not always the lowest, the same for the same seed, and robots' own draws unchanged."""
    c = Config(algorithm="team", n_robots=2, team_tie_break="random")
    runs = [_team(c, 8, seed=3, exploration="greedy", n_states=1, n_actions=3, share_tables=share)
            for share in (True, False, True)]
    acts = [r.act(np.zeros(8, np.int64), np.ones(8, bool)) for r in runs]
    assert len({tuple(a) for a in acts[0]}) > 1  # ties are no longer all (0, 0)
    assert (acts[0] == acts[1]).all() and (acts[0] == acts[2]).all()  # per-robot copies agree; seeded
    lowest = _team(c.replace(team_tie_break="lowest"), 8, seed=3, exploration="greedy", n_states=1, n_actions=3)
    assert (lowest.act(np.zeros(8, np.int64), np.ones(8, bool)) == 0).all()
    from boxpush.training import seed_streams

    own = seed_streams([[3, 0]], c)[1].next()[:, :2]  # the robots' streams are those of "lowest"
    assert np.array_equal(own, seed_streams([[3, 0]], c.replace(team_tie_break="lowest"))[1].next())


def test_team_exploration_draws_once_for_the_whole_team():
    """team_exploration="team" (reading R3): a first visit (ε = 1) plays random joint actions, a
    visited state the greedy one; the key omits the default; the robots' own streams are those of "robot"."""
    c = Config(algorithm="team", n_robots=3, glie_exponent=1.0, team_exploration="team")
    learner = _team(c, 64, seed=4, n_states=1, n_actions=6)
    learner.q[:, 0, 0, :] = np.arange(6**3)[::-1]  # greedy joint action 0 = (0, 0, 0)
    first = learner.act(np.zeros(64, np.int64), np.ones(64, bool))
    assert (first != 0).any(axis=1).mean() > 0.9  # ε = 1: random joint actions
    for _ in range(20):
        learner.act(np.zeros(64, np.int64), np.ones(64, bool))
    greedy = np.concatenate([learner.act(np.zeros(64, np.int64), np.ones(64, bool)) for _ in range(5)])
    assert (greedy == 0).all(axis=1).mean() > 0.9  # ε ~ 1/22 now: mostly the greedy joint action
    assert "team_exploration" not in Config().to_dict() and c.to_dict()["team_exploration"] == "team"
    from boxpush.training import seed_streams

    own = seed_streams([[3, 0]], c)[1].next()[:, :3]
    assert np.array_equal(own, seed_streams([[3, 0]], c.replace(team_exploration="robot"))[1].next())


def test_team_exploration_is_robot_or_team():
    """Any other value of team_exploration is refused with a line that names the field."""
    with pytest.raises(ConfigError, match="team_exploration"):
        Config(team_exploration="joint")


def test_a_random_tie_break_run_resumes_bit_identically(tmp_path):
    """The team stream is checkpointed with the robots': a stopped and resumed run equals a straight one."""
    import boxpush.io.files as bf
    from boxpush import Trainer

    c = Config(max_steps=60, sync_rounds=2, team_tie_break="random")
    straight = Trainer("team", [0, 1], 4, c).run()
    t = Trainer("team", [0, 1], 4, c)
    t.run_chunk()
    bf.save_checkpoint(tmp_path, t)
    resumed = bf.trainer_from_checkpoint(tmp_path).run()
    assert resumed.tables.q.tobytes() == straight.tables.q.tobytes()
    assert resumed.log.equals(straight.log)


def _resident_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="resident memory is read from Linux's /proc")
def test_lazy_zeros_are_zero_writable_and_cost_memory_only_where_written():
    """A large `lazy_zeros` array reads as zeros, takes writes, and only written pages become resident."""
    before = _resident_bytes()
    z = lazy_zeros((64, 8192, 16), np.float64)  # 64 MiB
    assert z.shape == (64, 8192, 16) and z.dtype == np.float64 and z.flags.writeable and z.flags.c_contiguous
    assert not z[::7, ::97].any()
    z[3, 5, 2] = 1.5
    z[60, 8000] = -2.0
    assert _resident_bytes() - before < 16 << 20
    assert z.sum() == 1.5 - 32.0
    assert isinstance(lazy_zeros((3, 4), np.int64), np.ndarray) and not lazy_zeros((3, 4), np.int64).any()


def test_cow_take_is_np_take_whose_rows_copy_only_the_pages_written():
    """cow_take equals np.take; each row is its own (writes stay in it, the source untouched); writes cost memory;
    under COW_FROM copies of the source it is a plain copy."""
    rng = np.random.default_rng(5)
    given = rng.normal(size=(4, 2048, 216))  # 3.4 MiB a team: whole pages
    teams = np.array([2, 0, 2, 3, 1, 2, 0, 3] * 2)  # 16 worlds of 4 teams: COW_FROM (4) copies of the source
    keep = given.copy()
    assert len(teams) == COW_FROM * len(given)
    before = _resident_bytes()
    rows = cow_take(given, teams)
    assert _resident_bytes() - before < 8 << 20  # 16 rows of 3.4 MiB mapped, barely any resident
    assert np.array_equal(rows, np.take(given, teams, axis=0)) and rows.flags.writeable and rows.flags.c_contiguous
    rows[0, 7, 3] = 1e9  # world 0 of team 2 learns ...
    assert rows[2, 7, 3] == rows[5, 7, 3] == given[2, 7, 3] != 1e9 and np.array_equal(given, keep)
    del given  # ... and the rows outlive the source
    want = np.take(keep, teams, axis=0)
    want[0, 7, 3] = 1e9
    assert np.array_equal(rows, want)
    odd = cow_take(keep[:, :100], teams)  # rows not a whole number of pages: a plain np.take
    assert np.array_equal(odd, np.take(keep[:, :100], teams, axis=0))
    before = _resident_bytes()
    few = cow_take(keep, teams[:12])  # 3 copies of the source: a plain copy, resident at once
    assert _resident_bytes() - before > 9 * keep[0].nbytes and np.array_equal(few, np.take(keep, teams[:12], axis=0))
