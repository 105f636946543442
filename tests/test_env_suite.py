"""Tests of boxpush.env as the field's libraries use it: PettingZoo's own test functions, the module's
factories, copies (pickle, deepcopy, another process), SuperSuit's wrappers and vector envs, infos."""

import copy
import json
import multiprocessing
import pickle
import subprocess
import sys
import warnings

import numpy as np
import pytest
from pettingzoo.test import api_test, max_cycles_test, performance_benchmark, render_test, seed_test, state_test

import boxpush.env as module
from boxpush import ConfigError, Map
from boxpush.env import BoxPushingEnv

CROWDED = Map(box_xy=(300, 350), box_angle=0.3, goal_xy=(800, 500),
              obstacles=((420, 380, 30), (300, 200, 25), (500, 520, 40), (650, 300, 35)), name="crowded")


def random_actions(env, rng):
    """One random action per live agent from `rng`."""
    return {a: int(rng.integers(6)) for a in env.agents}


def play(env, rng, steps):
    """`steps` steps of random actions (resetting, unseeded, when an episode ends); returns every output."""
    seen = []
    for _ in range(steps):
        if not env.agents:
            seen.append(env.reset())
        seen.append(env.step(random_actions(env, rng)))
    return seen


def test_max_cycles_test_passes_on_the_module():
    """PettingZoo's max_cycles_test: parallel_env(max_cycles=4) and env(max_cycles=4) end after 4 cycles."""
    max_cycles_test(module)


@pytest.mark.filterwarnings("error")
def test_api_test_passes_on_the_aec_factory():
    """PettingZoo's AEC API check passes on boxpush.env.env(), episode ends included, without a warning."""
    api_test(module.env(max_cycles=40), num_cycles=100)


def test_seed_test_passes_on_the_aec_factory():
    """PettingZoo's AEC seed check: two envs reset with the same seed step identically."""
    seed_test(lambda: module.env(max_cycles=60), num_cycles=30)


def test_render_test_passes_and_human_mode_says_once_there_is_no_display(monkeypatch):
    """render_test passes for "human" and "rgb_array"; without a display "human" warns in one line and draws nothing."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.warns(UserWarning, match="no display") as caught:
        render_test(lambda render_mode=None: module.env(render_mode=render_mode, max_cycles=40))
    lines = [str(w.message) for w in caught if "no display" in str(w.message)]
    assert all("\n" not in line for line in lines) and len(lines) == 1  # render_test opens one human env that renders
    env = BoxPushingEnv(render_mode="human", map=CROWDED)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="no display"):
        assert env.render() is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.step({a: 0 for a in env.agents})  # human mode renders on step; the warning is not repeated
        assert env.render() is None


@pytest.mark.filterwarnings("error")
def test_state_test_passes_on_both_forms():
    """PettingZoo's state_test passes (state in state_space, never all zeros, no NaN), without a warning."""
    state_test(module.env(max_cycles=40), module.parallel_env(max_cycles=40), num_cycles=60)


def test_performance_benchmark_runs(capsys):
    """PettingZoo's performance_benchmark runs on the AEC form and reports its rate."""
    performance_benchmark(module.env())
    rate = float(capsys.readouterr().out.split("turns per second")[0].split()[-1])
    assert rate > 0


def test_global_state_describes_the_scene():
    """state(): box pose, goal, robots at their contact points after a push, obstacles nearest first."""
    env = BoxPushingEnv(map=CROWDED)
    env.reset(seed=0)
    s = env.state()
    n, k = env.config.n_robots, env.max_obstacles
    assert s.dtype == np.float32 and s.shape == env.state_space.shape == (8 + 3 * n + 5 * k,)
    assert s[0] == pytest.approx(300 / 950) and s[2] == pytest.approx(np.cos(0.3)) and s[5] == pytest.approx(500 / 700)
    assert not s[8 : 8 + 3 * n].any()  # no robot has pushed yet
    slots = s[8 + 3 * n :].reshape(k, 5)
    assert slots[0, 2] == pytest.approx(30 / np.hypot(950, 700)) and slots[0, 3] == 1  # (420, 380): nearest, seen
    assert slots[:4, 4].all() and not slots[4:].any()
    env.step({a: 0 for a in env.agents})  # every robot at a1's contact point, the rear face's centre
    robots = env.state()[8 : 8 + 3 * n].reshape(n, 3)
    rear = np.array(env.frame_data()["box_xy"]) - 60 * np.array([np.cos(env.worlds.box_angle[0]),
                                                                np.sin(env.worlds.box_angle[0])])
    assert robots[:, :2] * (950, 700) == pytest.approx(np.tile(rear, (n, 1)), abs=1e-3) and robots[:, 2].all()


def test_bits_observation_is_the_code_as_a_float_box():
    """observation="bits": Box(0, 1, (13,), float32) whose element k is bit k of the state code."""
    code, bits = BoxPushingEnv(map=CROWDED), BoxPushingEnv(map=CROWDED, observation="bits")
    o1, _ = code.reset(seed=0)
    o2, _ = bits.reset(seed=0)
    for _ in range(3):
        assert bits.observation_space("robot_0").contains(o2["robot_0"])
        assert int(sum(int(b) << k for k, b in enumerate(o2["robot_0"]))) == int(o1["robot_0"])
        o1, *_ = code.step({a: 2 for a in code.agents})
        o2, *_ = bits.step({a: 2 for a in bits.agents})
    with pytest.raises(ValueError, match="observation"):
        BoxPushingEnv(observation="pixels")


def test_max_cycles_is_the_step_limit_and_may_not_contradict_max_steps():
    """max_cycles sets Config.max_steps; both given and different is refused by name."""
    assert BoxPushingEnv(max_cycles=7).config.max_steps == 7 == module.parallel_env(max_steps=7).config.max_steps
    with pytest.raises(ConfigError, match="max_cycles"):
        BoxPushingEnv(max_cycles=7, max_steps=8)


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_a_copy_continues_bit_for_bit_after_any_number_of_steps(how):
    """A copy made mid-episode (and mid-run, unseeded resets included) gives the same outputs as the original."""
    rng = np.random.default_rng(5)
    for steps in (0, 1, 37, 260):
        env = BoxPushingEnv(max_cycles=120, map=CROWDED if steps % 2 else None)
        env.reset()
        play(env, rng, steps)
        twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
        for _ in range(150):
            if not env.agents:
                assert env.reset() == twin.reset()
            actions = random_actions(env, rng)
            assert env.step(actions) == twin.step(actions)
            assert np.array_equal(env.state(), twin.state())


def test_a_copy_after_a_contact_keeps_the_contact_impulses():
    """Pushed into an obstacle, the copy still matches: a world rebuilt at the pose would not (pymunk warm starts)."""
    env = BoxPushingEnv(map=Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(800, 350), obstacles=((420, 350, 30),)))
    env.reset()
    while not env.worlds.in_contact()[0]:
        env.step({a: 0 for a in env.agents})
    twin = pickle.loads(pickle.dumps(env))
    for k in range(30):
        actions = {a: (0, 2, 3)[(k + i) % 3] for i, a in enumerate(env.agents)}
        assert env.step(actions) == twin.step(actions)


def _step_in_child(conn):
    """In a spawned process: receive an env and actions, step it, send the outputs back."""
    env, plan = conn.recv()
    conn.send([env.step(a) for a in plan])


def test_a_copy_sent_to_another_process_continues_bit_for_bit():
    """An env sent through a pipe to a spawned process steps there exactly as here."""
    env = BoxPushingEnv(map=CROWDED)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    play(env, rng, 50)
    plan = [{a: int(rng.integers(6)) for a in env.agents} for _ in range(40)]
    ctx = multiprocessing.get_context("spawn")
    here, there = ctx.Pipe()
    child = ctx.Process(target=_step_in_child, args=(there,))
    child.start()
    here.send((env, plan))
    theirs = here.recv()
    child.join()
    assert theirs == [env.step(a) for a in plan] and child.exitcode == 0


def test_infos_hold_no_none_and_no_nan():
    """Over episodes with and without obstacles in view, every info value is a finite number, bool or pair."""
    env = BoxPushingEnv(map=CROWDED, max_cycles=60)
    rng = np.random.default_rng(1)
    for out in play(env, rng, 150):
        for info in out[-1].values():
            for key, value in info.items():
                values = value if isinstance(value, tuple) else (value,)
                assert all(isinstance(v, (bool, int, float)) and np.isfinite(v) for v in values), (key, value)


def test_time_limit_truncated_marks_exactly_the_truncated_steps():
    """infos["TimeLimit.truncated"] is True on the step the limit ends, False on every other step and at the goal."""
    env = BoxPushingEnv(n_robots=1, max_cycles=3, map=CROWDED)
    env.reset(seed=0)
    flags = [env.step({"robot_0": 0})[4]["robot_0"]["TimeLimit.truncated"] for _ in range(3)]
    assert flags == [False, False, True]
    env = BoxPushingEnv(map=Map(box_xy=(300, 350), box_angle=0.0, goal_xy=(341, 350)))
    env.reset(seed=0)
    _, _, term, _, infos = env.step({a: 0 for a in env.agents})
    assert term["robot_0"] and not infos["robot_0"]["TimeLimit.truncated"] and infos["robot_0"]["success"]


def test_supersuit_vector_env_keeps_the_final_step_and_draws_different_scenes():
    """Through SuperSuit (two processes): unseeded copies see different scenes; the last step's infos survive the
    auto-reset, with its terminal observation and TimeLimit.truncated."""
    ss = pytest.importorskip("supersuit")
    vec = ss.concat_vec_envs_v1(ss.pettingzoo_env_to_vec_env_v1(BoxPushingEnv(max_cycles=5)), 4, num_cpus=2,
                                base_class="gymnasium")
    try:
        obs, _ = vec.reset()
        assert len(set(obs[::3].tolist())) > 1  # robot_0 of each copy: not one scene four times
        for _ in range(5):
            obs, rew, term, trunc, infos = vec.step(np.zeros(12, dtype=np.int64))
        assert trunc.all()
        for info in infos:
            assert info["step"] == 5 and info["TimeLimit.truncated"] and "terminal_observation" in info
            assert "start_distance" in info  # the next episode's reset infos, beside, not over, the last step's
    finally:
        vec.close()


@pytest.mark.parametrize("wrap", ["dtype_v0", "flatten_v0", "normalize_obs_v0", "black_death_v3",
                                  "delay_observations_v0", "frame_stack_v1"])
def test_supersuit_observation_wrappers_take_the_bits_observation(wrap):
    """SuperSuit's Box-observation wrappers run on observation="bits" through PettingZoo's parallel API test."""
    ss = pytest.importorskip("supersuit")
    from pettingzoo.test import parallel_api_test

    args = {"dtype_v0": (np.float64,), "delay_observations_v0": (2,), "frame_stack_v1": (4,)}.get(wrap, ())
    env = getattr(ss, wrap)(BoxPushingEnv(max_cycles=20, observation="bits"), *args)
    parallel_api_test(env, num_cycles=30)


def test_importing_the_env_loads_no_figure_study_or_pandas_module():
    """`import boxpush.env` loads neither pandas, scipy.stats, nor any figure, study, judge or CLI module."""
    code = ("import json, sys, boxpush.env; print(json.dumps([m for m in sys.modules if m in ('pandas', 'scipy.stats')"
            " or m.split('.')[:2] in (['boxpush', 'figures'], ['boxpush', 'study'], ['boxpush', 'judge'],"
            " ['boxpush', 'cli'])]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []
