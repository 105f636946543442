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

Size (~480 lines): `Tables`, `Trainer` and `run_rounds` are the training loop's state, its
stop-and-resume and its rounds; each needs the others' internals (and tests and benchmarks
patch `fused_loop` and `checked_actions` here), so they stay together.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .config import INT_RANGES, Config, ConfigError, Map, check_seeds, is_int
from .engine import chipmunk, kernels
from .engine.dynamic import Turnover, turnover_stream
from .engine.fused import FusedLoop
from .engine.step import observe, step
from .engine.world import Worlds, random_map
from .learners import RobotStreams, TabularLearner, checked_actions
from .learners.registry import get_learner, is_learner, learner_names, learner_params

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


def run_rounds(
    config: Config,
    learner,
    keys: Sequence,
    scene_rngs: list[np.random.Generator],
    rounds: int,
    *,
    fixed_map: Map | None = None,
    learn: bool = True,
    trace_state: int | None = None,
    on_round: Callable[[int], None] | None = None,
    on_step: Callable | None = None,
    first_round: int = 0,
    frame: bool = True,
    worlds: Worlds | None = None,
) -> tuple[pd.DataFrame | dict[str, np.ndarray], pd.DataFrame | None]:
    """Run `rounds` rounds in each of the learner's worlds; the engine of train, evaluate and
    the renderer.

    Worlds run in lock-step; a world whose round ends starts its next one at once, and a
    world that has done all its rounds rests until the others finish. Returns the per-round
    log (world, round, steps, success, return, final_distance; with ``frame=False`` those
    columns as numpy arrays, what a `Trainer` keeps) and, if `trace_state` is given, the
    per-step trace. `on_step(worlds, actions, steps, ended)` is called before the first push
    (actions None) and after every push, before ended rounds restart (the renderer draws its
    frames there).

    In the dynamic world (`Config.obstacle_turnover` > 0, `engine.dynamic`) obstacles turn
    over after every push, each world's round from child ``first_round`` + its round of its
    scene stream (`dynamic.turnover_stream`; a `Trainer` chunk passes the rounds done before
    it); the fused loop (`fused_loop`) then replaces an obstacle as the step-by-step loop does.

    `worlds`, when given, are the Worlds to run in, new or just reset (`worlds_for`): a
    `Trainer` keeps its own from chunk to chunk.
    """
    n_worlds = len(keys)
    scene_for = (lambda k: fixed_map) if fixed_map is not None else (lambda k: random_map(scene_rngs[k], config))
    worlds = worlds_for(config, n_worlds, fixed_map) if worlds is None else worlds
    max_obs = worlds.max_obstacles
    turnover = Turnover(config, n_worlds, max_obs) if config.obstacle_turnover > 0 else None

    def place(k: int, round_index: int) -> None:
        worlds.place(k, scene_for(k))
        if turnover is not None:
            turnover.start_round(worlds, k, turnover_stream(scene_rngs[k], first_round + round_index))

    for k in range(n_worlds):
        place(k, 0)
    learner.new_round(np.ones(n_worlds, bool))
    done_rounds = np.zeros(n_worlds, np.int64)
    steps = np.zeros(n_worlds, np.int64)
    ret = np.zeros(n_worlds)
    active = np.ones(n_worlds, bool)
    ended = np.zeros(n_worlds, bool)
    # every world runs exactly `rounds` rounds: round r of world k is row k·rounds + r, so the
    # log is filled in place, already in (world, round) order (a DataFrame of tuples, sorted,
    # cost ~0.9 ms a chunk: at batch 1 and one round a chunk, a quarter of the round)
    log = empty_log(n_worlds, rounds)
    trace_rows: list[dict] = []
    n_active = n_worlds
    if on_step is not None:
        on_step(worlds, None, steps, ended)
    loop = fused_loop(learner, worlds, learn, steps, ret, ended, trace_state, on_step, turnover)
    # what the robots see first: state codes (Figs. 2-3, eq. 1) and the obstacle geometry ψ needs
    if loop is not None:
        loop.observe()
    else:
        seen = observe(worlds)
    while n_active:
        if loop is not None:  # many pushes in one compiled call, up to the next round's end
            n_ended = loop.advance(active)
            goal, dist2 = loop.goal, loop.distance2
        else:
            s = seen.state
            a = checked_actions(learner, learner.act(s, active), n_worlds, config.n_robots)
            out = step(worlds, a, active, seen, config, turnover)
            r, goal, s2, dist2 = out.reward, out.goal, out.next.state, out.next.distance
            if learn:
                learner.update(s, a, r, s2, goal, active)
            n_ended = kernels.tally(active, goal, r, steps, ret, config.max_steps, ended)
            if trace_state is not None:
                qs = learner.q_of_state(trace_state)
                for k in np.flatnonzero(active):
                    trace_rows.append({"world": int(k), "round": int(done_rounds[k]), "step": int(steps[k]),
                                       "x": worlds.box_xy[k, 0], "y": worlds.box_xy[k, 1],
                                       "angle": worlds.box_angle[k], "reward": r[k], "state": int(s[k]),
                                       "q": qs[k].copy()})
            seen = out.next
            if on_step is not None:
                on_step(worlds, a, steps, ended)
        if n_ended:
            if loop is not None and on_step is not None:
                on_step.rounds_ended(ended)
            ks = np.flatnonzero(ended)
            rows = ks * rounds + done_rounds[ks]
            log["steps"][rows], log["success"][rows] = steps[ks], goal[ks]
            log["return"][rows], log["final_distance"][rows] = ret[ks], dist2[ks]
            done_rounds[ks] += 1
            steps[ks] = 0
            ret[ks] = 0.0
            for k in ks:  # in world order: in one Space (version 1) the order of placing counts
                if done_rounds[k] < rounds:
                    place(k, int(done_rounds[k]))
                else:
                    active[k] = False
                    n_active -= 1
                    worlds.retire(k)  # it rests until the others finish: out of the physics
            learner.new_round(ended & active)
            if loop is not None:
                loop.observe()
            else:
                seen = observe(worlds)  # worlds that did not restart observe what they did
            if on_round is not None:
                on_round(n_ended)
    trace = pd.DataFrame(trace_rows) if trace_state is not None else None
    return (pd.DataFrame(log) if frame else log), trace


def worlds_for(config: Config, n_worlds: int, fixed_map: Map | None, reuse: Worlds | None = None) -> Worlds:
    """Worlds for `run_rounds`: with as many obstacle slots as `fixed_map` has obstacles (else
    the most a training scene has); `reuse` reset (`Worlds.reset`, the same to the bit as new
    ones, at half the cost) when it has that shape, else new ones."""
    max_obs = len(fixed_map.obstacles) if fixed_map is not None else config.n_obstacles_train[1]
    if reuse is not None and reuse.config is config and (reuse.n, reuse.max_obstacles) == (n_worlds, max_obs):
        reuse.reset()
        return reuse
    return Worlds(config, n_worlds, max_obstacles=max_obs)


def empty_log(n_worlds: int, rounds: int) -> dict[str, np.ndarray]:
    """The log of `rounds` rounds in each of n_worlds worlds as numpy columns (`run_rounds`'
    columns), round r of world k in row k·rounds + r: world and round filled in, the outcomes
    zero until the rounds end."""
    n = n_worlds * rounds
    return {"world": np.repeat(np.arange(n_worlds), rounds), "round": np.tile(np.arange(rounds), n_worlds),
            "steps": np.zeros(n, np.int64), "success": np.zeros(n, bool), "return": np.zeros(n),
            "final_distance": np.zeros(n)}


def fused_loop(learner, worlds, learn, steps, ret, ended, trace_state, on_step,
               turnover: Turnover | None = None) -> FusedLoop | None:
    """The fused loop (`fused`) when it computes what the step-by-step one would: the learner
    has a fused form, no trace is asked for, and the only per-step hook is a contact
    counter that the fused loop can keep (``fused_counts``); never with ``BOXPUSH_FUSED=0``
    (`chipmunk.FUSED`: pymunk's public API only). In the dynamic world it gets the run's
    `turnover`. `run_rounds` asks it once per run; it is public so that tests can check which
    runs go fused and benchmarks can switch it off."""
    form = getattr(learner, "fused_step", None) if chipmunk.FUSED else None
    form = form() if form is not None else None
    if form is None or trace_state is not None:
        return None
    contacts = None
    if on_step is not None:
        if not hasattr(on_step, "fused_counts"):
            return None
        contacts = on_step.fused_counts()
    kernels_, arrays = form
    if not all(_own_loop(getattr(kernels_, part, None)) for part in ("act", "learn")):
        return None
    return FusedLoop(worlds, learner, kernels_, arrays, learn=learn, steps=steps, ret=ret, ended=ended,
                     contacts=contacts, check=lambda a: checked_actions(learner, a, worlds.n, worlds.config.n_robots),
                     turnover=turnover)


def _own_loop(kernel) -> bool:
    """Whether a fused kernel is one of the package's own (`learners`): only those are run, since
    the actions a compiled kernel computes reach the kernels unchecked (`checked_actions`); a
    user learner's fused form gives way to the step-by-step loop, which computes the same."""
    module = getattr(getattr(kernel, "py_func", kernel), "__module__", None) or ""
    return module.startswith(__name__.rsplit(".", 1)[0] + ".learners.")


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
