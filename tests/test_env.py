"""Tests of boxpush.env: the PettingZoo API, seeding, the step's reward and the episode end."""

import math

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from boxpush import Config, ConfigError, Map, Tables, evaluate, fig6_map, reward
from boxpush.env import BoxPushingEnv
from boxpush.training import make_learner, seed_streams

OPEN = Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(700, 350), name="open")
A1 = {f"robot_{i}": 0 for i in range(3)}  # every robot plays a1: the box goes straight ahead


def rollout(env, actions, steps, **reset):
    """Observations and rewards of robot_0 for `steps` steps of fixed actions after a reset."""
    obs, _ = env.reset(**reset)
    seen = [obs["robot_0"]]
    for _ in range(steps):
        obs, rew, *_ = env.step(actions)
        seen.append((obs["robot_0"], rew["robot_0"]))
    return seen


@pytest.mark.filterwarnings("error")
def test_passes_the_pettingzoo_parallel_api_test():
    """PettingZoo's own API check passes, episode ends included, without any warning."""
    parallel_api_test(BoxPushingEnv(max_steps=40), num_cycles=100)


def test_passes_the_pettingzoo_parallel_seed_test():
    """PettingZoo's seed check: two envs reset with the same seed step identically."""
    parallel_seed_test(lambda: BoxPushingEnv(max_steps=60), num_cycles=30)


def test_spaces_and_agents_follow_the_config():
    """n_robots agents robot_0.., each with Discrete(6) actions and Discrete(8192) states."""
    env = BoxPushingEnv(n_robots=2)
    assert env.possible_agents == ["robot_0", "robot_1"]
    assert env.action_space("robot_1").n == 6 and env.observation_space("robot_1").n == 8192
    assert env.metadata["name"] == "boxpush_v0" and env.metadata["render_modes"] == ["human", "rgb_array"]
    obs, infos = env.reset(seed=0)
    assert set(obs) == set(infos) == set(env.agents) == {"robot_0", "robot_1"}
    assert all(env.observation_space(a).contains(o) for a, o in obs.items())


def test_seed_zero_is_a_seed_and_differs_from_seed_one():
    """reset(seed=0) restarts the generator (0 is not falsy); seeds 0 and 1 give other scenes."""
    env = BoxPushingEnv()
    env.reset(seed=5)
    env.reset(seed=0)
    after_other_seed = env.scene
    fresh = BoxPushingEnv()
    fresh.reset(seed=0)
    assert after_other_seed == fresh.scene
    fresh.reset(seed=1)
    assert fresh.scene != after_other_seed


def test_same_seed_gives_identical_episodes_whatever_came_before():
    """The same seed gives the same observations and rewards, even after other episodes."""
    env = BoxPushingEnv()
    first = rollout(env, A1, 30, seed=7)
    rollout(env, A1, 50, seed=8)
    rollout(env, A1, 5)
    assert rollout(env, A1, 30, seed=7) == first


def test_unseeded_resets_go_on_with_the_generator():
    """Resets without a seed draw new scenes from one stream, replayed by reset(seed=env.np_random_seed)."""
    def scenes(env, **seed):
        out = []
        for _ in range(3):
            env.reset(**seed)
            seed = {}
            out.append(env.scene)
        return out

    env = BoxPushingEnv()
    first = scenes(env)
    assert first[0] != first[1] and isinstance(env.np_random_seed, int)
    assert scenes(BoxPushingEnv(), seed=env.np_random_seed) == first


def test_unseeded_envs_draw_their_seed_from_the_os():
    """Two envs never seeded, or copies of one made before its first reset, draw different scenes."""
    import copy

    fresh = BoxPushingEnv()
    envs = [BoxPushingEnv(), BoxPushingEnv(), copy.deepcopy(fresh), copy.deepcopy(fresh)]
    for e in envs:
        e.reset()
    assert len({e.np_random_seed for e in envs}) == 4 and len({e.scene for e in envs}) == 4


def test_reward_of_a_straight_push_is_the_worked_number():
    """Three a1 pushes move the open box 2 units at the goal: R = 0.955 = boxpush.reward."""
    env = BoxPushingEnv(map=OPEN)
    env.reset(seed=0)
    obs, rew, term, trunc, infos = env.step(A1)
    info = infos["robot_0"]
    assert info["box_xy"] == pytest.approx((302.0, 350.0)) and info["box_angle"] == pytest.approx(0.0)
    assert info["psi"] == 0.0 and not info["obstacle_detected"] and info["distance"] == pytest.approx(398.0)
    assert set(rew.values()) == {rew["robot_0"]}  # one shared reward
    assert rew["robot_0"] == pytest.approx(0.955, abs=1e-9)
    psi = info["psi"] if info["obstacle_detected"] else None
    assert rew["robot_0"] == pytest.approx(reward(400.0, info["distance"], 0.0, info["box_angle"], psi, env.config))


def test_reward_with_an_obstacle_straight_ahead_uses_psi_zero():
    """Pushing straight at a detected obstacle: ψ = 0, R_obstacle = -0.45, R = 0.5925."""
    env = BoxPushingEnv(map=Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(700, 350), obstacles=((450, 350, 30),)))
    obs, _ = env.reset(seed=0)
    assert obs["robot_0"] >> 5 & 1  # sector 0 (straight ahead) is occupied
    _, rew, _, _, infos = env.step(A1)
    assert infos["robot_0"]["psi"] == pytest.approx(0.0) and infos["robot_0"]["obstacle_detected"]
    assert infos["robot_0"]["r_obstacle"] == pytest.approx(-0.45)
    assert rew["robot_0"] == pytest.approx(0.7 * 1.0 + 0.05 * 0.1 + 0.25 * -0.45, abs=1e-9)
    assert rew["robot_0"] == pytest.approx(reward(400.0, 398.0, 0.0, 0.0, 0.0, env.config), abs=1e-9)


def test_reaching_the_goal_terminates_every_agent():
    """A box 41 units from the goal reaches it in one push: terminations True, agents emptied."""
    env = BoxPushingEnv(map=Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(341, 350)))
    env.reset(seed=0)
    _, _, term, trunc, infos = env.step(A1)
    assert all(term.values()) and set(term) == set(A1)
    assert not any(trunc.values())
    assert infos["robot_0"]["success"] and infos["robot_0"]["distance"] <= env.config.goal_tolerance
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step(A1)


def test_step_limit_truncates_at_max_steps():
    """A lone robot cannot move the box: steps 1-4 go on, step 5 is truncated, not terminated."""
    env = BoxPushingEnv(n_robots=1, max_steps=5, map=OPEN)
    env.reset(seed=0)
    for t in range(1, 6):
        _, _, term, trunc, _ = env.step({"robot_0": 0})
        assert trunc == {"robot_0": t == 5} and term == {"robot_0": False}
    assert env.agents == []


def test_options_map_fixes_the_scene_for_one_episode():
    """options={'map': m} places m for that reset only; the next reset draws a random scene."""
    env = BoxPushingEnv()
    env.reset(seed=0, options={"map": fig6_map()})
    assert env.scene == fig6_map()
    env.reset()
    assert env.scene.name == "random"
    with pytest.raises(ConfigError, match="Map"):
        env.reset(options={"map": "fig6"})


@pytest.mark.parametrize("call, error, says", [
    (lambda env: env.step(None), TypeError, r"step\(None\): actions must be a dict of one action per live agent"),
    (lambda env: env.step([0, 0, 0]), TypeError, r"step\(\[0, 0, 0\]\): actions must be a dict"),
    (lambda env: env.reset(options=["map"]), TypeError, r"reset\(options=\['map'\]\): options must be None or a dict"),
    (lambda env: env.reset(seed=-1), ValueError, r"reset\(seed=-1\): seed must be None or an integer >= 0"),
    (lambda env: env.reset(seed="0"), TypeError, r"reset\(seed='0'\): seed must be None or an integer >= 0"),
])
def test_a_wrong_argument_of_step_or_reset_is_refused_naming_it(call, error, says):
    """step() of anything but a dict, reset() with options that are not a dict or a seed that is not an
    integer >= 0: a TypeError or ValueError naming the argument and what it takes."""
    env = BoxPushingEnv()
    env.reset(seed=0)
    with pytest.raises(error, match=says):
        call(env)


def test_bad_actions_are_refused_with_the_agent_named():
    """A missing agent or an action outside 0..5 raises ValueError naming the agent."""
    env = BoxPushingEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="robot_2"):
        env.step({"robot_0": 0, "robot_1": 0})
    with pytest.raises(ValueError, match="robot_1"):
        env.step({"robot_0": 0, "robot_1": 6, "robot_2": 0})


def test_rgb_array_frames_are_uint8_images():
    """render() in rgb_array mode returns (H, W, 3) uint8, before and after a step."""
    env = BoxPushingEnv(render_mode="rgb_array", map=OPEN)
    env.reset(seed=0)
    before = env.render()
    env.step(A1)
    after = env.render()
    for f in (before, after):
        assert f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3 and f.shape[0] > 100
    assert not np.array_equal(before, after)  # the robots appear once they have pushed
    with pytest.warns(UserWarning, match="render_mode"):
        assert BoxPushingEnv().render() is None


def test_env_follows_the_engine_step_for_step():
    """Driven by a learner, the env gives the same round as evaluate (steps and return, bit for bit)."""
    config = Config(max_steps=120, algorithm="single")
    scene = Map(box_xy=(200, 300), box_angle=0.4, goal_xy=(420, 380), obstacles=((330, 470, 40), (300, 180, 30)))
    tables = Tables.zeros("single", config)
    expected = evaluate(tables, scene, rounds=1, config=config, batch_size=1, seed=3).iloc[0]
    streams = seed_streams([[3, 0, 0]], config)
    learner = make_learner(config, 1, streams, tables)
    env = BoxPushingEnv(config)
    obs, _ = env.reset(options={"map": scene})
    active = np.ones(1, bool)
    learner.new_round(active)
    s, total = np.array([obs["robot_0"]]), 0.0
    while env.agents:
        a = learner.act(s, active)
        obs, rew, term, _, _ = env.step({f"robot_{i}": int(a[0, i]) for i in range(3)})
        s2, r = np.array([obs["robot_0"]]), np.array([rew["robot_0"]])
        learner.update(s, a, r, s2, np.array([term["robot_0"]]), active)
        s, total = s2, total + r[0]
    assert env.steps == expected.steps
    assert total == expected["return"] and math.isfinite(total)


@pytest.mark.filterwarnings("error")
def test_passes_the_pettingzoo_aec_api_test_through_parallel_to_aec():
    """PettingZoo's AEC API check passes on parallel_to_aec(env): observations carry the space's dtype."""
    from pettingzoo.test import api_test
    from pettingzoo.utils.conversions import parallel_to_aec

    api_test(parallel_to_aec(BoxPushingEnv(max_steps=40)), num_cycles=100)


def test_observations_are_numpy_values_of_the_observation_space_dtype():
    """reset and step return each state code as a numpy scalar of Discrete(8192)'s dtype, inside the space."""
    env = BoxPushingEnv(map=OPEN)
    obs, _ = env.reset(seed=0)
    obs2, *_ = env.step(A1)
    for o in (*obs.values(), *obs2.values()):
        space = env.observation_space("robot_0")
        assert type(o) is space.dtype.type and space.contains(o)


def test_supersuit_vector_env_round_trip():
    """SuperSuit's pettingzoo_env_to_vec_env_v1 + concat_vec_envs_v1 reset and step two copies of the env."""
    ss = pytest.importorskip("supersuit")
    vec = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(BoxPushingEnv(max_steps=5)), 2, num_cpus=0,
                                base_class="gymnasium")
    obs, infos = vec.reset(seed=3)
    n = 2 * 3  # two env copies x three robots
    assert obs.shape == (n,) and obs.dtype == np.int64 and ((0 <= obs) & (obs < 8192)).all()
    ended = np.zeros(n, dtype=bool)
    for _ in range(6):
        obs, rew, term, trunc, infos = vec.step(np.zeros(n, dtype=np.int64))
        assert obs.shape == rew.shape == term.shape == trunc.shape == (n,)
        assert obs.dtype == np.int64 and np.isfinite(rew).all()
        ended |= trunc.astype(bool)
    assert ended.all()  # max_steps=5: every copy was truncated once and auto-reset within six steps
    vec.close()
