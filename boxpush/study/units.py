"""A test unit: the test rounds of one training job's tables, or of zero tables, on the maps of one
family, under one test protocol, learning on or off; with its results-cache key, the schema of
its cached log and the rounds it plays (`run_unit`).

Every test-unit study (`multiverse`, `confirmatory`, `why`, `contest`, ...) plans `TestUnit`s
beside its training jobs (`sweep.Job`) and runs them through `multiverse.run_plan`, which
re-exports every name of this module (its historical home).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
from dataclasses import dataclass

import pandas as pd

from ..config import Config, Map
from ..evaluation import evaluate
from ..io import invariants as inv
from ..io.cache import Frame, Schema, entry_key
from ..io.tablestore import tables_key
from ..training import Tables
from .maps import FAMILIES_DIR, test_maps
from .sweep import Job

__all__ = ["FROZEN_GREEDY", "PROTOCOL", "PROTOCOLS", "TEST_PROTOCOLS", "UNIT_BATCH", "UNIT_LOG", "TestUnit", "run_unit",
           "unit_maps", "unit_schema"]

PROTOCOL = 2
"""Version of what `run_unit` does with a unit; part of every test unit's cache key (2: the
log keeps the columns `run_multiverse` documents, without team and return)."""

PROTOCOLS = {"restart": "train", "floor": "floor", "greedy": "greedy"}
"""The test protocols of issue 9 -> the learners' test-time exploration modes
(`learners.EXPLORATION_MODES`). restart: explore as in training (single-agent Q's τ restarts
at τ0 each test round when `tau_reset_each_round`, as by default; Team Q: GLIE from the
saved visits); floor: τ held at τ_min (Team Q as restart: its GLIE state already carries
over); greedy: no random action (argmax, ties at random from the robot's stream for
single-agent Q; Team Q's greedy joint action)."""

FROZEN_GREEDY = "frozen-greedy"
"""The test protocol of learning switched off entirely (docs/decisions.md, "The second referee
round"): greedy actions, each robot's ties broken at random from its own test stream
(exploration "greedy_random"); its units run with frozen tables (``learn=False``)."""

TEST_PROTOCOLS = {**PROTOCOLS, FROZEN_GREEDY: "greedy_random"}
"""Every test protocol a `TestUnit` may name -> its exploration mode: `PROTOCOLS` (the
multiverse's grid, which this one does not widen) and those added after it."""


@dataclass(frozen=True)
class TestUnit:
    """Test rounds of one training job's tables (``after``) or of zero tables (``before``)
    on every chosen map of a family, under one protocol, learning on or off."""

    job: Job
    after: bool
    family: str
    protocol: str
    learn: bool
    rounds_per_map: int
    maps: tuple[int, ...] | None = None

    __test__ = False  # not a pytest class

    def test_config(self, base: Config | None = None) -> Config:
        """The config its test rounds run with: its training's."""
        return self.job.config(base)

    def key(self, base: Config | None = None) -> str:
        """Results-cache key: what the rounds depend on. Zero tables depend only on the test
        config and the seeds, so decisions that change training alone share their "before"."""
        fam = hashlib.sha256((FAMILIES_DIR / f"{self.family}.json").read_bytes()).hexdigest()
        what = {"kind": "multiverse-test", "protocol_version": PROTOCOL, "after": self.after, "family": fam,
                "learn": self.learn, "rounds_per_map": self.rounds_per_map, "maps": self.maps,
                "exploration": TEST_PROTOCOLS[self.protocol],
                "seeds": list(self.job.seeds)}
        if self.after:
            what["tables"] = tables_key(self.job, base)
        return entry_key(what, self.test_config(base).to_dict())


UNIT_BATCH = 128
"""Test rounds per batch of worlds in a unit (all of a map's rounds at paper scale but fig6's):
~1.3-1.8x the world-steps/s of evaluate's default 32 here; at most 128 copies of a team's
tables (1.8 GB for Team Q). Short rounds agree across batch sizes (tests/test_evaluation.py),
but not every 5,000-step round to the last bit: a world's physics depends in its last bits
on its offset in the shared Space. The empty-cache `make reproduce` of 2026-12-16 found 36
baseline units cached at batch 32 (before this constant): recomputed at 128, 12 of their
41,800 rounds changed success and 24 their steps; the cache now holds the batch-128 rows.
The cache key does not record the batch, so changing it calls for a results version."""


def unit_maps(unit: TestUnit) -> list[tuple[int, Map]]:
    """(map index, scene) of each test map a unit plays: its family's maps, all or those it names."""
    maps = test_maps()[unit.family]
    idx = range(len(maps)) if unit.maps is None else unit.maps
    return [(i, maps[i]) for i in idx]


UNIT_LOG = {"map": "int64", "seed": "int64", "round": "int64", "steps": "int64", "success": "bool",
            "final_distance": "float64", "contact_steps": "int64", "start_distance": "float64"}
"""The columns of a test unit's log (`run_unit`) and their dtypes."""


@functools.cache
def _start_distances(family: str) -> dict[int, float]:
    """Map index -> the distance from box to goal at its start, for each map of `family`."""
    return {i: math.dist(scene.box_xy, scene.goal_xy) for i, scene in enumerate(test_maps()[family])}


def unit_schema(unit: TestUnit, base: Config | None = None) -> Schema:
    """What a test unit's cache entry holds: one row per seed, map and round (`run_unit`):
    the seeds its key names, the maps of its family it plays (each with its start distance),
    rounds 0 to rounds_per_map - 1, each round's values as its config makes them."""
    config = unit.test_config(base)
    starts = _start_distances(unit.family)
    maps = range(len(starts)) if unit.maps is None else unit.maps
    keys = ("seed", "map", "round")
    checks = [inv.key_seeds(unit.job.seeds),
              inv.among("map", maps, f"the maps of family {unit.family!r} it plays"),
              inv.in_range("round", 0, unit.rounds_per_map - 1), inv.once(keys),
              inv.looked_up("start_distance", "map", starts, "that of its map"),
              *inv.round_checks(config.max_steps, config.goal_tolerance, UNIT_LOG)]
    return {"test": Frame(UNIT_LOG, len(unit.job.seeds) * len(maps) * unit.rounds_per_map, inv.keyed(keys, checks))}


def run_unit(unit: TestUnit, tables: Tables, base: Config | None = None) -> pd.DataFrame:
    """The test rounds of one unit: one row per (seed, map, round), played under its test config
    (`TestUnit.test_config`: the training's, unless a unit of another kind says otherwise)."""
    config = unit.test_config(base)
    if not unit.after:
        tables = dataclasses.replace(Tables.zeros(unit.job.algo, config, len(unit.job.seeds)), seeds=unit.job.seeds)
    parts = []
    for i, scene in unit_maps(unit):
        ev = evaluate(tables, scene, unit.rounds_per_map, config, learn=unit.learn,
                      exploration=TEST_PROTOCOLS[unit.protocol], batch_size=UNIT_BATCH)
        ev = ev.drop(columns=["team", "return"])  # the seed names the team; no verdict reads the return
        ev.insert(0, "map", i)
        ev["start_distance"] = math.dist(scene.box_xy, scene.goal_xy)
        parts.append(ev)
    return pd.concat(parts, ignore_index=True)
