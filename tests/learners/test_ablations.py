"""Tests of boxpush.learners.ablations and Config.reward_offset: the mechanism study's learners."""

import numpy as np
import pytest

from boxpush import Config, train
from boxpush.config import ConfigError
from boxpush.engine import reward as rw

SHORT = {"max_steps": 300}


def _same(a, b) -> bool:
    return a.log.equals(b.log) and all(np.array_equal(a.tables.arrays[k], b.tables.arrays[k]) for k in a.tables.arrays)


def test_counted_team_q_is_team_q_to_the_bit_and_counts_every_executed_pair():
    """team_counted's rounds and tables are Team Q's; its tries sum to the visits, per state."""
    c = Config(glie_exponent=1.0, **SHORT)
    a, b = train("team", [0, 1], rounds=3, config=c), train("team_counted", [0, 1], rounds=3, config=c)
    assert _same(a, b)
    tries, visits = b.tables.arrays["tries"], b.tables.arrays["visits"]
    assert np.array_equal(tries.sum(axis=-1), visits) and visits.sum() == b.log["steps"].sum()
    q = b.tables.arrays["q"][:, 0]
    assert np.array_equal(tries > 0, q.view(np.uint64) != 0)  # a pair tried once has been written


def test_noisy_team_q_with_no_noise_is_counted_team_q_and_noise_changes_the_rounds():
    """team_noisy at noise 0 plays as team_counted; at noise 1 every action is its robot's uniform draw."""
    c = Config(glie_exponent=1.0, **SHORT)
    base = train("team_counted", [0], rounds=3, config=c)
    quiet = train("team_noisy", [0], rounds=3, config=c.replace(params=(("team_noisy_noise", 0.0),)))
    assert base.log.equals(quiet.log)
    loud = train("team_noisy", [0], rounds=3, config=c.replace(params=(("team_noisy_noise", 1.0),)))
    assert not base.log.equals(loud.log)
    with pytest.raises(ConfigError, match="noise"):  # refused when the learner is made
        train("team_noisy", [0], rounds=1, config=c.replace(params=(("team_noisy_noise", 1.5),)))


def test_probed_single_q_is_single_q_and_counts_non_greedy_actions():
    """single_probed's rounds are single-agent Q's; it counts one action per robot and step, some not greedy."""
    a, b = train("single", [0, 1], rounds=3, config=Config(**SHORT)), train("single_probed", [0, 1], rounds=3,
                                                                            config=Config(**SHORT))
    assert a.log.equals(b.log) and np.array_equal(a.tables.arrays["q"], b.tables.arrays["q"])
    probe = b.tables.arrays["probe"]
    assert np.array_equal(probe[:, 0], 3 * b.log.groupby("seed")["steps"].sum().to_numpy())
    assert (0 < probe[:, 1]).all() and (probe[:, 1] < probe[:, 0]).all()


def test_shared_stream_robots_draw_the_same_action_from_equal_rows():
    """With one uniform per world, robots whose Q rows are equal (all zero at the start) pick the same action."""
    from boxpush.learners.ablations import SharedSingleQ
    from boxpush.training import make_learner, seed_streams

    c = Config(algorithm="single_shared")
    keys = [[0, k, 0] for k in range(4)]
    learner = make_learner(c, 4, seed_streams(keys, c))
    assert isinstance(learner, SharedSingleQ)
    s = np.array([5, 6, 7, 8])
    for _ in range(20):
        a = learner.act(s, np.ones(4, bool))
        assert (a == a[:, :1]).all()
    assert learner.arrays["probe"][:, 0].sum() == 20 * 4 * 3


def test_reward_offset_is_added_to_every_step_and_absent_from_the_default_keys():
    """Config.reward_offset shifts eq. (5) by a constant; at 0 the config's dict (every cache key) is unchanged."""
    c = Config(reward_offset=-0.255)
    r0 = rw.rewards(10.0, 9.0, 0.0, 0.0, np.nan, Config())
    assert rw.rewards(10.0, 9.0, 0.0, 0.0, np.nan, c) == pytest.approx(r0 - 0.255)
    assert rw.reward(5.0, 5.0, 0.3, 0.3, None, c) == pytest.approx(0.0, abs=1e-12)  # at rest, nothing detected
    assert "reward_offset" not in Config().to_dict() and c.to_dict()["reward_offset"] == -0.255
    for algo in ("single", "team"):  # one step on zero tables: the same push, the reward shifted
        a = train(algo, [0, 1], rounds=1, config=Config(max_steps=1))
        b = train(algo, [0, 1], rounds=1, config=Config(reward_offset=-0.255, max_steps=1))
        assert np.allclose(b.log["return"], a.log["return"] - 0.255, rtol=0, atol=1e-12)
    with pytest.raises(ConfigError, match="reward_offset"):
        Config(reward_offset=float("nan"))


@pytest.mark.parametrize("algo, params", [("team_noisy", (("team_noisy_noise", 0.3),)), ("single_shared", ()),
                                          ("single_probed", ()), ("team_counted", ())])
def test_the_step_by_step_path_plays_the_fused_rounds(algo, params, learner_registry):
    """Each ablation learner's act/update (the step-by-step loop) gives its fused loop's rounds, noise included."""
    from boxpush.learners.registry import get_learner, register_learner

    cls = get_learner(algo)
    slow = type(f"Slow{cls.__name__}", (cls,), {"fused_step": lambda self: None})
    register_learner(f"{algo}_slow", slow, replace=True)
    c = Config(glie_exponent=1.0, max_steps=150)
    fast = train(algo, [0, 1], rounds=3, config=c.replace(params=params))
    step = train(f"{algo}_slow", [0, 1], rounds=3, config=c.replace(params=params))  # (the same Params class)
    assert fast.log.equals(step.log)
    assert all(np.array_equal(fast.tables.arrays[k], step.tables.arrays[k]) for k in fast.tables.arrays)
