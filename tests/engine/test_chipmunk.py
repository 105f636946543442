"""Tests of boxpush.engine.chipmunk: pymunk's internals behind one door, and the switch to pymunk's public API."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from boxpush.engine import chipmunk

ROOT = Path(__file__).resolve().parents[2]
HANG = 1800  # a hang guard, not a time limit

RUN = """
import hashlib, json
import numpy as np
import boxpush
from boxpush import Config, evaluate, train
from boxpush.engine import chipmunk
from boxpush.engine.fused import FusedLoop

calls = []
real = FusedLoop.advance
FusedLoop.advance = lambda self, active: calls.append(1) or real(self, active)
config = Config(max_steps=120, sync_rounds=2)
rows = {}
for algo in boxpush.learner_names():
    res = train(algo, [3, 7, 1], 3, config)
    h = hashlib.sha256(res.log.to_csv(index=False).encode())
    for name in sorted(res.tables.arrays):
        h.update(name.encode() + np.ascontiguousarray(res.tables.arrays[name]).tobytes())
    ev = evaluate(res.tables, "random", 2, config.replace(n_obstacles_train=(11, 11), max_steps=200))
    rows[algo] = (h.hexdigest(), ev.to_csv(index=False))
print(json.dumps({"fused": chipmunk.FUSED, "private": chipmunk.lib is not None, "calls": len(calls), "rows": rows}))
"""


def _run(code: str, switch: str, *flags: str, version: str = "1") -> subprocess.CompletedProcess:
    env = dict(os.environ, BOXPUSH_FUSED=switch, BOXPUSH_RESULTS_VERSION=version)
    return subprocess.run([sys.executable, *flags, "-c", code], env=env, capture_output=True, text=True, cwd=ROOT,
                          timeout=HANG)


@pytest.mark.parametrize("version", ["1", pytest.param("2", marks=pytest.mark.slow)])
def test_the_public_api_gives_the_rows_of_the_fused_loop(version):
    """BOXPUSH_FUSED=0 (pymunk's public API, step by step) trains and tests every built-in learner to the same
    logs, tables and test rows, byte for byte, as the fused loop calling Chipmunk directly, under both results
    versions (one Space for the batch, one per world)."""
    runs = {}
    for switch in ("1", "0"):
        out = _run(RUN, switch, version=version)
        assert out.returncode == 0, out.stderr
        runs[switch] = json.loads(out.stdout.strip().splitlines()[-1])
    fused, public = runs["1"], runs["0"]
    assert fused["fused"] and fused["private"] and fused["calls"] > 0
    assert not public["fused"] and not public["private"] and public["calls"] == 0
    assert sorted(fused["rows"]) == ["distributed", "hysteretic", "lenient", "single", "single_probed", "single_shared",
                                     "single_shifted", "sqkf", "team", "team_counted", "team_noisy"]
    assert public["rows"] == fused["rows"]


@pytest.mark.parametrize("value", ["yes", "2", "false", ""])
def test_an_invalid_switch_is_refused_by_name(value):
    """BOXPUSH_FUSED other than 0 or 1 is refused with one line naming it; unset means 1."""
    with pytest.raises(ValueError, match=f"BOXPUSH_FUSED = {re.escape(repr(value))} is invalid"):
        chipmunk.read_switch({"BOXPUSH_FUSED": value})
    assert chipmunk.read_switch({}) is True
    assert chipmunk.read_switch({"BOXPUSH_FUSED": "0"}) is False


@pytest.mark.parametrize("switch, value", [("BOXPUSH_FUSED", "maybe"), ("BOXPUSH_RESULTS_VERSION", "3")])
def test_the_cli_refuses_an_invalid_switch_in_one_line(switch, value):
    """`boxpush train` with BOXPUSH_FUSED=maybe or BOXPUSH_RESULTS_VERSION=3 (the engine's switches) prints
    one line naming it and exits 2 (no traceback)."""
    env = dict(os.environ, **{switch: value})
    out = subprocess.run([sys.executable, "-m", "boxpush", "train", "--algo", "single", "--seeds", "0", "--rounds", "1",
                          "--out", "never-written"], env=env, capture_output=True, text=True, cwd=ROOT, timeout=HANG)
    assert out.returncode == 2
    assert f"{switch} = {value!r} is invalid" in out.stderr and "Traceback" not in out.stderr


CHECK = """
from pymunk._chipmunk_cffi import ffi, lib
from boxpush.engine import chipmunk

class Wider:  # pmFloatArray.num as an 8-byte integer
    def __getattr__(self, name):
        return getattr(ffi, name)
    def sizeof(self, t):
        return 8

try:
    chipmunk.check_layout(Wider(), lib)
except chipmunk.PymunkMismatch as e:
    print("refused:", e)
"""


def test_a_different_c_layout_is_refused_even_under_python_O():
    """check_layout is a real check, not an assert: under `python -O` a pymunk with an 8-byte count is refused."""
    out = _run(CHECK, "1", "-O")
    assert out.returncode == 0, out.stderr
    assert "refused:" in out.stdout and "pmFloatArray.num is 8 bytes" in out.stdout and "BOXPUSH_FUSED=0" in out.stdout


def test_a_missing_c_symbol_is_refused_by_name():
    """A pymunk without the batch iterators boxpush calls is refused, naming what is missing."""
    from pymunk._chipmunk_cffi import ffi

    class Lib:
        pass

    with pytest.raises(chipmunk.PymunkMismatch, match="lacks a C symbol"):
        chipmunk.check_layout(ffi, Lib())
    chipmunk.check_layout(ffi, chipmunk.lib)  # the installed pymunk passes


PRIVATE = re.compile(r"_chipmunk_cffi|\._space\b|\._shape\b|_float_arr|_int_arr|(?<![\w.])ffi\b|(?<![\w.])lib\."
                     r"|llvmlite|intrinsic|pmSpaceBody")


def test_only_the_door_touches_pymunk_internals():
    """No module but boxpush/engine/chipmunk.py names pymunk's private API, Chipmunk's C functions or llvmlite."""
    found = []
    for path in sorted((ROOT / "boxpush").rglob("*.py")):
        if path.name == "chipmunk.py":
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            if PRIVATE.search(line):
                found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not found, "\n".join(found)


def test_store_int_writes_a_c_int_at_an_address():
    """The intrinsic that sets pymunk.batch's array length writes 4 bytes, leaving the next ones alone."""
    from numba import njit

    buf = np.full(4, -1, np.int32)

    @njit
    def put(address, value):
        chipmunk.store_int(address, value)

    put(np.uint64(buf.ctypes.data + 4), 123456)
    assert buf.tolist() == [-1, 123456, -1, -1]



@pytest.mark.skipif(not chipmunk.FUSED, reason="the direct C calls are off (BOXPUSH_FUSED=0)")
def test_chipmunks_rotation_gives_the_push_forces_the_angle_gives():
    """The rotation Chipmunk holds for each box (`chipmunk.rotations`) gives the push forces, bit for bit, that the
    kernels compute from the angle read back (`kernels.push_forces`): over steps that turn the boxes and press
    them against walls and obstacles, after scenes are placed anew, and for a retired world."""
    from boxpush import Config
    from boxpush.engine import kernels
    from boxpush.engine.world import Worlds, random_map

    config = Config(n_obstacles_train=(11, 11))
    rng = np.random.default_rng(7)
    worlds = Worlds(config, 6)
    active = np.ones(6, bool)
    wrench_force, wrench_torque = worlds.fused_arrays()[0]["wrench_force"], worlds.fused_arrays()[0]["wrench_torque"]
    turned = touching = 0
    for step in range(600):
        if step % 200 == 0:
            for k in range(6):
                if not worlds.retired[k]:
                    worlds.place(k, random_map(rng, config))
        if step == 300:
            worlds.retire(2)
        arrays = worlds.fused_arrays()[0]
        if step % 50 == 0:  # a push held for 50 steps drives a box into walls and obstacles
            actions = rng.integers(0, 6, (6, config.n_robots))
        chipmunk.rotations(arrays["ptrs"], arrays["bodies"], arrays["rotation"])
        by_angle, by_rotation = (np.zeros((6, 2)), np.zeros(6)), (np.zeros((6, 2)), np.zeros(6))
        kernels.push_forces(actions, active, worlds.box_angle, wrench_force, wrench_torque, *by_angle)
        kernels.rotated_push_forces(actions, active, arrays["rotation"], wrench_force, wrench_torque, *by_rotation)
        for a, b in zip(by_angle, by_rotation):
            assert a.tobytes() == b.tobytes(), step  # the same bits, signs of zeros included
        before = worlds.box_angle.copy()
        worlds.push(actions)
        turned += int((worlds.box_angle != before).sum())
        touching += int(worlds.in_contact().sum())
    assert turned > 500 and touching > 0, (turned, touching)
