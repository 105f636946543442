"""The companion's rebuild on more workers, predicted (docs/speed.md, "Scale-out").

`python -m boxpush.study.companion` with an empty results cache runs its experiments phase
after phase (`companion.run_all`), and each phase hands its pieces to the workers by its own
rule: the sweeps longest first (`sweep.run_sweep`), every `multiverse.run_plan` study in plan
order, a free worker taking the first piece that can run (a training, or a test unit whose
tables exist), and Lenient Q's diagnosis in the calling process. A phase ends when its last
piece does, so each phase has a tail in which workers idle, and more workers shorten a
rebuild less than they multiply its cores.

`rebuild_phases` lists every piece of a rebuild from an empty cache and table store, in
each phase's order, with its cost in seconds of one core: `schedule.world_step_seconds` of
the world-steps the piece runs, counted from the committed results where they hold the
piece's rounds (its test log, or its training log), else the cost model's step fractions
(`schedule.TRAIN_STEP_FRACTION`, `schedule.TEST_STEP_FRACTION`). `simulate` replays a
phase's rule on W workers; `predict` sums the phases' wall times. Nothing here computes a
result; only a forecast depends on it.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from dataclasses import dataclass, field

import pandas as pd

from ..config import Config
from ..io.cache import ResultCache, default_cache, entry_key
from ..io.tablestore import tables_key
from . import schedule
from .maps import test_maps
from .multiverse import UNIT_BATCH, TestUnit, unit_schema
from .sweep import Job, job_schema, train_key, train_schema


@dataclass
class Phase:
    """One phase of a rebuild: its pieces in the order its rule sees them, each one's cost
    (seconds of one core), what each waits for (a training piece's index, or None), and the
    rule: "longest first", "plan order" or "in process" (one piece at a time)."""

    name: str
    rule: str
    costs: list[float] = field(default_factory=list)
    needs: list[int | tuple[int, ...] | None] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)
    by_seed: list[list[float] | None] = field(default_factory=list)
    """Per piece: the costs of its pieces of one seed each where it is a training that splits
    by seed (`sweep.split_job`), else None."""

    def add(self, label: str, cost: float, needs: int | tuple[int, ...] | None = None,
            by_seed: Sequence[float] | None = None) -> int:
        self.labels.append(label)
        self.costs.append(float(cost))
        self.needs.append(needs)
        self.by_seed.append(None if by_seed is None else [float(c) for c in by_seed])
        return len(self.costs) - 1

    def seed_costs(self) -> list[list[float] | None]:
        """`by_seed` for every piece (None where a phase made whole gave none)."""
        return self.by_seed + [None] * (len(self.costs) - len(self.by_seed))

    @property
    def trainings(self) -> int:
        """How many of its pieces are trainings that split by seed."""
        return sum(b is not None for b in self.by_seed)

    def split(self) -> Phase:
        """The phase with every training that splits as one piece per seed, in its place; a
        piece that waited for it waits for all of them (as `sweep.run_sweep` and
        `multiverse.run_plan` run a split training)."""
        out, new = Phase(self.name, self.rule), {}
        for i, (label, cost, needs, seeds) in enumerate(zip(self.labels, self.costs, self.needs, self.seed_costs())):
            wait = None if needs is None else tuple(k for n in _indices(needs) for k in new[n])
            if seeds is None:
                new[i] = (out.add(label, cost, wait or None),)
            else:
                new[i] = tuple(out.add(f"{label} seed {s}", c, wait or None) for s, c in enumerate(seeds))
        return out


def _indices(needs: int | tuple[int, ...]) -> tuple[int, ...]:
    return needs if isinstance(needs, tuple) else (needs,)


def simulate(phase: Phase, workers: int) -> tuple[float, float]:
    """The wall time of `phase` on `workers` workers under its rule, and its tail (from the
    first worker going idle for good to the end). "plan order": a free worker takes the first
    waiting piece whose training is done (`multiverse.run_plan`); "longest first": the pieces
    sorted by cost, none waiting (`sweep.run_sweep`); "in process": one at a time."""
    n = len(phase.costs)
    if n == 0:
        return 0.0, 0.0
    if phase.rule == "in process":
        return float(sum(phase.costs)), 0.0
    order = sorted(range(n), key=lambda i: -phase.costs[i]) if phase.rule == "longest first" else list(range(n))
    done: set[int] = set()
    waiting, running, free = list(order), [], list(range(workers))
    now, last_end = 0.0, [0.0] * workers
    while waiting or running:
        while free and waiting:
            pick = next((i for i in waiting if phase.needs[i] is None or done.issuperset(_indices(phase.needs[i]))),
                        None)
            if pick is None:  # every piece left waits for a training under way
                break
            waiting.remove(pick)
            heapq.heappush(running, (now + phase.costs[pick], pick, free.pop()))
        now, i, worker = heapq.heappop(running)
        done.add(i)
        free.append(worker)
        last_end[worker] = now
    # the tail as `schedule.tail` measures it: from the first worker idle for good to the end
    return now, now - min(last_end)


def _steps_of(cache: ResultCache, key: str, schema, column: str = "steps") -> float | None:
    got = cache.get(key, schema)
    if got is None:
        return None
    frame = got.get("test") if "test" in got else got.get("train")
    return None if frame is None or not len(frame) else float(frame[column].sum())


def _train_cost(job: Job, base: Config, cache: ResultCache, steps: schedule.StepsPerRound) -> float:
    """A job's training: from its cached training log, else the cost model's."""
    world_steps = _steps_of(cache, train_key(job, base), train_schema(job, base))
    if world_steps is None:
        return schedule.job_cost(Job(job.algo, job.seeds, job.rounds, job.overrides), base, steps)
    return schedule.world_step_seconds(job.algo, job.config(base).n_robots, world_steps, len(job.seeds))


def _per_seed(cache: ResultCache, key: str, schema) -> dict[int, float] | None:
    """World-steps per seed of a cached log (its test log, else its training log)."""
    got = cache.get(key, schema)
    frame = None if got is None else got.get("test") if "test" in got else got.get("train")
    return None if frame is None or not len(frame) else frame.groupby("seed")["steps"].sum().astype(float).to_dict()


def _seed_costs(job: Job, base: Config, cache: ResultCache, steps: schedule.StepsPerRound) -> list[float]:
    """A sweep job's or a training's pieces of one seed each (`sweep.split_job`), each run
    alone (a batch of one): its training from the cached log's steps of that seed, else the
    cost model's, plus its test rounds' likewise."""
    config = job.config(base)
    train = _per_seed(cache, train_key(job, base), train_schema(job, base)) or {}
    own = entry_key(job.to_dict(), config.to_dict())
    test = _per_seed(cache, own, job_schema(job, base)) if job.test_rounds else {}
    costs = []
    for s in job.seeds:
        one = Job(job.algo, (s,), job.rounds, job.overrides, job.test_rounds, job.test_before, job.test_learn,
                  job.test_obstacles)
        bare = Job(job.algo, (s,), job.rounds, job.overrides)
        cost = (schedule.world_step_seconds(job.algo, config.n_robots, train[s], 1) if s in train
                else schedule.job_cost(bare, base, steps))
        if job.test_rounds and test and s in test:
            batch = min(schedule.TEST_BATCH, job.test_rounds)
            cost += schedule.world_step_seconds(job.algo, config.n_robots, test[s], batch)
        elif job.test_rounds:
            cost += schedule.job_cost(one, base, steps) - schedule.job_cost(bare, base, steps)
        costs.append(cost)
    return costs


def _test_cost(job: Job, base: Config, cache: ResultCache, steps: schedule.StepsPerRound) -> float:
    """A sweep job's test rounds: from its own cache entry's log, else the cost model's."""
    if not job.test_rounds:
        return 0.0
    config, k = job.config(base), len(job.seeds)
    world_steps = _steps_of(cache, entry_key(job.to_dict(), config.to_dict()), job_schema(job, base))
    if world_steps is None:
        bare = Job(job.algo, job.seeds, job.rounds, job.overrides)
        return schedule.job_cost(job, base, steps) - schedule.job_cost(bare, base, steps)
    return schedule.world_step_seconds(job.algo, config.n_robots, world_steps, min(schedule.TEST_BATCH,
                                                                                   k * job.test_rounds))


def _unit_cost(unit: TestUnit, base: Config, cache: ResultCache) -> float:
    from .multiverse import piece_cost

    world_steps = _steps_of(cache, unit.key(base), unit_schema(unit, base))
    if world_steps is None:
        return piece_cost(("test", unit), base)
    config = unit.test_config(base)
    n_maps = len(unit.maps) if unit.maps is not None else len(test_maps()[unit.family])
    worlds = len(unit.job.seeds) * unit.rounds_per_map * n_maps
    return schedule.world_step_seconds(unit.job.algo, config.n_robots, world_steps, min(UNIT_BATCH, max(worlds, 1)))


def plan_phase(name: str, jobs: Sequence[Job], units: Sequence[TestUnit], trained: set, base: Config,
               cache: ResultCache, steps: schedule.StepsPerRound) -> Phase:
    """A `multiverse.run_plan` study from an empty results cache, whose table store holds
    `trained` (table keys; the phase adds its own): its pieces in run_plan's order."""
    phase, owner = Phase(name, "plan order"), {}
    for u in units:
        owner.setdefault(u.key(base), u)
    for j in jobs:
        key = tables_key(j, base)
        mine = [u for u in owner.values() if u.job == j]
        needs = None
        if any(u.after for u in mine) and key not in trained:
            bare = Job(j.algo, j.seeds, j.rounds, j.overrides)
            needs = phase.add(f"train {j.algo} {j.label}", _train_cost(j, base, cache, steps),
                              by_seed=_seed_costs(bare, base, cache, steps) if len(j.seeds) > 1 else None)
            trained.add(key)
        for u in mine:
            phase.add(f"test {j.label} {u.family} learn={u.learn} {'after' if u.after else 'before'}",
                      _unit_cost(u, base, cache), needs if u.after else None)
    return phase


def rebuild_phases(scale: str = "paper", *, base: Config | None = None,
                   cache: ResultCache | None = None) -> list[Phase]:
    """Every phase of `companion.run_all(scale)` from an empty results cache and table store,
    in its order, with every piece's cost from the results `cache` holds (default: the
    committed one)."""
    from .companion import STUDIES

    base = base or Config()
    cache = cache or ResultCache(default_cache(scale))
    steps = schedule.StepsPerRound.from_cache(cache.folder)
    trained: set = set()
    phases = []
    for study in STUDIES.values():
        for name, (jobs, units) in study.plans(scale, base, cache).items():
            if study.rule == "longest first":  # jobs that share a training (`train_key`) train once
                phase, first = Phase(name, study.rule), set()
                for j in jobs:
                    leader = train_key(j, base) not in first
                    cost = _train_cost(j, base, cache, steps) if leader else 0.0
                    first.add(train_key(j, base))
                    phase.add(f"{j.algo} {j.label or 'study'}", cost + _test_cost(j, base, cache, steps),
                              by_seed=_seed_costs(j, base, cache, steps) if leader and len(j.seeds) > 1 else None)
                trained |= {tables_key(j, base) for j in jobs}  # the sweeps keep their tables
            elif study.rule == "in process":
                phase = Phase(name, study.rule)
                for j in jobs:
                    phase.add(j.label, schedule.job_cost(j, base, steps))
            else:
                phase = plan_phase(name, jobs, units, trained, base, cache, steps)
            phases.append(phase)
    return phases


def study_plans(scale: str = "paper", *, base: Config | None = None,
                cache: ResultCache | None = None) -> dict[str, tuple[list[Job], list[TestUnit]]]:
    """The (jobs, units) of every study of `companion.STUDIES` run in plan order (a
    `multiverse.run_plan` study), in its order, by phase name; the mechanism study's
    paper-scale points (run last by `why.run`) as "mechanism paper points". `cache` (default:
    the committed one) tells the mechanism study's plan whether single-agent Q's noise rate is
    known (then it holds the noisy Team Q job, as a rebuild's second pass does)."""
    from .companion import STUDIES

    base = base or Config()
    cache = cache or ResultCache(default_cache(scale))
    return {name: plan for study in STUDIES.values() if study.rule == "plan order"
            for name, plan in study.plans(scale, base, cache).items()}


def restored_trainings(selected: Sequence[str], scale: str = "paper", *, base: Config | None = None,
                       cache: ResultCache | None = None) -> list[tuple[str, Job, list[TestUnit]]]:
    """What a rebuild of only the `selected` phases of `companion.STUDIES` must train first so
    that each finds the table store as a whole rebuild leaves it: the trainings a selected
    phase tests that an earlier, unselected phase keeps (the multiverse, the confirmatory
    study and the mechanism study's paper points test the sweeps' and the multiverse's).
    Each as (the phase that trains it, its job, that phase's units testing it after
    training; none for a sweep job, whose `run_sweep` tests it itself), in phase order."""
    from .companion import STUDIES

    base = base or Config()
    cache = cache or ResultCache(default_cache(scale))
    made: dict[str, tuple[str, Job, list[TestUnit]]] = {}  # table key -> its first trainer
    out: dict[str, tuple[str, Job, list[TestUnit]]] = {}
    for name, study in STUDIES.items():
        own: dict[str, tuple[str, Job, list[TestUnit]]] = {}
        for jobs, units in study.plans(scale, base, cache).values():
            if study.rule == "longest first":  # a sweep job tests its own tables
                own.update({tables_key(j, base): (name, j, []) for j in jobs})
            elif study.rule == "plan order":
                for u in units:
                    if u.after:
                        own.setdefault(tables_key(u.job, base), (name, u.job, []))[2].append(u)
        if name in selected:
            out.update({k: made[k] for k in own if k in made and made[k][0] not in selected})
        for key, what in own.items():
            made.setdefault(key, what)
    return list(out.values())


def predict(phases: Sequence[Phase], workers: Sequence[int] = (1, 2, 4, 16, 64), factor: float = 1.0,
            split: bool = False) -> pd.DataFrame:
    """Per worker count and phase: the phase's compute (CPU-minutes), its predicted wall time
    and tail (minutes), each cost scaled by `factor` (measured / estimated seconds, from a
    measured run); a "rebuild" row per worker count sums the phases. With `split` (results
    version 2), a phase with more workers than trainings runs them split by seed
    (`Phase.split`), as the sweeps and plans do."""
    rows = []
    for w in workers:
        total = {"workers": w, "phase": "rebuild", "pieces": 0, "compute min": 0.0, "wall min": 0.0,
                 "tail min": 0.0}
        for p in phases:
            p = p.split() if split and p.rule != "in process" and w > p.trainings > 0 else p
            scaled = Phase(p.name, p.rule, [c * factor for c in p.costs], p.needs, p.labels, p.by_seed)
            wall, tail = simulate(scaled, w)
            row = {"workers": w, "phase": p.name, "pieces": len(p.costs), "compute min": sum(scaled.costs) / 60,
                   "wall min": wall / 60, "tail min": tail / 60}
            rows.append(row)
            for k in ("pieces", "compute min", "wall min", "tail min"):
                total[k] += row[k]
        rows.append(total)
    return pd.DataFrame(rows)


def speedup(table: pd.DataFrame) -> pd.DataFrame:
    """Per worker count of a `predict` table: the rebuild's predicted wall time, its speed-up
    over one worker (the compute, when one worker is not listed), the workers' busy share
    (compute / (wall x workers)) and the phases' tails summed."""
    r = table[table["phase"] == "rebuild"].set_index("workers")
    one = r["wall min"].get(1, r["compute min"].iloc[0])
    return pd.DataFrame({"wall min": r["wall min"], "speed-up": one / r["wall min"],
                         "busy share": r["compute min"] / (r["wall min"] * r.index.to_numpy()),
                         "tails min": r["tail min"]}).reset_index()
