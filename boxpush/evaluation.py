"""Evaluation on a fixed map (Figs. 6-7): steps per round from given tables.

Protocol (decision, paper gap 12): every test round starts from the same given tables and
exploration state (τ, or the GLIE visit counts), so test rounds are independent samples of
how a team with those tables performs. The robots go on learning within a test round, as
the paper's robots always do (``learn=True``, the default; Fig. 5 shows untrained robots
learning while they push); ``learn=False`` freezes the tables. "Before training" is
`Tables.zeros`: zero tables and a fresh exploration state. Test round r of team k draws its
robots' random streams from ``SeedSequence([seed, id, r])``, where id (`team_stream_ids`) is
the team's training seed under results version 2 (its place k in the tables under version 1,
or when the tables do not know their seeds).

Each test round also counts the steps after which the box touches an obstacle
(``contact_steps``, `world.Worlds.in_contact`; issue 9), a measure that does not sit at a
floor when every round hits the step cap.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from .config import MAX_SEED, MAX_TEST_ROUNDS, Config, ConfigError, Map, as_int, fig6_map, is_int
from .engine import RESULTS_VERSION
from .safeio import short
from .training import Tables, make_learner, run_rounds, seed_streams

RANDOM_SCENES = "random"
"""`evaluate(tables, RANDOM_SCENES, ...)`: each test round on a random scene (`world.random_map`
with the config's obstacle counts), test round r on the same scene for every team."""


def team_stream_ids(tables: Tables, teams, version: int = RESULTS_VERSION) -> list[int]:
    """The id that keys the test streams of each of `teams` (places in `tables`): under results
    version 2 its training seed, so that a team's test rows are a function of its tables, the
    test's seed and config alone, whoever else is tested beside it or before it
    (tests/test_batch_free.py); under version 1, and for tables that do not know their seeds,
    its place in the tables (which keeps version 1's committed results)."""
    teams = [int(k) for k in teams]
    if version >= 2 and len(tables.seeds) == len(tables):
        return [int(tables.seeds[k]) for k in teams]
    return teams


class ContactCounter:
    """An `on_step` hook of `rounds.run_rounds` that counts, per world and round, the steps
    after which the box touches an obstacle."""

    def __init__(self):
        self.count: np.ndarray | None = None
        self.rounds: list[list[int]] = []

    def __call__(self, worlds, actions, steps, ended) -> None:
        if actions is None:  # before the first push
            self.count = np.zeros(worlds.n, np.int64)
            self.rounds = [[] for _ in range(worlds.n)]
            return
        worlds.count_contacts(steps, self.count)  # where steps > 0: a world at rest has steps 0
        if ended.any():
            self.rounds_ended(ended)

    def fused_counts(self) -> np.ndarray:
        """The counts a fused loop (`fused`) adds to itself every step, as `__call__` would;
        `run_rounds` then calls `rounds_ended` when rounds end."""
        return self.count

    def rounds_ended(self, ended: np.ndarray) -> None:
        """Close the counts of the worlds whose round just ended."""
        for k in np.flatnonzero(ended):
            self.rounds[k].append(int(self.count[k]))
            self.count[k] = 0

    def per_round(self, worlds: np.ndarray, rounds: np.ndarray) -> np.ndarray:
        """The counts of the given (world, round) pairs of a run's log."""
        return np.array([self.rounds[k][r] for k, r in zip(worlds, rounds)], np.int64)


def evaluate(
    tables: Tables,
    scene: Map | str | None = None,
    rounds: int = 100,
    config: Config | None = None,
    *,
    learn: bool = True,
    seed: int = 0,
    batch_size: int = 32,
    exploration: str = "train",
    on_round: Callable[[int], None] | None = None,
) -> pd.DataFrame:
    """Run `rounds` test rounds on `scene` (default: the 11-obstacle map of Fig. 6a) for each
    team in `tables`. Returns one row per round: team, seed, round, steps, success, return,
    final_distance, contact_steps (``seed`` is the training seed of the team's tables).

    ``scene="random"`` (`RANDOM_SCENES`) tests each round on a scene drawn by
    `world.random_map` with the config's `n_obstacles_train` (e.g. (11, 11)), from
    ``SeedSequence([seed, r])`` for test round r: every team meets the same scenes.

    `exploration` is the learner's test-time mode (`learners.EXPLORATION_MODES`): "train"
    (as in training), "floor" (exploration held at its training floor), "greedy" (the
    learner's own tie rule) or "greedy_random" (each robot's ties at random from its own test
    stream; with ``learn=False`` the frozen-greedy protocol of docs/decisions.md, "The second
    referee round", under which zero tables push uniformly at random).

    `on_round(n)` is called whenever n test rounds have just ended (a progress bar's hook;
    it sees len(tables) * rounds in all).
    """
    config = (config or tables.config).replace(algorithm=tables.algo, map=None)
    random_scenes = isinstance(scene, str) and scene == RANDOM_SCENES
    if isinstance(scene, str) and not random_scenes:
        raise ValueError(f"scene = {scene!r} is invalid: must be a Map, None (fig6) or {RANDOM_SCENES!r}")
    scene = scene if scene is not None else fig6_map()
    if not random_scenes:
        scene.check(config)
    if not is_int(rounds) or not 1 <= rounds <= MAX_TEST_ROUNDS:
        raise ConfigError(f"rounds = {short(rounds)} is invalid: must be an integer in [1, {MAX_TEST_ROUNDS:,}]")
    if not is_int(seed) or not 0 <= seed < MAX_SEED:
        raise ConfigError(f"seed = {short(seed)} is invalid: must be an integer in [0, 2**63)")
    rounds, seed = as_int(rounds), as_int(seed)
    jobs = [(k, r) for k in range(len(tables)) for r in range(rounds)]
    parts = []
    for start in range(0, len(jobs), batch_size):
        chunk = jobs[start : start + batch_size]
        ks = np.array([k for k, _ in chunk])
        keys = [[seed, i, r] for i, (_, r) in zip(team_stream_ids(tables, ks), chunk)]
        streams = seed_streams(keys, config)
        learner = make_learner(config, len(chunk), streams, tables, teams=ks, exploration=exploration)
        contacts = ContactCounter()
        if random_scenes:
            scene_rngs = [np.random.default_rng(np.random.SeedSequence([seed, r]).spawn(1)[0]) for _, r in chunk]
            log, _ = run_rounds(config, learner, keys, scene_rngs, 1, learn=learn, on_step=contacts,
                                on_round=on_round)
        else:
            log, _ = run_rounds(config, learner, keys, streams[0], 1, fixed_map=scene, learn=learn,
                                on_step=contacts, on_round=on_round)
        w = log.pop("world").to_numpy()
        log["contact_steps"] = contacts.per_round(w, log["round"].to_numpy())
        log.insert(0, "team", ks[w])
        log.insert(1, "seed", [tables.seeds[k] if k < len(tables.seeds) else k for k in ks[w]])
        log["round"] = [chunk[i][1] for i in w]
        parts.append(log)
    return pd.concat(parts, ignore_index=True).sort_values(["team", "round"], kind="stable").reset_index(drop=True)


def rounds_to_success(log: pd.DataFrame, window: int = 50, threshold: float = 0.5) -> pd.Series:
    """Per seed, the first training round r at which the success rate of rounds
    r - window + 1 .. r reaches `threshold`; NaN for a seed that never gets there.

    `log` is a training log (columns seed, round, success).
    """
    def first(group: pd.DataFrame) -> float:
        rate = group.sort_values("round")["success"].astype(float).rolling(window).mean().to_numpy()
        hit = np.flatnonzero(rate >= threshold)
        return float(group["round"].sort_values().to_numpy()[hit[0]]) if len(hit) else np.nan

    return log.groupby("seed", sort=False)[["round", "success"]].apply(first).rename("rounds_to_success")
