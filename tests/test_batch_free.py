"""A seed's results are a function of its seed and its config alone (results version 2).

Each registered learner trains seed 2 alone, first and last in a batch of three, and beside
63 other seeds; its training log rows and tables must be the same bytes every time. Its test
rows (`evaluate`, learning on, on random 11-obstacle scenes) must also be the same whether
its team is tested alone, one world a batch, first or last among other teams, or beside 63
other teams (its training seed keys its test streams). Rounds run long enough
(up to 300 steps on scenes of up to 11 obstacles) to reach contacts with walls and obstacles,
where the order of contacts in a shared Space decided the last bits (docs/decisions.md,
"Engine"). The runs are made in a child process, since the results version is read once
at import (``BOXPUSH_RESULTS_VERSION``).
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from boxpush.engine import version

ROOT = Path(__file__).resolve().parents[1]
HANG = 3600  # a hang guard, not a time limit

RUN = """
import hashlib, json, sys
import numpy as np
import boxpush
from boxpush import Config, evaluate, train
from boxpush.engine import RESULTS_VERSION

TARGET = 2
BATCHES = {"alone": [2], "first": [2, 0, 1], "last": [0, 1, 2], "among 64": list(range(64))}
config = Config(max_steps=300, sync_rounds=2)
test_config = config.replace(n_obstacles_train=(11, 11))
out = {"version": RESULTS_VERSION, "learners": {}}
for algo in sys.argv[1:] or boxpush.learner_names():
    runs, tables = {}, {}
    for case, seeds in BATCHES.items():
        res = train(algo, seeds, rounds=3, config=config)
        mine = res.log[res.log.seed == TARGET].reset_index(drop=True)
        h = hashlib.sha256(mine.to_csv(index=False).encode())
        one = res.tables.select(seeds.index(TARGET))
        for name in sorted(one.arrays):
            h.update(name.encode() + np.ascontiguousarray(one.arrays[name]).tobytes())
        runs[case] = h.hexdigest()
        tables[case] = res.tables
        steps = [int(s) for s in mine.steps]
    # under version 2 a team's test streams are keyed by its training seed, so seed 2 may sit
    # anywhere in the tables (under version 1 by its place: 0 alone and first, 2 last and among 64)
    every = tables["among 64"]
    tests = {}
    for case, teams, batch_size in (("alone", [TARGET], 1), ("first", [TARGET, 5, 9], 32),
                                    ("last, one world a batch", [0, 1, TARGET], 1), ("last", [0, 1, TARGET], 32),
                                    ("among 64", list(range(64)), 32)):
        ev = evaluate(every.pick(teams), "random", 4, test_config, batch_size=batch_size)
        mine = ev[ev.seed == TARGET].drop(columns="team").reset_index(drop=True)
        contacts = int(ev.contact_steps.sum())  # last: those of the 128 worlds beside seed 2's
        tests[case] = mine.to_csv(index=False)
    out["learners"][algo] = {"train": runs, "test": tests, "steps": steps, "contacts": contacts}
print(json.dumps(out))
"""


def _runs(version: str, *algos: str) -> dict:
    env = dict(os.environ, BOXPUSH_RESULTS_VERSION=version)
    out = subprocess.run([sys.executable, "-c", RUN, *algos], env=env, capture_output=True, text=True, cwd=ROOT,
                         timeout=HANG)
    assert out.returncode == 0, out.stderr
    found = json.loads(out.stdout.strip().splitlines()[-1])
    assert found["version"] == int(version)
    return found["learners"]


PUSH_APART = {"single_shifted"}
"""Learners whose robots push apart by design where their rows are equal (the correlated-noise
control, robot i drawing from (u + i/n) mod 1), so in three rounds their box meets nothing
(0 contact steps in 64 x 4 test rounds); they run single-agent Q's physics and loop, whose
rounds reach contacts here."""


@pytest.mark.slow
def test_a_seed_trains_and_tests_the_same_in_any_batch():
    """Under results version 2, every registered learner's seed 2 has the same training log rows,
    tables and test rows alone, first or last in a batch, and beside 63 other seeds."""
    learners = _runs("2")
    assert len(learners) >= 10
    own = sum(int(row.split(",")[-1]) for got in learners.values() for row in got["test"]["alone"].splitlines()[1:])
    assert own > 0  # seed 2's own test rounds met obstacles
    for algo, got in learners.items():
        assert len(set(got["train"].values())) == 1, f"{algo}: training depends on the batch: {got['train']}"
        test = got["test"]
        assert len(set(test.values())) == 1, f"{algo}: test rows depend on the teams beside them: {sorted(test)}"
        assert len(test["alone"].splitlines()) == 5  # a header and seed 2's four rounds
        assert max(got["steps"]) >= 200, f"{algo}: no long round"
        assert got["contacts"] > 0 or algo in PUSH_APART, f"{algo}: no round reached contacts"
    assert "single" in learners and learners["single"]["contacts"] > 0


@pytest.mark.slow
@pytest.mark.digest
def test_under_version_1_a_seed_depends_on_its_batch():
    """Under results version 1 (all worlds in one Space, 2,048 apart), single-agent Q's seed 2 trains
    differently last in a batch than alone, and tests differently beside other worlds: why version 2 exists."""
    got = _runs("1", "single")["single"]
    assert got["train"]["alone"] == got["train"]["first"] != got["train"]["last"]
    assert got["test"]["last, one world a batch"] != got["test"]["last"]
    assert got["test"]["alone"] != got["test"]["last, one world a batch"]  # keyed by place, not by seed


@pytest.mark.parametrize("value", ["3", "0", "two", ""])
def test_an_invalid_results_version_is_refused_by_name(value):
    """BOXPUSH_RESULTS_VERSION other than 1 or 2 is refused with one line naming it; unset means 2."""
    with pytest.raises(ValueError, match=f"BOXPUSH_RESULTS_VERSION = {re.escape(repr(value))} is invalid"):
        version.read_version({"BOXPUSH_RESULTS_VERSION": value})
    assert version.read_version({}) == 2 and version.read_version({"BOXPUSH_RESULTS_VERSION": " 1 "}) == 1


FINGERPRINT = """
from boxpush.io import cache
print(cache.RESULTS_VERSION, cache.results_fingerprint("single"), cache.results_fingerprint())
"""


def test_the_results_version_keys_the_cache():
    """The cache's RESULTS_VERSION follows the engine's: unset and 2 give version 2's keys, 1 gives others."""
    got = {}
    for value in (None, "1", "2"):
        env = {k: v for k, v in os.environ.items() if k != "BOXPUSH_RESULTS_VERSION"}
        if value is not None:
            env["BOXPUSH_RESULTS_VERSION"] = value
        out = subprocess.run([sys.executable, "-c", FINGERPRINT], env=env, capture_output=True, text=True, cwd=ROOT,
                             timeout=HANG)
        assert out.returncode == 0, out.stderr
        got[value] = out.stdout.split()
    assert got[None] == got["2"] and got[None][0] == "2"
    assert got["1"][0] == "1" and not set(got["2"][1:]) & set(got["1"][1:])
