"""SQKF (Wang & de Silva 2010): the Kalman-filtered local reward, the sequential decision, and the engine's cycle."""

import numpy as np
import pandas as pd
import pytest

from boxpush import Config, ConfigError, evaluate, train, training
from boxpush.learners import get_learner
from boxpush.learners.registry import check_config
from boxpush.learners.sqkf import SqkfParams, kalman_step
from boxpush.training import seed_streams
from tests.learners.test_registry import EASY

LOCAL = np.array([0.1, 0.9, 0.4, -0.3, 0.6])
"""The known local rewards of the filtering robot's five actions in the global-reward game."""


def sqkf_config(**settings) -> Config:
    """A config of SQKF with some fields and sqkf_* parameters (by name, as ``train --set`` takes them)."""
    return Config(algorithm="sqkf").replace(**settings)


def lone_robot(config, n_worlds=1, n_states=1, n_actions=5, exploration="train"):
    """An SQKF learner of `config` with a small table (for the game tests)."""
    return get_learner("sqkf")(config, n_worlds, seed_streams(list(range(n_worlds)), config)[1], n_states=n_states,
                               n_actions=n_actions, exploration=exploration)


def global_reward_game(config, steps=20_000, walk=0.1, seed=0):
    """Chang et al.'s setting: each step the robot plays a uniform action a_t, the others add b_t, a
    random walk with N(0, walk^2) steps, and the robot sees only g_t = r(a_t) + b_t. Returns the true
    local rewards r(a_t), the global rewards g_t, the filtered local rewards r̂_t, and the learner."""
    rng = np.random.default_rng(seed)
    learner = lone_robot(config.replace(n_robots=1, epsilon=1.0))
    s, on = np.zeros(1, np.int64), np.ones(1, bool)
    acts = rng.integers(0, len(LOCAL), steps)
    b = np.cumsum(rng.normal(0.0, walk, steps))
    g = LOCAL[acts] + b
    filtered = np.empty(steps)
    for t in range(steps):
        learner.update(s, acts[t:t + 1, None], g[t:t + 1], s, on, on)  # terminal: Q(s, a) = the reward used
        filtered[t] = learner.q[0, 0, acts[t]]
    return LOCAL[acts], g, filtered, learner


def centred_rms(err) -> float:
    """RMS of an error about its mean: the local reward is recoverable only up to a constant (Chang et al.)."""
    return float(np.sqrt(np.mean((err - err.mean()) ** 2)))


def test_the_filter_recovers_known_local_rewards_that_the_global_reward_buries():
    """In a global-reward game with known local rewards, the reward the Q update uses (the filtered r̂)
    is within 0.05 (centred RMS, second half) of the true local reward, over 100x closer than the raw
    global reward, and ranks the five actions as the true rewards do."""
    true, g, filtered, learner = global_reward_game(sqkf_config(sqkf_process_var=0.01))
    half = len(true) // 2
    filt_err, raw_err = centred_rms(filtered[half:] - true[half:]), centred_rms(g[half:] - true[half:])
    assert filt_err < 0.05 and filt_err < raw_err / 100, (filt_err, raw_err)
    estimates = learner.rhat[0, 0]
    assert list(np.argsort(estimates)) == list(np.argsort(LOCAL))
    assert np.ptp(estimates - LOCAL) < 0.05  # a common offset only


def test_the_filter_with_its_default_parameters_still_beats_the_global_reward_tenfold():
    """With every default (σ_w² = 0.05, five times the game's walk variance of 0.01) the filtered reward's
    error is under a tenth of the raw global reward's, and the actions keep their true ranking."""
    true, g, filtered, learner = global_reward_game(Config(), seed=1)
    half = len(true) // 2
    assert centred_rms(filtered[half:] - true[half:]) < centred_rms(g[half:] - true[half:]) / 10
    assert list(np.argsort(learner.rhat[0, 0])) == list(np.argsort(LOCAL))


def test_without_the_filter_the_update_uses_the_global_reward():
    """With sqkf_kalman off ("sequential only") the Q update takes the shared reward itself and keeps no filter."""
    config = sqkf_config(n_robots=1, epsilon=1.0, sqkf_kalman=False)
    learner = lone_robot(config)
    s, on = np.zeros(1, np.int64), np.ones(1, bool)
    learner.update(s, np.array([[2]]), np.array([7.5]), s, on, on)
    assert learner.q[0, 0, 2] == 7.5 and "rhat" not in learner.arrays


def test_the_compiled_filter_computes_the_reference_kalman_step():
    """The learner's filter equals `kalman_step` entry by entry, observation noise and drift estimate included."""
    rng = np.random.default_rng(5)
    config = sqkf_config(n_robots=2, epsilon=0.5, sqkf_sequential=False, sqkf_obs_var=0.2, sqkf_drift_rate=0.3,
                    sqkf_process_var=0.07)
    n_worlds, m = 16, 3
    learner = lone_robot(config, n_worlds=n_worlds, n_states=4, n_actions=m)
    for name in ("rhat", "noise", "drift"):
        learner.arrays[name][...] = rng.normal(0, 1, learner.arrays[name].shape)
    for name in ("rvar", "noise_var"):
        learner.arrays[name][...] = rng.uniform(0.01, 2, learner.arrays[name].shape)
    before = {k: v.copy() for k, v in learner.arrays.items()}
    s, a, g = rng.integers(0, 4, n_worlds), rng.integers(0, m, (n_worlds, 2)), rng.normal(0, 1, n_worlds)
    on = np.ones(n_worlds, bool)
    learner.update(s, a, g, s, on, on)
    for b in range(n_worlds):
        for i in range(2):
            row = i * 4 + s[b]  # unconditioned tables: robot i's rows follow robot i-1's
            want = kalman_step(before["rhat"][b, row, a[b, i]], before["rvar"][b, row, a[b, i]],
                               before["noise"][b, i], before["noise_var"][b, i], before["drift"][b, i], g[b],
                               0.07, 0.2, 0.3)
            got = (learner.rhat[b, row, a[b, i]], learner.rvar[b, row, a[b, i]], learner.noise[b, i],
                   learner.noise_var[b, i], learner.drift[b, i])
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def flat_rows(learner):
    """The learner's Q table as the flat rows `rows_of` indexes (a view: writes reach the table)."""
    rows = learner.q.reshape(-1, learner.n_actions)
    assert np.shares_memory(rows, learner.q)
    return rows


def set_best(learner, position, context, best, m=6):
    """Make action `best` the clear maximum of the row of `position` at state 0 and `context`."""
    row = learner.rows_of(position, 0, context)[0]
    flat_rows(learner)[row] = 0.0
    flat_rows(learner)[row, best] = 1.0


@pytest.mark.parametrize("observe", ["previous", "all"])
def test_a_later_robot_chooses_by_what_the_earlier_robots_chose(observe):
    """Sequential part: robot 1 (second in the order) plays the best action of the row its predecessor's
    choice selects, so changing robot 0's choice changes robot 1's; with "none" it does not."""
    config = sqkf_config(n_robots=2, sqkf_observe=observe)
    learner = lone_robot(config, n_actions=6, exploration="greedy")
    s, on = np.zeros(1, np.int64), np.ones(1, bool)
    set_best(learner, 1, 3, 5)
    set_best(learner, 1, 2, 1)
    set_best(learner, 0, 0, 3)
    assert learner.act(s, on).tolist() == [[3, 5]] and learner.greedy_actions(s).tolist() == [[3, 5]]
    set_best(learner, 0, 0, 2)
    assert learner.act(s, on).tolist() == [[2, 1]] and learner.greedy_actions(s).tolist() == [[2, 1]]
    blind = lone_robot(config.replace(sqkf_observe="none"), n_actions=6, exploration="greedy")
    set_best(blind, 1, 0, 4)
    for first in (2, 3):
        set_best(blind, 0, 0, first)
        assert blind.act(s, on).tolist() == [[first, 4]]


def test_the_order_decides_who_sees_whom():
    """With sqkf_order = (1, 0) robot 1 decides first and robot 0 follows its choice."""
    learner = lone_robot(sqkf_config(n_robots=2, sqkf_order=(1, 0)), n_actions=6, exploration="greedy")
    s, on = np.zeros(1, np.int64), np.ones(1, bool)
    set_best(learner, 0, 0, 4)  # position 0 is robot 1
    set_best(learner, 1, 4, 0)  # position 1 (robot 0) after a5
    assert learner.act(s, on).tolist() == [[0, 4]]


def test_an_exclusive_sequence_never_gives_two_robots_one_location():
    """With sqkf_exclusive three exploring robots never share a pushing location (1,000 Boltzmann draws in 50
    worlds); without it they do."""
    for exclusive, shared in ((True, False), (False, True)):
        config = sqkf_config(sqkf_exclusive=exclusive, tau=100.0)
        learner = lone_robot(config, n_worlds=50, n_actions=6)
        s, on = np.zeros(50, np.int64), np.ones(50, bool)
        clashes = 0
        for _ in range(20):
            a = learner.act(s, on)
            clashes += int(((a[:, 0] == a[:, 1]) | (a[:, 0] == a[:, 2]) | (a[:, 1] == a[:, 2])).sum())
        assert (clashes > 0) == shared


def test_the_bootstrap_follows_the_earlier_robots_greedy_choices():
    """A later robot's target at s' is the max of the row its predecessor's greedy choice at s' selects."""
    config = sqkf_config(n_robots=2, epsilon=1.0, beta=0.5, sqkf_kalman=False)
    learner = lone_robot(config, n_states=2, n_actions=6)
    row = lambda k, state, c=0: learner.rows_of(k, state, c)[0]  # noqa: E731
    rows = flat_rows(learner)
    rows[row(0, 1), 4] = 1.0  # robot 0's greedy choice at s' = 1 is a5
    rows[row(1, 1, 4), 2] = 8.0  # robot 1's row under a5 at s'
    rows[row(1, 1, 0), 3] = 100.0  # ... and under a1 (not the greedy context)
    s, s2, off = np.zeros(1, np.int64), np.ones(1, np.int64), np.zeros(1, bool)
    learner.update(s, np.array([[0, 1]]), np.array([1.0]), s2, off, np.ones(1, bool))
    assert rows[row(1, 0, 0), 1] == 1.0 + 0.5 * 8.0
    assert rows[row(0, 0), 0] == 1.0 + 0.5 * 1.0


def test_with_both_parts_off_sqkf_is_single_agent_q_bit_for_bit():
    """Neither sequential nor filtered, SQKF trains exactly as single-agent Q: same log, tables and τ."""
    config = Config(max_steps=150, sync_rounds=2)
    single = train("single", [0, 5], 4, config)
    plain = train("sqkf", [0, 5], 4, config.replace(sqkf_sequential=False, sqkf_kalman=False))
    assert plain.tables.arrays["q"].tobytes() == single.tables.arrays["q"].tobytes()
    assert np.array_equal(plain.tables.arrays["tau"], single.tables.arrays["tau"])
    pd.testing.assert_frame_equal(plain.log, single.log)


VARIANTS = [{}, {"sqkf_sequential": False}, {"sqkf_kalman": False},
            {"sqkf_observe": "all", "sqkf_exclusive": True, "sqkf_order": (2, 0, 1), "sqkf_drift_rate": 0.1}]


@pytest.mark.parametrize("over", VARIANTS)
def test_every_variant_resumes_bit_identically_and_evaluates(over, tmp_path):
    """SQKF and its ablations train, stop, resume from a checkpoint to the same arrays and log, and evaluate."""
    import boxpush.io.files as bf
    from boxpush import Trainer

    config = sqkf_config(max_steps=40, sync_rounds=2, **over)
    straight = Trainer("sqkf", [0, 1], 4, config).run()
    t = Trainer("sqkf", [0, 1], 4, config)
    t.run_chunk()
    bf.save_checkpoint(tmp_path, t)
    resumed = bf.trainer_from_checkpoint(tmp_path).run()
    for name, a in straight.tables.arrays.items():
        assert resumed.tables.arrays[name].tobytes() == a.tobytes(), name
    pd.testing.assert_frame_equal(resumed.log, straight.log)
    for mode in ("train", "floor", "greedy"):
        ev = evaluate(straight.tables, EASY, rounds=2, config=config, exploration=mode)
        assert len(ev) == 4 and ev.steps.between(1, 40).all()


@pytest.mark.parametrize("over", VARIANTS)
def test_the_fused_loop_trains_and_tests_as_the_step_by_step_loop(over, both_loops):
    """Training rows and tables, and test rows in every exploration mode, are the same fused and step by step."""
    config = sqkf_config(max_steps=120, sync_rounds=3, **over)
    fused, plain = both_loops(lambda: train("sqkf", [4, 0, 9], 5, config))
    pd.testing.assert_frame_equal(fused.log, plain.log)
    for k in fused.tables.arrays:
        assert np.array_equal(fused.tables.arrays[k], plain.tables.arrays[k]), k
    crowded = config.replace(max_steps=300, n_obstacles_train=(11, 11))
    for mode in ("train", "floor", "greedy"):
        a, b = both_loops(lambda mode=mode: evaluate(fused.tables, "random", 3, crowded, exploration=mode,
                                                             batch_size=2))
        pd.testing.assert_frame_equal(a, b)


def test_the_fused_loop_is_used_in_every_exploration_mode():
    """SQKF's kernels run fused in training and in every test mode (greedy included)."""
    from boxpush.engine.fused import FusedLoop
    from boxpush.engine.world import Worlds
    from boxpush.training import make_learner

    config = Config(max_steps=50, algorithm="sqkf")
    args = (Worlds(config, 2), True, np.zeros(2, np.int64), np.zeros(2), np.zeros(2, bool), None, None)
    for mode in ("train", "floor", "greedy"):
        learner = make_learner(config, 2, seed_streams([0, 1], config), exploration=mode)
        assert isinstance(training.fused_loop(learner, *args), FusedLoop), mode


@pytest.mark.parametrize("field, value", [
    ("sqkf_order", (0, 0, 1)), ("sqkf_order", (0, 1)), ("sqkf_order", "012"), ("sqkf_observe", "next"),
    ("sqkf_process_var", -1.0), ("sqkf_obs_var", float("nan")), ("sqkf_prior_var", 0.0),
    ("sqkf_drift_rate", 2.0), ("sqkf_kalman", "yes"), ("sqkf_exclusive", 1)])
def test_bad_sqkf_parameters_are_refused_in_one_line_naming_the_field(field, value):
    """An invalid sqkf_* value raises ConfigError naming the field, in one line."""
    with pytest.raises(ConfigError, match=field) as e:
        check_config(sqkf_config(**{field: value}))
    assert "\n" not in str(e.value)


def test_a_zero_process_variance_needs_an_observation_noise():
    """σ_w² = 0 is refused unless σ_v² > 0 (the innovation variance could reach 0), and allowed with it."""
    with pytest.raises(ConfigError, match="sqkf_process_var"):
        check_config(sqkf_config(sqkf_process_var=0.0))
    assert SqkfParams.of(sqkf_config(sqkf_process_var=0.0, sqkf_obs_var=0.1)).process_var == 0.0


def test_sqkf_fields_stay_out_of_cache_keys_at_their_defaults():
    """Config.to_dict leaves every sqkf_* field out at its default (existing keys unchanged) and lists a
    changed one, which round-trips (an order given as a JSON list comes back as a tuple)."""
    assert not [k for k in Config().to_dict() if k.startswith("sqkf_")]
    d = sqkf_config(sqkf_order=(2, 1, 0), sqkf_kalman=False).to_dict()
    assert d["sqkf_order"] == [2, 1, 0] and d["sqkf_kalman"] is False
    assert SqkfParams.of(Config.from_dict(d)).order == (2, 1, 0)
