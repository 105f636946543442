"""Tests of boxpush.engine.dynamic and Config.obstacle_turnover: the dynamic world's registered process."""

import functools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from boxpush.config import Config, ConfigError, box_circle_gap
from boxpush.engine import dynamic
from boxpush.engine.dynamic import Turnover, turnover_stream
from boxpush.engine.fused import FusedLoop
from boxpush.engine.world import Worlds, random_map
from boxpush.io.cache import entry_key
from boxpush.training import make_learner, run_rounds, seed_streams, train
from tests.scripts import assert_one_line_error

ROOT = Path(__file__).resolve().parents[2]
HANG = 1800  # a hang guard, not a time limit


def _placed(config: Config, n: int, seed: int = 0) -> tuple[Worlds, Turnover]:
    """n worlds in random 11-obstacle maps, with their turnover started from round 0's streams."""
    worlds = Worlds(config, n)
    turnover = Turnover(config, n, worlds.max_obstacles)
    for k in range(n):
        rng = np.random.default_rng(np.random.SeedSequence([seed, k]))
        worlds.place(k, random_map(rng, config))
        turnover.start_round(worlds, k, turnover_stream(rng, 0))
    return worlds, turnover


def _assert_clear(worlds: Worlds, config: Config) -> None:
    """Every obstacle is in the arena, clear of box, robots, goal disc and others, and where the physics has it."""
    w, h = config.arena_size
    half_w = config.box_size[1] / 2
    for k in range(worlds.n):
        obs = worlds.obstacles[k][~np.isnan(worlds.obstacles[k, :, 0])]
        for i, (x, y, r) in enumerate(obs):
            assert r <= x <= w - r and r <= y <= h - r
            gap = box_circle_gap(tuple(worlds.box_xy[k]), float(worlds.box_angle[k]), config.box_size, (x, y, r))
            assert gap >= max(dynamic.BOX_CLEARANCE, config.robot_radius)
            assert math.dist((x, y), worlds.goal_xy[k]) >= r + half_w + config.goal_tolerance
            assert all(math.dist((x, y), o[:2]) >= r + o[2] for o in obs[i + 1:])
            shape = worlds.obstacle_shapes[k][i]
            assert tuple(shape.offset) == (worlds.offsets[k, 0] + x, worlds.offsets[k, 1] + y)
            assert shape.radius == r


def test_the_default_is_the_static_world_and_keeps_every_key():
    """λ = 0 leaves the config's dict and cache key as before the field; both worlds train fused, the static one
    in the static world's loop (no turnover)."""
    assert "obstacle_turnover" not in Config().to_dict()
    assert Config(obstacle_turnover=0.0).to_dict() == Config().to_dict()
    assert entry_key({"job": 1}, Config(obstacle_turnover=0.0).to_dict(), "f") == entry_key({"job": 1},
                                                                                            Config().to_dict(), "f")
    assert Config(obstacle_turnover=0.01).to_dict()["obstacle_turnover"] == 0.01
    calls = []
    real = FusedLoop.advance
    try:
        FusedLoop.advance = lambda self, active: calls.append(self.turnover) or real(self, active)
        train("single", [1], 1, Config(max_steps=20))
        static = list(calls)
        train("single", [1], 1, Config(max_steps=20, obstacle_turnover=0.01))
    finally:
        FusedLoop.advance = real
    dynamic = calls[len(static):]
    assert static and all(t is None for t in static)
    assert dynamic and all(isinstance(t, Turnover) for t in dynamic)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -0.01, 1.5, "0.1"])
def test_an_invalid_rate_is_refused_by_name(value):
    """obstacle_turnover must be a finite number in [0, 1]; anything else is a ConfigError naming it."""
    with pytest.raises(ConfigError, match=r"Config.obstacle_turnover = .* must be a finite number in \[0, 1\]"):
        Config(obstacle_turnover=value)


def _cli_train(tmp_path, *sets: str) -> subprocess.CompletedProcess:
    """``boxpush train`` of one 30-step round into tmp_path/run with the given ``--set``s."""
    args = [a for kv in sets for a in ("--set", kv)]
    return subprocess.run([sys.executable, "-m", "boxpush", "train", "--algo", "single", "--seed", "0", "--rounds", "1",
                           "--max-steps", "30", "--out", "run", *args], cwd=tmp_path, capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=HANG)


def test_the_cli_takes_the_rate_and_refuses_a_bad_one_in_one_line(tmp_path):
    """``train --set obstacle_turnover=0.05`` trains; ``=2`` exits 2 with one line naming the field."""
    ok = _cli_train(tmp_path, "obstacle_turnover=0.05")
    assert ok.returncode == 0, ok.stderr
    assert "obstacle_turnover" in assert_one_line_error(_cli_train(tmp_path, "obstacle_turnover=2"))


def test_obstacles_turn_over_at_the_declared_hazard_and_never_overlap():
    """At λ = 0.02 turnovers are within 6 sigma of their binomial count (lifetime 1/λ) and always clear, 11 kept."""
    lam, steps = 0.02, 1500
    config = Config(obstacle_turnover=lam, n_obstacles_train=(11, 11))
    worlds, turnover = _placed(config, 8)
    present = int((~np.isnan(worlds.obstacles[:, :, 0])).sum())
    for t in range(steps):
        turnover.after_push(worlds)
        if t % 100 == 0:
            _assert_clear(worlds, config)
    _assert_clear(worlds, config)
    assert int((~np.isnan(worlds.obstacles[:, :, 0])).sum()) == present
    events = int(turnover.turnovers.sum() + turnover.kept.sum())
    trials = present * steps  # each obstacle goes after each push with probability λ: a binomial count
    sigma = math.sqrt(trials * lam * (1 - lam))
    assert abs(events - trials * lam) < 6 * sigma
    assert abs(trials / events - 1 / lam) < 0.2 / lam  # the mean lifetime, loosely
    assert turnover.kept.sum() < 0.01 * events  # giving up is rare at the defaults


def test_a_round_sees_its_obstacles_change_and_the_same_seed_repeats():
    """At λ = 0.05 a round's obstacles change between pushes; a seed repeats bit for bit; the static run differs."""
    config = Config(obstacle_turnover=0.05, max_steps=150)
    keys = [4, 8]
    streams = seed_streams(keys, config.replace(algorithm="single"))
    learner = make_learner(config, len(keys), streams)
    seen = []
    run_rounds(config, learner, keys, streams[0], 1,
               on_step=lambda worlds, a, steps, ended: seen.append(worlds.obstacles.copy()))
    changed = [not np.array_equal(a, b, equal_nan=True) for a, b in zip(seen, seen[1:])]
    assert sum(changed) > 5

    def run(c):
        res = train("single", [4, 8], 2, c)
        return res.log, res.tables.q

    (log1, q1), (log2, q2) = run(config), run(config)
    assert log1.equals(log2) and np.array_equal(q1, q2)
    assert not log1.equals(run(config.replace(obstacle_turnover=0.0))[0])


def test_a_resumed_dynamic_run_is_the_run_never_stopped():
    """A dynamic Trainer stopped after a chunk and restored ends with the unstopped run's log and tables."""
    from boxpush.training import Trainer
    config = Config(obstacle_turnover=0.05, max_steps=100, sync_rounds=1)
    whole = train("single", [2], 3, config)
    first = Trainer("single", [2], 3, config)
    first.run_chunk()
    resumed = Trainer("single", [2], 3, config)
    resumed.restore(first.state())
    res = resumed.run()
    assert res.log.equals(whole.log) and np.array_equal(res.tables.q, whole.tables.q)


def test_evaluation_runs_in_the_dynamic_world():
    """evaluate at λ > 0, on random maps and on Fig. 6a's map, gives the same rows twice, unlike the static world's."""
    from boxpush.evaluation import evaluate
    from boxpush.training import Tables
    tables = Tables.zeros("single", Config(max_steps=200), 2)
    dyn = Config(max_steps=200, obstacle_turnover=0.05)
    for scene in ("random", None):
        kw = {} if scene is None else {"scene": scene}
        a, b = evaluate(tables, rounds=2, config=dyn, **kw), evaluate(tables, rounds=2, config=dyn, **kw)
        assert a.equals(b)
        assert not a.equals(evaluate(tables, rounds=2, config=dyn.replace(obstacle_turnover=0.0), **kw))


RUN = """
import hashlib, json, sys
import numpy as np
from boxpush import Config, evaluate, train
from boxpush.engine.fused import FusedLoop
fused = []
real = FusedLoop.advance
FusedLoop.advance = lambda self, active: fused.append(1) or real(self, active)
config = Config(max_steps=120, sync_rounds=2, obstacle_turnover=0.02)
out = {}
for algo in ("single", "team"):
    for seeds in ([3], [5, 3, 9]):
        res = train(algo, seeds, 3, config)
        k = seeds.index(3)
        log = res.log[res.log.seed == 3].reset_index(drop=True)
        h = hashlib.sha256(log.to_csv(index=False).encode())
        h.update(np.ascontiguousarray(res.tables.arrays["q"][k]).tobytes())
        ev = evaluate(res.tables.select(k), "random", 2, config.replace(n_obstacles_train=(11, 11), max_steps=200))
        out[f"{algo} {len(seeds)}"] = [h.hexdigest(), ev.to_csv(index=False)]
print(json.dumps({"runs": out, "fused calls": len(fused)}))
"""


@functools.lru_cache
def _run(switch: str, version: str) -> dict:
    """RUN's hashes and test rows under the two switches (once per pair)."""
    env = dict(os.environ, BOXPUSH_FUSED=switch, BOXPUSH_RESULTS_VERSION=version)
    out = subprocess.run([sys.executable, "-c", RUN], env=env, capture_output=True, text=True, cwd=ROOT, timeout=HANG)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("version", ["1", "2"])
def test_both_loops_give_the_same_dynamic_rounds(version):
    """At λ > 0 BOXPUSH_FUSED=0 (step by step, pymunk's public API) and 1 (fused) give single-agent Q's and Team
    Q's logs, tables and test rows alike."""
    plain, fused = _run("0", version), _run("1", version)
    assert plain["fused calls"] == 0 and fused["fused calls"] > 0
    assert plain["runs"] == fused["runs"]


def test_a_seed_is_batch_free_in_the_dynamic_world():
    """Under results version 2 at λ > 0, seed 3's fused training log, table and test rows are alike alone and in a
    batch."""
    out = _run("1", "2")["runs"]
    for algo in ("single", "team"):
        assert out[f"{algo} 1"] == out[f"{algo} 3"]


def test_the_renderer_draws_the_obstacles_of_each_frame(tmp_path, monkeypatch):
    """render_round at λ = 0.2 draws frames whose obstacles differ from the scene's and from each other."""
    from boxpush.config import fig6_map
    from boxpush.figures import rendering
    from boxpush.training import Tables
    drawn = []
    real = rendering.draw_frame
    monkeypatch.setattr(rendering, "draw_frame", lambda config, xy, angle, goal, obstacles, *a, **kw:
                        drawn.append(np.array(obstacles)) or real(config, xy, angle, goal, obstacles, *a, **kw))
    rendering.render_round(Tables.zeros("single"), config=Config(obstacle_turnover=0.2), path=tmp_path / "d.gif",
                           every=5, max_steps=20, dpi=20)
    scene = np.array(fig6_map().obstacles)
    assert len(drawn) >= 4 and np.array_equal(drawn[0], scene)
    assert not np.array_equal(drawn[-1], scene) and not np.array_equal(drawn[1], drawn[2])


def test_the_env_turns_obstacles_over_and_a_copy_replays_them():
    """The env at λ = 0.2: obstacles and state() change, reset(seed) repeats, a pickled copy goes on alike."""
    import pickle

    from boxpush.env import BoxPushingEnv

    def episode(env, pushes):
        out = []
        for _ in range(pushes):
            obs, *_ = env.step({a: 0 for a in env.agents})
            out.append((env.worlds.obstacles.copy(), env.state(), obs))
        return out

    env = BoxPushingEnv(obstacle_turnover=0.2)
    env.reset(seed=1)
    scene = np.array(env.scene.obstacles)
    first = episode(env, 10)
    assert not np.array_equal(first[-1][0][0], scene)
    assert not np.array_equal(first[0][1], first[-1][1])
    copy = pickle.loads(pickle.dumps(env))
    later, later_copy = episode(env, 5), episode(copy, 5)
    assert all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) for a, b in zip(later, later_copy))
    env.reset(seed=1)
    again = episode(env, 10)
    assert all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) for a, b in zip(first, again))
