"""Hostile input (issue 12): every case ends in exit 2 with one line naming the problem, or
reads back identical; nothing that existed is lost; the kernels are never driven out of bounds.

Most command-line cases run in-process through `cli.main` (fast); cases that need a real
process (signals, locks, FIFOs, a full disk) run as subprocesses.
"""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import boxpush.io.files as bf
import boxpush.io.logs as bl
from boxpush import Config, ConfigError, Map, Tables, Trainer, evaluate, fig6_map, train
from boxpush.cli.app import main
from boxpush.engine import RESULTS_VERSION
from boxpush.engine.kernels import SimulationError
from boxpush.engine.world import random_map
from boxpush.io.cache import RESULT_FORMAT, ResultCache
from boxpush.safeio import InputError, loads
from tests.scripts import ENV, HANG, message_lines

REFUSED_WITHIN = 120.0
"""Seconds within which bad input must be refused: it catches work started before the check
(minutes at the least), far above any machine's load."""

SMALL = Config(max_steps=30)
EASY = {"name": "easy", "box_xy": [300, 350], "box_angle": 0.0, "goal_xy": [360, 350], "obstacles": []}
PIN_BY_VERSION = {1: "a555af8cef7211a88d199a43206105ac0b7f17bd2449088059276845aa0886bb",
                  2: "3f66f604f22aba361effb8dc8160706679a31bbec7be0b775ad892ab262d01f3"}
"""Per results version, sha256 of `short_run_digest()` on conftest.RECORDED_ON (skipped elsewhere):
version 1's computed with main's code before the checks at the edge (commit a71b900), version 2's
with the code that made it the default."""


def short_run_digest() -> str:
    """Tables, logs and test logs of short single and Team Q runs, hashed."""
    h = hashlib.sha256()
    for algo in ("single", "team"):
        res = train(algo, [0, 7], rounds=6, config=Config(max_steps=150, sync_rounds=3))
        h.update(np.ascontiguousarray(res.tables.q).tobytes())
        for c in res.log.columns:
            h.update(res.log[c].to_numpy().tobytes())
        ev = evaluate(res.tables, fig6_map(), rounds=2, config=res.tables.config.replace(max_steps=150))
        for c in ev.columns.drop("contact_steps", errors="ignore"):  # a column added later (issue 9)
            h.update(np.asarray(ev[c].to_numpy()).tobytes())
    return h.hexdigest()


@pytest.mark.digest
def test_validation_leaves_valid_runs_bit_identical():
    """The checks at the edge and in the kernels change nothing for valid input: same bits as before them."""
    assert short_run_digest() == PIN_BY_VERSION[RESULTS_VERSION]


# --------------------------------------------------------------------------- inputs


def deep(n: int) -> str:
    return "[" * n + "]" * n


@pytest.fixture(scope="module")
def d(tmp_path_factory):
    """A folder of valid and hostile inputs."""
    d = tmp_path_factory.mktemp("hostile")
    bf.save_tables(d / "tables.npz", Tables.zeros("single", SMALL, k=1))
    (d / "easy.json").write_text(json.dumps(EASY))
    maps = {
        "nan_angle": '{"name": "m", "box_xy": [300, 350], "box_angle": NaN, "goal_xy": [360, 350]}',
        "inf_angle_obstacles": '{"box_xy": [300, 350], "box_angle": Infinity, "goal_xy": [360, 350], '
                               '"obstacles": [[600, 300, 40]]}',
        "huge_int": '{"box_xy": [300, 350], "box_angle": ' + "9" * 400 + ', "goal_xy": [360, 350]}',
        "big_float": '{"box_xy": [300, 350], "box_angle": 1e308, "goal_xy": [360, 350]}',
        "deep": deep(100_000),
        "list": json.dumps(list(range(200_000))),
        "goal_in_obstacle": json.dumps(EASY | {"goal_xy": [600, 300], "obstacles": [[600, 300, 40]]}),
        "string_angle": json.dumps(EASY | {"box_angle": "0"}),
        "bool_xy": json.dumps(EASY | {"box_xy": [True, 350]}),
        "obstacle_pair": json.dumps(EASY | {"obstacles": [[600, 300]]}),
        "obstacles_dict": json.dumps(EASY | {"obstacles": {"a": 1}}),
        "many_obstacles": json.dumps(EASY | {"obstacles": [[10 + i, 10, 0.1] for i in range(300)]}),
        "long_name": json.dumps(EASY | {"name": "n" * 10_000}),
        "latin1": b'{"name": "\xe9"}',
    }
    for name, text in maps.items():
        (d / f"{name}.json").write_bytes(text if isinstance(text, bytes) else text.encode())
    configs = {
        "physics_huge": '{"push_force": 1e308, "box_mass": 1e-300}',
        "dt_huge": '{"dt": 1e200}',
        "nan_tau": '{"tau": NaN}',
        "huge_int": '{"max_steps": ' + "9" * 400 + "}",
        "deep": deep(100_000),
        "far_goal": '{"min_start_goal_distance": 5000}',
        "small_arena": '{"arena_size": [100, 100]}',
        "huge_arena": '{"arena_size": [1e9, 700]}',
        "arena_scalar": '{"arena_size": 5}',
        "neg_radius": '{"obstacle_radius_train": [-1, 5]}',
        "travel": '{"push_force": 1000}',
        "map_nan": '{"map": {"box_xy": [300, 350], "box_angle": NaN, "goal_xy": [360, 350]}}',
        "rounds_huge": '{"rounds": 100000000000}',
        "tau_zero": '{"tau": 0, "tau_min": 0}',
        "list": "[1, 2]",
    }
    for name, text in configs.items():
        (d / f"cfg_{name}.json").write_text(text)
    os.mkfifo(d / "fifo")
    return d


def write_npz(path, arrays, meta):
    """An .npz in the tables format with arbitrary arrays and metadata."""
    bf.write_npz(path, arrays, meta)


def tables_meta(**changes):
    meta = {"format": bf.TABLES_FORMAT, "format_version": 1, "boxpush_version": "0.1.0", "algo": "single",
            "seeds": [0], "config": SMALL.replace(algorithm="single").to_dict()}
    return meta | changes


def zero_arrays(k=1):
    t = Tables.zeros("single", SMALL, k=k)
    return {"q": t.q, "tau": t.tau}


@pytest.fixture(scope="module")
def bad_tables(d):
    """Tables files that are well-formed archives holding hostile content."""
    out = {}
    z = zero_arrays()
    cases = {
        "nan_q": ({"q": np.full_like(z["q"], np.nan), "tau": z["tau"]}, tables_meta()),
        "inf_q": ({"q": np.full_like(z["q"], np.inf), "tau": z["tau"]}, tables_meta()),
        "tau_zero": ({"q": z["q"], "tau": np.zeros(1)}, tables_meta()),
        "tau_nan": ({"q": z["q"], "tau": np.full(1, np.nan)}, tables_meta()),
        "seeds_empty": (z, tables_meta(seeds=[])),
        "seed_huge": (z, tables_meta(seeds=[2**64])),
        "seed_400_digits": (z, tables_meta(seeds=[10**400])),
        "deep_meta": (z, tables_meta(extra=json.loads(deep(50)))),
    }
    for name, (arrays, meta) in cases.items():
        write_npz(d / f"{name}.npz", arrays, meta)
        out[name] = d / f"{name}.npz"
    # metadata nested 100,000 deep (json.dumps cannot write it: patch the member by hand)
    text = json.dumps(tables_meta() | {"arrays": {}})
    text = text.replace('"arrays": {}', '"x": ' + deep(100_000) + ', "arrays": {}')
    path = d / "deep_100k.npz"
    with zipfile.ZipFile(path, "w") as zf, zf.open("metadata.npy", "w") as f:
        np.lib.format.write_array(f, np.array(text))
    out["deep_100k"] = path
    # team tables with negative visit counts
    team = Tables.zeros("team", SMALL, k=1)
    write_npz(d / "neg_visits.npz", {"q": team.q, "visits": team.visits - 1},
              tables_meta(algo="team", config=SMALL.replace(algorithm="team").to_dict()))
    out["neg_visits"] = d / "neg_visits.npz"
    # an .npy header claiming 1000x the data the member holds: refused before allocating
    good = zipfile.ZipFile(d / "tables.npz")
    path = d / "big_header.npz"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for info in good.infolist():
            data = good.read(info)
            if info.filename == "q.npy":
                data = data.replace(b"(1, 3, 8192, 6)", b"(1,3,8192000,6)")  # same header length
            zf.writestr(info.filename, data)
    out["big_header"] = path
    return out


# --------------------------------------------------------------------------- the command line, in-process


def run_cli(capsys, *args, cwd):
    """`main(args)` in `cwd`: (status, stderr lines)."""
    old = os.getcwd()
    os.chdir(cwd)
    try:
        status = main([str(a) for a in args], prog="boxpush")
    except SystemExit as e:  # argparse's refusals
        status = e.code
    finally:
        os.chdir(old)
    return status, message_lines(capsys.readouterr().err)


EV = ["evaluate", "--rounds", "1", "--out", "o", "--max-steps", "20"]
TRAIN = ["train", "--algo", "single", "--rounds", "2", "--max-steps", "20", "--out", "o"]
SWEEP = ["sweep", "--algo", "single", "--rounds", "1", "--max-steps", "20", "--workers", "1"]
CLI_CASES = {  # case: (arguments ({d} the inputs folder), what the one line must contain)
    "map NaN angle": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/nan_angle.json"], "nan_angle.json"),
    "map infinite angle with obstacles": ([*EV, "--tables", "{d}/tables.npz", "--map",
                                           "{d}/inf_angle_obstacles.json"], "inf_angle_obstacles.json"),
    "map 400-digit integer": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/huge_int.json"], "digits"),
    "map 1e308 angle": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/big_float.json"], "box_angle"),
    "map 100k deep": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/deep.json"], "deep.json"),
    "map list of 200k numbers": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/list.json"], "list.json"),
    "map goal inside obstacle": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/goal_in_obstacle.json"],
                                 "inside obstacle"),
    "map string angle": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/string_angle.json"], "box_angle"),
    "map bool coordinate": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/bool_xy.json"], "box_xy"),
    "map obstacle of two numbers": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/obstacle_pair.json"],
                                    "obstacle 0"),
    "map obstacles a dict": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/obstacles_dict.json"], "obstacles"),
    "map 300 obstacles": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/many_obstacles.json"], "at most"),
    "map long name": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/long_name.json"], "name"),
    "map not UTF-8": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/latin1.json"], "latin1.json"),
    "map /dev/zero": ([*EV, "--tables", "{d}/tables.npz", "--map", "/dev/zero"], "/dev/zero"),
    "map a folder": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}"], "folder"),
    "map FIFO": ([*EV, "--tables", "{d}/tables.npz", "--map", "{d}/fifo"], "FIFO"),
    "tables FIFO": ([*EV, "--tables", "{d}/fifo", "--map", "{d}/easy.json"], "FIFO"),
    "tables /dev/zero": ([*EV, "--tables", "/dev/zero", "--map", "{d}/easy.json"], "/dev/zero"),
    "config huge push over tiny mass": ([*TRAIN, "--config", "{d}/cfg_physics_huge.json"], "push_force"),
    "config dt 1e200": ([*TRAIN, "--config", "{d}/cfg_dt_huge.json"], "dt"),
    "config NaN tau": ([*TRAIN, "--config", "{d}/cfg_nan_tau.json"], "NaN"),
    "config 400-digit integer": ([*TRAIN, "--config", "{d}/cfg_huge_int.json"], "digits"),
    "config 100k deep": ([*TRAIN, "--config", "{d}/cfg_deep.json"], "cfg_deep.json"),
    "config start-goal farther than the arena": ([*TRAIN, "--config", "{d}/cfg_far_goal.json"],
                                                 "min_start_goal_distance"),
    "config box larger than arena": ([*TRAIN, "--config", "{d}/cfg_small_arena.json"], "box_size"),
    "config arena 1e9": ([*TRAIN, "--config", "{d}/cfg_huge_arena.json"], "arena_size"),
    "config arena a number": ([*TRAIN, "--config", "{d}/cfg_arena_scalar.json"], "arena_size"),
    "config negative obstacle radius": ([*TRAIN, "--config", "{d}/cfg_neg_radius.json"], "obstacle_radius_train"),
    "config push moves box through walls": ([*TRAIN, "--config", "{d}/cfg_travel.json"], "push_force"),
    "config map with NaN": ([*TRAIN, "--config", "{d}/cfg_map_nan.json"], "NaN"),
    "config rounds 1e11": ([*TRAIN, "--config", "{d}/cfg_rounds_huge.json"], "rounds"),
    "config tau 0": ([*TRAIN, "--config", "{d}/cfg_tau_zero.json"], "tau"),
    "config a list": ([*TRAIN, "--config", "{d}/cfg_list.json"], "cfg_list.json"),
    "config FIFO": ([*TRAIN, "--config", "{d}/fifo"], "FIFO"),
    "max-steps of 30 nines": ([*TRAIN, "--max-steps", "9" * 30], "--max-steps"),
    "max-steps 10**7": ([*TRAIN, "--max-steps", "10000000"], "--max-steps"),
    "seed 2**64": ([*TRAIN, "--seed", str(2**64)], "--seed"),
    "seed 2**63": ([*TRAIN, "--seed", str(2**63)], "--seed"),
    "seed of 5000 digits": ([*TRAIN, "--seed", "1" * 5000], "--seed"),
    "rounds 10**12": (["train", "--algo", "single", "--rounds", str(10**12), "--out", "o"], "--rounds"),
    "evaluate rounds 10**9": (["evaluate", "--tables", "{d}/tables.npz", "--map", "{d}/easy.json", "--rounds",
                               "1000000000", "--out", "o"], "--rounds"),
    "train --out ''": (["train", "--algo", "single", "--out", ""], "--out"),
    "train --out /dev/null": (["train", "--algo", "single", "--out", "/dev/null"], "/dev/null"),
    "evaluate --out ''": ([*EV[:3], "--out", "", "--tables", "{d}/tables.npz", "--map", "{d}/easy.json"], "--out"),
    "render --out /dev/null --force": (["render", "--tables", "{d}/tables.npz", "--map", "{d}/easy.json", "--out",
                                        "/dev/null", "--force"], "/dev/null"),
    "render --out ''": (["render", "--tables", "{d}/tables.npz", "--map", "{d}/easy.json", "--out", ""], "--out"),
    "sweep duplicate seeds": ([*SWEEP, "--seed", "0", "0"], "repeats 0"),
    "sweep --set algorithm": ([*SWEEP, "--seed", "0", "--set", "algorithm=team"], "--algo"),
    "sweep --set rounds": ([*SWEEP, "--seed", "0", "--set", "rounds=5"], "--rounds"),
    "sweep --set max_steps and --max-steps": ([*SWEEP, "--seed", "0", "--set", "max_steps=5"], "--max-steps"),
    "sweep --set twice": ([*SWEEP, "--seed", "0", "--set", "tau=0.5", "--set", "tau=0.6"], "twice"),
    "sweep --set NaN": ([*SWEEP, "--seed", "0", "--set", "tau=NaN"], "tau"),
    "sweep --set infeasible": ([*SWEEP, "--seed", "0", "--set", "min_start_goal_distance=5000"],
                               "min_start_goal_distance"),
    "sweep --cache /dev/null": ([*SWEEP, "--seed", "0", "--cache", "/dev/null"], "/dev/null"),
    "sweep --out FILE": ([*SWEEP, "--seed", "0", "--out", "{d}/easy.json"], "easy.json"),
    "sweep --out ''": ([*SWEEP, "--seed", "0", "--out", ""], "--out"),
    "sweep dead scheduler": ([*SWEEP, "--seed", "0", "--scheduler", "tcp://127.0.0.1:9"], "scheduler"),
    "sweep malformed scheduler": ([*SWEEP, "--seed", "0", "--scheduler", "http://x"], "tcp://HOST:PORT"),
    "sweep --workers 10**9": ([*SWEEP, "--seed", "0", "--workers", str(10**9)], "--workers"),
    "sweep test rounds 10**9": ([*SWEEP, "--seed", "0", "--test-rounds", str(10**9)], "--test-rounds"),
    "study dead scheduler": (["study", "--scale", "quick", "--scheduler", "tcp://127.0.0.1:9"], "scheduler"),
}
TABLES_CASES = ["nan_q", "inf_q", "tau_zero", "tau_nan", "seeds_empty", "seed_huge", "seed_400_digits",
                "deep_100k", "neg_visits", "big_header"]


@pytest.mark.parametrize("case", list(CLI_CASES))
def test_hostile_command_line_exits_2_with_one_line(tmp_path, capsys, d, case):
    """Each hostile argument or input file exits 2 with one short line naming it; nothing is written."""
    args, must = CLI_CASES[case]
    start = time.monotonic()
    status, lines = run_cli(capsys, *[a.format(d=d) for a in args], cwd=tmp_path)
    assert status == 2 and len(lines) == 1, (status, lines)
    assert must.format(d=d) in lines[0] and len(lines[0]) < 600, lines[0]
    assert not list(tmp_path.iterdir()) and time.monotonic() - start < REFUSED_WITHIN


@pytest.mark.parametrize("case", TABLES_CASES)
def test_hostile_tables_are_refused_by_name(tmp_path, capsys, d, bad_tables, case):
    """Tables with NaN/inf, tau <= 0, negative visits, bad seeds, deep metadata or a lying header: exit 2, one line."""
    status, lines = run_cli(capsys, *EV, "--tables", bad_tables[case], "--map", d / "easy.json", cwd=tmp_path)
    assert status == 2 and len(lines) == 1 and str(bad_tables[case]) in lines[0], lines
    with pytest.raises(bf.FileFormatError, match=case):
        bf.load_tables(bad_tables[case])


def test_a_lying_npy_header_is_refused_before_allocating(bad_tables):
    """A header claiming 1000x the member's bytes is refused from the header: nothing large is allocated."""
    import tracemalloc

    tracemalloc.start()
    with pytest.raises(bf.FileFormatError, match="claims"):
        bf.load_tables(bad_tables["big_header"])
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50 * 2**20


def test_cache_entries_that_are_deep_or_name_missing_arrays_are_recomputed(tmp_path):
    """A cache entry naming an array it lacks, or with 100k-deep metadata, is invalid (None), not a crash."""
    cache = ResultCache(tmp_path)
    bf.write_npz(cache.path("k" * 64), {"train.a": np.zeros(2)},
                  {"format": RESULT_FORMAT, "format_version": 1, "key": "k" * 64, "columns": {"train": ["a", "b"]}})
    assert cache.get("k" * 64) is None and not cache.is_valid("k" * 64)
    text = json.dumps({"format": RESULT_FORMAT, "format_version": 1, "key": "j" * 64, "x": [], "arrays": {}})
    with zipfile.ZipFile(cache.path("j" * 64), "w") as zf, zf.open("metadata.npy", "w") as f:
        np.lib.format.write_array(f, np.array(text.replace("[]", deep(100_000))))
    assert cache.get("j" * 64) is None
    entries = sorted(p.name for p in tmp_path.glob("*.npz"))
    assert sorted(p.name for p in cache.prune()) == entries and len(entries) == 2


def test_checkpoint_with_deep_or_huge_metadata_is_refused(tmp_path):
    """A checkpoint whose metadata is 100k deep or holds a 400-digit seed is refused by name."""
    tr = Trainer("single", [1], 2, SMALL)
    bf.save_checkpoint(tmp_path, tr)
    path = tmp_path / bf.CHECKPOINT_NAME
    with zipfile.ZipFile(path) as zf:
        members = {i.filename: zf.read(i) for i in zf.infolist()}
    meta = json.loads(np.load(path)["metadata"][()])
    for bad in (json.dumps(meta).replace('"rounds_done": 0', '"rounds_done": ' + deep(100_000)),
                json.dumps(meta).replace('"seeds": [1]', '"seeds": [' + "9" * 400 + "]")):
        with zipfile.ZipFile(path, "w") as zf:
            for name, data in members.items():
                if name == "metadata.npy":
                    with zf.open(name, "w") as f:
                        np.lib.format.write_array(f, np.array(bad))
                else:
                    zf.writestr(name, data)
        with pytest.raises(bf.FileFormatError, match=str(path)):
            bf.load_checkpoint(tmp_path)


# --------------------------------------------------------------------------- kernels and scenes


def test_a_non_finite_pose_stops_the_run_instead_of_indexing_out_of_bounds(monkeypatch):
    """A pose that becomes NaN mid-round raises SimulationError naming the world; no table is touched."""
    import boxpush.engine.world as bw

    real_push = bw.Worlds.push
    calls = {"n": 0}

    def push(self, actions, active=None):
        force = real_push(self, actions, active)
        calls["n"] += 1
        if calls["n"] == 5:
            self.box_angle = self.box_angle.copy()
            self.box_angle[-1] = np.nan
        return force

    monkeypatch.setattr(bw.Worlds, "push", push)
    monkeypatch.setattr("boxpush.rounds.fused_loop", lambda *a: None)  # the loop that calls Worlds.push
    tr = Trainer("single", [0, 1], 2, SMALL)
    before = tr.learner.q.copy()
    with pytest.raises(SimulationError, match="world 1"):
        tr.run()
    assert np.isfinite(tr.learner.q).all() and tr.rounds_done == 0 and before.shape == tr.learner.q.shape


def test_non_finite_pose_in_train_keeps_the_checkpoint(tmp_path, capsys, monkeypatch):
    """`train` whose simulation turns NaN exits 2 with one line; the last checkpoint stays, marked failed."""
    import boxpush.engine.world as bw

    real_push = bw.Worlds.push
    calls = {"n": 0}

    def push(self, actions, active=None):
        force = real_push(self, actions, active)
        calls["n"] += 1
        if calls["n"] == 70:
            self.box_xy = np.full_like(self.box_xy, np.inf)
        return force

    monkeypatch.setattr(bw.Worlds, "push", push)
    monkeypatch.setattr("boxpush.rounds.fused_loop", lambda *a: None)  # the loop that calls Worlds.push
    status, lines = run_cli(capsys, "train", "--algo", "single", "--rounds", "6", "--max-steps", "20",
                            "--checkpoint-every", "2", "--out", "o", cwd=tmp_path)
    assert status == 2 and len(lines) == 1 and "non-finite" in lines[0] and "checkpoint" in lines[0], lines
    state = bf.load_checkpoint(tmp_path / "o")
    assert 0 < state["rounds_done"] < 6
    assert json.loads((tmp_path / "o" / "run.json").read_text())["status"].startswith("failed")


def test_extreme_valid_physics_runs_finite():
    """The edges of the documented physics ranges run without leaving the finite numbers."""
    for c in (Config(push_force=1e-6, box_mass=1e6, gravity=1e-3, dt=1e-3, max_steps=20),
              Config(push_force=6.6, box_mass=1.0, gravity=1e3, dt=1.0, c_f=0.0, c_t=0.0, max_steps=20),
              Config(push_force=1e6, box_mass=1e6, dt=1e-3 * 6, max_steps=20)):
        res = train("single", [0], 2, c)
        assert np.isfinite(res.log["final_distance"]).all()


def test_random_map_fails_clearly_when_the_distance_is_rare():
    """A start-goal distance the arena allows but almost never draws ends in ConfigError, not a hang."""
    c = Config()
    c = c.replace(min_start_goal_distance=c.farthest_start_goal - 1e-6)
    start = time.monotonic()
    with pytest.raises(ConfigError, match="min_start_goal_distance"):
        random_map(np.random.default_rng(0), c)
    assert time.monotonic() - start < REFUSED_WITHIN


# --------------------------------------------------------------------------- properties


hostile_numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-(10**400), 10**400),
                            st.booleans(), st.none(), st.text(max_size=3))


@settings(max_examples=300, deadline=None)
@given(x=hostile_numbers, y=hostile_numbers, angle=hostile_numbers, r=hostile_numbers)
def test_maps_of_any_numbers_are_valid_or_refused(x, y, angle, r):
    """Any numbers in a map give a Map whose every number is finite, or a ConfigError; nothing else."""
    try:
        m = Map.from_dict({"box_xy": [x, 350], "box_angle": angle, "goal_xy": [600, y], "obstacles": [[800, 100, r]]})
        m.check(Config())
    except ConfigError as e:
        assert len(str(e)) < 400
        return
    assert all(np.isfinite(v) for v in (*m.box_xy, m.box_angle, *m.goal_xy, *m.obstacles[0]))


config_fields = st.sampled_from(["beta", "tau", "tau_min", "epsilon", "c_d", "c_f", "c_t", "l", "push_force",
                                 "box_mass", "gravity", "dt", "robot_radius", "detection_radius", "goal_tolerance",
                                 "min_start_goal_distance", "max_steps", "rounds", "n_robots", "sync_rounds",
                                 "glie_c", "glie_exponent", "arena_size", "box_size", "obstacle_radius_train",
                                 "n_obstacles_train", "algorithm", "map"])


@settings(max_examples=300, deadline=None)
@given(changes=st.dictionaries(config_fields, st.one_of(hostile_numbers, st.lists(hostile_numbers, max_size=3)),
                               max_size=3))
def test_configs_of_any_values_are_valid_or_refused(tmp_path_factory, changes):
    """A config file of any values loads as a Config within the documented ranges, or is refused in one line."""
    path = tmp_path_factory.mktemp("cfg") / "c.json"
    path.write_text(json.dumps(changes, allow_nan=True))
    try:
        c = bf.load_config(path)
    except ConfigError as e:
        assert str(path) in str(e) and len(str(e)) < 600 and "\n" not in str(e)
        return
    travel = c.push_force * c.n_robots / c.box_mass * c.dt**2
    assert travel <= c.box_size[1] / 2 and c.min_start_goal_distance <= c.farthest_start_goal
    assert np.isfinite([c.tau, c.dt, c.push_force, c.box_mass, c.gravity, *c.arena_size]).all()


@settings(max_examples=200, deadline=None)
@given(text=st.recursive(st.one_of(st.floats(), st.integers(), st.text(max_size=4), st.none()),
                         lambda kids: st.lists(kids, max_size=3) | st.dictionaries(st.text(max_size=3), kids,
                                                                                   max_size=3)).map(
    lambda v: json.dumps(v, allow_nan=True)))
def test_json_reader_parses_or_refuses(text):
    """The limited JSON reader returns what json.loads does for finite input, else InputError."""
    try:
        v = loads(text)
    except InputError:
        assert "NaN" in text or "Infinity" in text
        return
    assert v == json.loads(text)


@pytest.fixture(scope="module")
def sample_files(tmp_path_factory):
    """A tables file, a checkpoint and a log, with what they read back as."""
    d = tmp_path_factory.mktemp("bytes")
    res = train("single", [2], 2, Config(max_steps=20))
    bf.save_tables(d / "tables.npz", res.tables)
    team = train("team", [2], 1, Config(max_steps=20, n_robots=2))
    bf.save_tables(d / "team.npz", team.tables)
    tr = Trainer("single", [3, 4], 4, Config(max_steps=20, sync_rounds=2))
    tr.run_chunk()
    (d / "ck").mkdir()
    bf.save_checkpoint(d / "ck", tr)
    bl.save_log(d / "log.csv", tr.log, config=tr.config, seeds=tr.seeds)
    return d


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (np.ndarray,)):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if hasattr(a, "to_dict") and hasattr(a, "columns"):
        return a.equals(b) and list(a.dtypes) == list(b.dtypes)
    return a == b


def _tables_view(t: Tables):
    return {"algo": t.algo, "arrays": dict(t.arrays), "seeds": t.seeds, "config": t.config}


READERS = {
    "tables.npz": (lambda p: _tables_view(bf.load_tables(p))),
    "team.npz": (lambda p: _tables_view(bf.load_tables(p))),
    "ck/checkpoint.npz": (lambda p: bf.load_checkpoint(p.parent)),
    "log.csv": (lambda p: bl.load_log(p)),
}


@pytest.mark.parametrize("name", list(READERS))
@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_every_byte_flip_or_cut_is_refused_by_name_or_reads_identical(tmp_path_factory, sample_files, name, data):
    """One flipped byte or a cut anywhere in a tables, checkpoint or log file: refused by name, or the same content."""
    src = sample_files / name
    raw = src.read_bytes()
    read = READERS[name]
    expected = read(src)
    pos = data.draw(st.integers(0, len(raw) - 1), label="position")
    if data.draw(st.booleans(), label="cut"):
        damaged = raw[:pos]
    else:
        damaged = bytearray(raw)
        damaged[pos] ^= data.draw(st.integers(1, 255), label="xor")
        damaged = bytes(damaged)
    d = tmp_path_factory.mktemp("flip")
    path = d / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(damaged)
    try:
        got = read(path)
    except bf.FileFormatError as e:
        assert str(path) in str(e) and "\n" not in str(e)
        return
    assert _same(got, expected)


def test_every_flip_of_the_npy_headers_is_refused_or_identical(tmp_path, sample_files):
    """Every byte of every member's .npy header flipped (inside the compression): refused by name or identical."""
    src = tmp_path / "zeros.npz"
    bf.save_tables(src, Tables.zeros("single", SMALL))
    expected = _tables_view(bf.load_tables(src))
    with zipfile.ZipFile(src) as zf:
        members = {i.filename: zf.read(i) for i in zf.infolist()}
    tried = 0
    for target, payload in members.items():
        header_len = 128 if payload[6] == 1 else 256  # numpy pads headers to 64-byte multiples; ours fit
        for pos in range(min(header_len, len(payload))):
            bad = bytearray(payload)
            bad[pos] ^= 0x55
            path = tmp_path / f"{target}.{pos}.npz"
            with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
                for name, data in members.items():
                    zf.writestr(name, bytes(bad) if name == target else data)
            try:
                got = _tables_view(bf.load_tables(path))
            except bf.FileFormatError as e:
                assert str(path) in str(e)
            else:
                assert _same(got, expected)
            path.unlink()
            tried += 1
    assert tried > 300


# --------------------------------------------------------------------------- real processes


def boxpush(*args, cwd, timeout=HANG, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "boxpush", *map(str, args)], cwd=cwd, env=ENV, capture_output=True,
                          text=True, stdin=subprocess.DEVNULL, timeout=timeout, **kw)


def start(*args, cwd) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "boxpush", *map(str, args)], cwd=cwd, env=ENV,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def wait_for_checkpoint(folder: Path, proc, rounds: int, timeout: float = HANG) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        path = folder / bf.CHECKPOINT_NAME
        if path.exists():
            with __import__("contextlib").suppress(bf.FileFormatError):
                done = bf.load_checkpoint(folder)["rounds_done"]
                if done >= rounds:
                    return done
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    raise AssertionError("no checkpoint in time")


LONG = ["train", "--algo", "single", "--rounds", "400", "--max-steps", "100", "--checkpoint-every", "2"]


@pytest.mark.parametrize("delay", [0.2, 0.4, 1.0, 1.8])
def test_sigint_at_any_moment_is_one_line_and_exit_130(tmp_path, delay):
    """Ctrl-C while the libraries load, while the command starts or while it trains: exit 130, one line.

    (Not before ~0.1 s: then the signal lands in the interpreter's own start-up, before any
    code of the package exists.)"""
    proc = start(*LONG, "--out", "o", cwd=tmp_path)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=HANG)
    assert proc.returncode == 130, err
    assert len(message_lines(err)) == 1 and "Traceback" not in err, err


def test_a_second_process_is_refused_while_a_run_holds_the_folder(tmp_path):
    """A second `train --resume` or a `train --force` into a live run's folder is refused; the run goes on."""
    endless = [*LONG[:4], "100000", *LONG[5:]]  # still running after two refused starts on a slow machine
    proc = start(*endless, "--seed", "1", "--out", "o", cwd=tmp_path)
    try:
        wait_for_checkpoint(tmp_path / "o", proc, 2)
        for extra in (["--resume"], ["--force"]):
            r = boxpush(*endless, "--seed", "1", "--out", "o", *extra, cwd=tmp_path)
            assert r.returncode == 2 and "another boxpush process" in r.stderr and len(r.stderr.splitlines()) == 1
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=HANG)
    finally:
        proc.kill()
    assert proc.returncode == 143, err
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["checkpoint.npz", "run.json"]


def test_force_keeps_the_old_run_until_the_new_one_is_complete(tmp_path):
    """`train --force` stopped half-way leaves the old results whole; `--resume` finishes it and swaps it in."""
    args = ["train", "--algo", "single", "--rounds", "2", "--max-steps", "20", "--out", "o"]
    assert boxpush(*args, "--seed", "1", cwd=tmp_path).returncode == 0
    old = {n: (tmp_path / "o" / n).read_bytes() for n in ("tables.npz", "log.csv", "run.json")}
    proc = start(*LONG, "--seed", "2", "--out", "o", "--force", cwd=tmp_path)
    try:
        wait_for_checkpoint(tmp_path / "o" / ".boxpush-new", proc, 2)
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=HANG)
    finally:
        proc.kill()
    assert proc.returncode == 143
    assert {n: (tmp_path / "o" / n).read_bytes() for n in old} == old
    r = boxpush(*LONG[:4], "8", *LONG[5:], "--seed", "2", "--out", "o", "--resume", cwd=tmp_path)
    assert r.returncode == 2 and "--rounds" in r.stderr  # the staged run is the one resumed, and checked
    r = boxpush(*LONG[:4], "8", *LONG[5:], "--seed", "2", "--out", "o", "--force", cwd=tmp_path)  # over, to the end
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["log.csv", "log.csv.json", "run.json", "tables.npz"]
    assert bf.load_tables(tmp_path / "o" / "tables.npz").seeds == (2,)


def test_seeds_near_2_63_stay_integers_through_sigterm_and_resume(tmp_path):
    """The largest seed survives SIGTERM + --resume as an int64 in the log and an int in run.json."""
    big = 2**63 - 1
    proc = start(*LONG[:4], "8", *LONG[5:], "--seed", big, "--seed", 0, "--out", "o", cwd=tmp_path)
    try:
        wait_for_checkpoint(tmp_path / "o", proc, 2)
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=HANG)
    finally:
        proc.kill()
    r = boxpush(*LONG[:4], "8", *LONG[5:], "--seed", big, "--seed", 0, "--out", "o", "--resume", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    log = bl.load_log(tmp_path / "o" / "log.csv")
    assert log["seed"].dtype == np.int64 and set(log["seed"]) == {big, 0}
    assert json.loads((tmp_path / "o" / "run.json").read_text())["seeds"] == [big, 0]


def test_a_damaged_run_record_is_refused_on_resume(tmp_path):
    """--resume with run.json replaced by garbage exits 2 naming it, and the checkpoint is untouched."""
    (tmp_path / "o").mkdir()
    bf.save_checkpoint(tmp_path / "o", Trainer("single", [0], 4, Config(max_steps=20, sync_rounds=2)))
    before = (tmp_path / "o" / bf.CHECKPOINT_NAME).read_bytes()
    for garbage in (b"\x00garbage", b'{"format": "boxpush-run", "history": 3}', deep(100_000).encode()):
        (tmp_path / "o" / "run.json").write_bytes(garbage)
        r = boxpush("train", "--out", "o", "--resume", cwd=tmp_path)
        assert r.returncode == 2 and "run.json" in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr
    assert (tmp_path / "o" / bf.CHECKPOINT_NAME).read_bytes() == before


def test_fifo_inputs_never_block(tmp_path):
    """A FIFO as --map, --tables or --config is refused at once in a real process (nothing opens it)."""
    os.mkfifo(tmp_path / "f")
    bf.save_tables(tmp_path / "t.npz", Tables.zeros("single", SMALL))
    cases = [["evaluate", "--tables", "t.npz", "--map", "f", "--rounds", "1", "--out", "o"],
             ["evaluate", "--tables", "f", "--map", "x", "--rounds", "1", "--out", "o"],
             ["train", "--algo", "single", "--config", "f", "--out", "o"]]
    with ThreadPoolExecutor(2) as pool:
        for r in pool.map(lambda a: boxpush(*a, cwd=tmp_path), cases):
            assert r.returncode == 2 and "FIFO" in r.stderr and len(r.stderr.splitlines()) == 1, r.stderr


def _small_tmpfs(where: Path, size: str) -> Path | None:
    where.mkdir()
    if shutil.which("mount") is None or os.geteuid() != 0:
        return None
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], capture_output=True)
    return where if r.returncode == 0 else None


def test_force_on_a_full_disk_keeps_the_old_results(tmp_path):
    """On a full (small tmpfs) disk, `evaluate --force` and `train --force` fail in one line; the old results stay."""
    disk = _small_tmpfs(tmp_path / "disk", "1200k")
    if disk is None:
        pytest.skip("cannot mount a small tmpfs here (needs root and mount); the full-disk case is untested")
    try:
        bf.save_tables(tmp_path / "t.npz", Tables.zeros("single", SMALL))
        (tmp_path / "easy.json").write_text(json.dumps(EASY))
        ev = ["evaluate", "--tables", tmp_path / "t.npz", "--map", tmp_path / "easy.json", "--out", disk / "e"]
        assert boxpush(*ev, "--rounds", "1", cwd=tmp_path).returncode == 0
        train_args = ["train", "--algo", "single", "--rounds", "2", "--max-steps", "20", "--out", disk / "r"]
        assert boxpush(*train_args, cwd=tmp_path).returncode == 0
        old = {p: p.read_bytes() for p in disk.rglob("*") if p.is_file()}
        assert len(old) == 7  # evaluation.csv(.json), run.json; tables.npz, log.csv(.json), run.json
        fd = os.open(disk / "filler", os.O_WRONLY | os.O_CREAT)  # fill the disk
        try:
            while os.write(fd, b"\0" * 4096):
                pass
        except OSError:
            pass
        finally:
            os.close(fd)
        r = boxpush(*ev, "--rounds", "50", "--force", cwd=tmp_path)
        assert r.returncode == 2 and len(message_lines(r.stderr)) == 1, r.stderr
        r = boxpush(*train_args, "--force", cwd=tmp_path)
        assert r.returncode == 2 and len(message_lines(r.stderr)) == 1, r.stderr
        assert {p: p.read_bytes() for p in old} == old
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)
