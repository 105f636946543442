"""Training (Sec. V): rounds of box-pushing over many independent worlds at once.

A round ends when the box centre comes within `goal_tolerance` of the goal (a termination)
or after `max_steps` steps (a truncation). Before each training round the box, the
obstacles and the goal are drawn anew (`world.random_map`); the robots' tables carry over.

`train(algo, seeds, rounds)` runs one world per seed, all in one batch. Each seed owns its
random streams: ``SeedSequence(seed)`` spawns one stream for its scenes and one for each
robot. Those draws do not depend on the batch. The physics does, in its last bits: worlds
share one pymunk Space at different offsets, so floating-point rounding differs with a
world's place in the batch, and a trajectory that grazes an obstacle can then diverge. So:
the same call (same seeds in the same order, same config) is bit-identical; a seed run in
another batch follows the same scenes and random draws but need not give bit-identical
tables. `run_seeds_separately=True` runs each seed as a batch of one, which makes every
seed's result independent of the others at the cost of speed.

The rounds themselves are `rounds.run_rounds`' (with `worlds_for`, `empty_log` and
`fused_loop`, re-exported here, where the package's callers import them from; a test that
switches the fused loop off patches `rounds.fused_loop`). Here: a run's state (`Tables`, the
streams and learner it starts from), its stop-and-resume (`Trainer`, one `run_rounds` a chunk
in the Worlds it keeps) and the merge of separately trained seeds.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .config import INT_RANGES, Config, ConfigError, check_seeds, is_int
from .engine.world import Worlds
from .learners import RobotStreams, TabularLearner
from .learners.registry import get_learner, is_learner, learner_names, learner_params
from .rounds import empty_log as empty_log  # re-exported: the package's callers import them from here
from .rounds import fused_loop as fused_loop
from .rounds import run_rounds as run_rounds
from .rounds import worlds_for as worlds_for

LOG_COLUMNS = ("seed", "round", "steps", "success", "return", "final_distance")
"""A training log's columns: one row per round, by seed (in the order given) and round."""


@dataclass
class Tables:
    """Learned tables of K independent teams, with the exploration state that goes with them.

    `arrays` holds the learner's named arrays (`Learner.array_specs`), each with the team axis
    K first: for "single" q (K, n, 8192, 6) and tau (K,); for "team" q (K, copies, 8192, 6^n)
    and visits (K, 8192). ``tables.q``, ``tables.tau``... read them by name.
    """

    algo: str
    arrays: dict[str, np.ndarray]
    config: Config
    seeds: tuple[int, ...] = ()

    def __getattr__(self, name: str):
        arrays = self.__dict__.get("arrays")
        if arrays is not None and name in arrays:
            return arrays[name]
        raise AttributeError(f"Tables of {self.__dict__.get('algo')!r} have no array {name!r}")

    @property
    def share_tables(self) -> bool:
        """Whether one table copy serves all robots of a team (what the arrays were made with)."""
        specs = get_learner(self.algo).array_specs(self.config, len(self), share_tables=True)
        return all(self.arrays[k].shape == shape for k, (shape, _) in specs.items() if k in self.arrays)

    def __len__(self) -> int:
        """Number of teams K."""
        return len(self.arrays["q"])

    @classmethod
    def zeros(cls, algo: str, config: Config | None = None, k: int = 1) -> Tables:
        """Untrained robots: zero tables and a fresh exploration state ("before training")."""
        config = _config(algo, config)
        learner = make_learner(config, k, seed_streams([0] * k, config))
        return cls.from_learner(learner, config, tuple(range(k)))

    @classmethod
    def from_learner(cls, learner, config: Config, seeds, *, handover: bool = False) -> Tables:
        """The learner's tables: a copy (`Learner.export`), or with `handover` a tabular
        learner's own arrays (no copy; for a learner that is not used again: copying 64 Team Q
        tables, 906 MB mostly never touched, cost more than a short run's training)."""
        arrays = learner.arrays if handover and isinstance(getattr(learner, "arrays", None), dict) else None
        return cls(learner.algorithm, dict(arrays) if arrays is not None else learner.export(), config,
                   tuple(seeds))

    def pick(self, teams) -> Tables:
        """The tables of the given teams (an index array), in that order; seeds follow when known."""
        teams = np.asarray(teams, dtype=np.int64)
        seeds = tuple(self.seeds[k] for k in teams) if len(self.seeds) == len(self) else ()
        return dataclasses.replace(self, arrays={n: a[teams] for n, a in self.arrays.items()}, seeds=seeds)

    def select(self, k: int) -> Tables:
        """The tables of team k alone."""
        return self.pick([k])


@dataclass
class TrainResult:
    """What `train` returns: `.tables` (one team per seed), `.log` (one row per round) and,
    when asked for, `.trace` (one row per step and world)."""

    tables: Tables
    log: pd.DataFrame
    trace: pd.DataFrame | None = None


def _config(algo: str, config: Config | None) -> Config:
    if not is_learner(algo):
        raise ConfigError(f"algo = {algo!r} is invalid: must be one of {learner_names()}")
    return (config or Config()).replace(algorithm=algo)


def stream_count(config: Config) -> int:
    """Random streams per world the learner reads: one per robot plus its `extra_streams`."""
    return config.n_robots + get_learner(config.algorithm).extra_streams(config)


def seed_streams(keys: Sequence, config: Config) -> tuple[list[np.random.Generator], RobotStreams]:
    """Per world: a scene generator and one generator per robot (then any extra stream of the
    learner, e.g. a team stream), all spawned from its key. Spawning more children leaves the
    first ones unchanged, so an extra stream changes no robot's draws."""
    scene, robots = [], []
    for key in keys:
        children = np.random.SeedSequence(key).spawn(1 + stream_count(config))
        scene.append(np.random.default_rng(children[0]))
        robots.append([np.random.default_rng(c) for c in children[1:]])
    return scene, RobotStreams(robots)


def make_learner(config: Config, n_worlds: int, streams, tables: Tables | None = None, *,
                 teams: np.ndarray | None = None, **kw):
    """A learner of `config.algorithm` for n_worlds, optionally starting from `tables` (whose
    table layout, shared or per robot, it keeps): world b from team ``teams[b]`` of them when
    `teams` is given, else from team b; `kw` go to the learner (e.g. exploration).

    With `teams`, a `TabularLearner` maps its worlds' tables from `tables` copy-on-write
    (`TabularLearner` ``teams=``, `engine.memory.cow_take`): 50 test worlds of Team Q
    copied 675 MB per map, twice before (index, then the learner's own copy)."""
    cls = get_learner(config.algorithm)
    if not issubclass(cls, TabularLearner):
        learner_params(cls, config)  # what a TabularLearner checks when made: its parameters, no other's
    rs = streams[1]
    if tables is None:
        return cls(config, n_worlds, rs, **kw)
    if tables.algo != config.algorithm:
        raise ConfigError(f"tables are for {tables.algo!r}, config asks for {config.algorithm!r}")
    kw.setdefault("share_tables", tables.share_tables)
    if teams is None:
        return cls(config, n_worlds, rs, tables.arrays, **kw)
    if issubclass(cls, TabularLearner):
        return cls(config, n_worlds, rs, tables.arrays, teams=teams, **kw)
    return cls(config, n_worlds, rs, {n: a[teams] for n, a in tables.arrays.items()}, **kw)


class Trainer:
    """A training run that can stop and go on: one team per seed, trained in chunks.

    Every `Config.sync_rounds` rounds the worlds wait for each other and the pymunk Space is
    built anew (or reset to what a new one would be: `Worlds.reset`), so a run is a sequence
    of chunks whose boundaries are the same whether or not it was stopped there. Between
    chunks the whole state of the run is `state()`: the tables, the exploration state, every
    generator's state, and the log so far.
    """

    def __init__(self, algo: str, seeds: Sequence[int], rounds: int | None = None,
                 config: Config | None = None, *, share_tables: bool = True):
        self.config = config = _config(algo, config)
        self.seeds = check_seeds(seeds)
        rounds = config.rounds if rounds is None else rounds
        top = INT_RANGES["rounds"]
        if not is_int(rounds) or not 1 <= rounds <= top:
            raise ConfigError(f"rounds = {rounds!r} is invalid: must be an integer in [1, {top:,}]")
        # one source of truth: the config the tables, run files and cache keys record says
        # how many rounds were asked for
        self.config = config = config.replace(rounds=rounds)
        self.rounds = config.rounds
        self.share_tables = share_tables
        self.scene_rngs, self.streams = seed_streams(self.seeds, config)
        self.learner = make_learner(config, len(self.seeds), (self.scene_rngs, self.streams),
                                    share_tables=share_tables)
        self.rounds_done = 0
        self.chunk_logs: list[dict[str, np.ndarray]] = []
        """Each chunk's log as numpy columns (`LOG_COLUMNS`), what `log` joins: a DataFrame a
        chunk cost more than the rest of a one-round chunk's bookkeeping."""
        self._seed_of = np.asarray(self.seeds)
        self.worlds: Worlds | None = None
        """The Worlds its chunks run in: built for the first, reset for each next one (`worlds_for`)."""
        self._traces: list[pd.DataFrame] = []

    @property
    def finished(self) -> bool:
        return self.rounds_done >= self.rounds

    def run_chunk(self, *, trace_state: int | None = None, on_round=None) -> None:
        """Train the next `sync_rounds` rounds (fewer at the end) in every world."""
        n = min(self.config.sync_rounds, self.rounds - self.rounds_done)
        self.streams.restart_block()
        self.worlds = worlds_for(self.config, len(self.seeds), self.config.map, self.worlds)
        log, trace = run_rounds(self.config, self.learner, self.seeds, self.scene_rngs, n,
                                fixed_map=self.config.map, trace_state=trace_state, on_round=on_round,
                                first_round=self.rounds_done, frame=False, worlds=self.worlds)
        log = {"seed": self._seed_of[log.pop("world")], **log}
        log["round"] += self.rounds_done
        self.chunk_logs.append(log)
        if trace is not None:
            trace.insert(0, "seed", self._seed_of[trace.pop("world").to_numpy()])
            trace["round"] += self.rounds_done
            self._traces.append(trace)
        self.rounds_done += n

    def run(self, *, trace_state: int | None = None, on_round=None, on_chunk=None,
            handover: bool = False) -> TrainResult:
        """Train to the end; `on_chunk(trainer)` is called after every chunk (checkpoints).
        With `handover` the result holds the learner's own arrays (`result`)."""
        while not self.finished:
            self.run_chunk(trace_state=trace_state, on_round=on_round)
            if on_chunk is not None:
                on_chunk(self)
        return self.result(handover=handover)

    @property
    def log(self) -> pd.DataFrame:
        """One row per finished round, ordered by seed (in the order given) and round."""
        if not self.chunk_logs:
            return pd.DataFrame({c: [] for c in LOG_COLUMNS})
        log = {c: np.concatenate([chunk[c] for chunk in self.chunk_logs]) for c in LOG_COLUMNS}
        order = {s: i for i, s in enumerate(self.seeds)}  # a seed given twice sorts as its last place
        seeds, at = np.unique(log["seed"], return_inverse=True)
        rank = np.array([order.get(s, len(order)) for s in seeds.tolist()])[at]
        rows = np.lexsort((log["round"], rank))  # stable, as a stable sort by seed's place, then round
        return pd.DataFrame({c: a[rows] for c, a in log.items()})

    def result(self, *, handover: bool = False) -> TrainResult:
        """The tables, log and trace so far; with `handover` the tables are the learner's own
        arrays, not a copy: the trainer must not train again (`train` hands over at its end)."""
        trace = pd.concat(self._traces, ignore_index=True) if self._traces else None
        tables = Tables.from_learner(self.learner, self.config, self.seeds, handover=handover)
        return TrainResult(tables, self.log, trace)

    def state(self) -> dict:
        """Everything needed to go on: arrays and JSON-ready data (no pickle)."""
        return {
            "rounds_done": self.rounds_done,
            "learner": self.learner.export(),
            "scene_rngs": [g.bit_generator.state for g in self.scene_rngs],
            "robot_rngs": [[g.bit_generator.state for g in gens] for gens in self.streams.generators],
            "log": self.log,
        }

    def restore(self, state: dict) -> None:
        """Go on from a `state()` taken after a chunk of a run with the same arguments."""
        self.rounds_done = int(state["rounds_done"])
        self.learner.restore(state["learner"])
        for g, st in zip(self.scene_rngs, state["scene_rngs"]):
            g.bit_generator.state = st
        for gens, sts in zip(self.streams.generators, state["robot_rngs"]):
            for g, st in zip(gens, sts):
                g.bit_generator.state = st
        log = state["log"]
        self.chunk_logs = [{c: log[c].to_numpy() for c in LOG_COLUMNS}] if len(log) else []
        self._traces = []


def train(
    algo: str,
    seeds: Sequence[int],
    rounds: int | None = None,
    config: Config | None = None,
    *,
    trace_state: int | None = None,
    share_tables: bool = True,
    run_seeds_separately: bool = False,
    on_round: Callable[[int], None] | None = None,
) -> TrainResult:
    """Train one team per seed for `rounds` rounds (default `config.rounds`, the paper's 10,000).

    Returns a `TrainResult`: ``.tables`` (a `Tables`, one team per seed), ``.log`` with
    columns seed, round, steps, success, return, final_distance, and, with `trace_state`
    (e.g. 5 for Fig. 5), ``.trace`` with per-step box pose, reward and the Q values of
    that state. Scenes are random each round unless `config.map` fixes one.
    """
    if run_seeds_separately and len(seeds) > 1:
        parts = [train(algo, [s], rounds, config, trace_state=trace_state, share_tables=share_tables,
                       on_round=on_round) for s in seeds]
        return merge_trainings(parts)
    trainer = Trainer(algo, seeds, rounds, config, share_tables=share_tables)
    return trainer.run(trace_state=trace_state, on_round=on_round, handover=True)  # the trainer goes


def merge_tables(parts: Sequence[Tables]) -> Tables:
    """The teams of every part side by side, in the parts' order, with their seeds (the parts
    are of one learner and config)."""
    t0 = parts[0]
    if any(p.algo != t0.algo or p.config != t0.config or set(p.arrays) != set(t0.arrays) for p in parts):
        raise ValueError("tables of different learners, configs or arrays cannot be merged")
    arrays = {n: np.concatenate([p.arrays[n] for p in parts]) for n in t0.arrays}
    return dataclasses.replace(t0, arrays=arrays, seeds=tuple(s for p in parts for s in p.seeds))


def merge_trainings(parts: list[TrainResult]) -> TrainResult:
    """One training of all the parts' seeds, in the parts' order: their tables' teams side by
    side, their logs (and traces) one after the other, as `train` orders a batch's (by seed
    in the order given, then round). Under results version 2, where a seed's result is
    a function of its seed and config alone, merging ``train(algo, [s])`` for each s of seeds
    gives exactly ``train(algo, seeds)`` (tests/study/test_sweep.py)."""
    tables = merge_tables([p.tables for p in parts])
    log = pd.concat([p.log for p in parts], ignore_index=True)
    trace = None if parts[0].trace is None else pd.concat([p.trace for p in parts], ignore_index=True)
    return TrainResult(tables, log, trace)
