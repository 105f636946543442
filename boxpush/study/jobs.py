"""A job: one batch of seeds of one algorithm and config trained for some rounds, then tested, the
unit of work of a sweep and of every study's trainings; with its results-cache keys, the schemas
of its cached logs, its training log kept once (`record_training`) and, under results version 2,
its split into one piece per seed and the merge of the pieces' results (`split_job`,
`merge_pieces`, `merge_training`).

Running jobs (`run_job` in a worker, `run_sweep` over an executor) is `boxpush.study.sweep`'s,
which re-exports every name of this module.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace

import pandas as pd

from ..config import Config
from ..engine import RESULTS_VERSION
from ..io import invariants as inv
from ..io.cache import Frame, ResultCache, Schema
from ..io.tablestore import TableStore, tables_key
from ..training import Tables, merge_tables

__all__ = ["PROTOCOL", "TEST_LOG", "TRAIN_LOG", "Job", "describe_job", "job_schema", "make_jobs", "merge_pieces",
           "merge_training", "record_training", "split_job", "train_key", "train_schema"]

PROTOCOL = 1
"""Version of what `run_job` does with a job's fields; part of every cache key."""


@dataclass(frozen=True)
class Job:
    """One unit of work: train `seeds` with `algo` for `rounds`, then test for `test_rounds`."""

    algo: str
    seeds: tuple[int, ...]
    rounds: int
    overrides: tuple[tuple[str, object], ...] = ()
    test_rounds: int = 0
    test_before: bool = False
    """Also test untrained robots (zero tables) with the same test seeds."""
    test_learn: bool = True
    """Whether robots go on learning during test rounds (`evaluate(learn=...)`)."""
    test_obstacles: int | None = None
    """None: test on the fixed 11-obstacle map (Figs. 6-7); k: on random scenes with k obstacles."""
    label: str = field(default="", compare=False)

    def config(self, base: Config | None = None) -> Config:
        """The full config this job runs with."""
        return (base or Config()).replace(algorithm=self.algo, **dict(self.overrides))

    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("label")
        d["seeds"] = list(self.seeds)
        d["overrides"] = [list(kv) for kv in self.overrides]
        d["protocol"] = PROTOCOL
        if d["test_obstacles"] is None:  # the fig6 protocol: keys as before the field existed
            d.pop("test_obstacles")
        return d


TRAIN_LOG = {"seed": "int64", "round": "int64", "steps": "int64", "success": "bool", "return": "float64",
             "final_distance": "float64"}
"""The columns of a training log (`training.Trainer.log`) and their dtypes."""
TEST_LOG = {"after": "bool", "team": "int64", "seed": "int64", "round": "int64", "steps": "int64", "success": "bool",
            "return": "float64", "final_distance": "float64", "contact_steps": "int64"}
"""The columns of a job's test log (`run_job`: "after", then `evaluation.evaluate`'s)."""


def train_schema(job: Job, base: Config | None = None) -> Schema:
    """What the cache entry of a job's training holds: its log, one row per seed and round
    (exactly the job's seeds, rounds 0 to rounds - 1), each round's values as its config
    makes them (`invariants.round_checks`)."""
    config = job.config(base)
    checks = [inv.key_seeds(job.seeds), inv.in_range("round", 0, job.rounds - 1),
              inv.once(("seed", "round")), *inv.round_checks(config.max_steps, config.goal_tolerance, TRAIN_LOG)]
    return {"train": Frame(TRAIN_LOG, len(job.seeds) * job.rounds, inv.keyed(("seed", "round"), checks))}


def job_schema(job: Job, base: Config | None = None) -> Schema:
    """What a job's own cache entry holds: its test log (one row per phase, seed and round, the
    seed that of its team), or nothing for a job without test rounds."""
    if not job.test_rounds:
        return {}
    config = job.config(base)
    phases = (False, True) if job.test_before else (True,)
    keys = ("after", "seed", "round")
    checks = [inv.among("after", phases, "the phases it tests"),
              inv.key_seeds(job.seeds),
              inv.looked_up("seed", "team", dict(enumerate(job.seeds)), "the seed of its team"),
              inv.in_range("round", 0, job.test_rounds - 1), inv.once(keys),
              *inv.round_checks(config.max_steps, config.goal_tolerance, TEST_LOG)]
    return {"test": Frame(TEST_LOG, len(job.seeds) * job.test_rounds * len(phases), inv.keyed(keys, checks))}


def train_key(job: Job, base: Config | None = None) -> str:
    """The key of a job's training part (algorithm, seeds, rounds, overrides, full config):
    jobs that differ only in their test rounds share it, their training log (kept once in the
    results cache under this key) and their trained tables (`tablestore.TableStore`)."""
    return tables_key(job, base)


def record_training(cache: ResultCache, job: Job, base: Config | None, log: pd.DataFrame) -> None:
    """Cache a training's log under `train_key`, once: a log already cached for the same
    training must be equal to it, bit for bit (else the engine is not deterministic here)."""
    key = train_key(job, base)
    known = (cache.get(key, train_schema(job, base)) or {}).get("train")
    if known is None:
        what = {k: v for k, v in job.to_dict().items() if k in ("algo", "seeds", "rounds", "overrides")}
        cache.put(key, {"train": log}, {"kind": "train", **what}, job.config(base).to_dict())
    elif not known.equals(log):
        raise RuntimeError(f"{job.algo} seeds {list(job.seeds)}: training again gave another log "
                           "than the cached one (the engine is not deterministic here)")


def split_job(job: Job, version: int = RESULTS_VERSION) -> list[Job]:
    """The job as one piece per seed, whose results `merge_pieces` makes into exactly the
    job's own: under results version 2 only, where a seed's training and test rows are a
    function of its seed and config alone (under version 1 they depend on the batch, so a
    job does not split: ValueError)."""
    if version < 2:
        raise ValueError("under results version 1 a seed's result depends on its batch: a job splits by seed "
                         "only under results version 2 (BOXPUSH_RESULTS_VERSION=2)")
    return [replace(job, seeds=(s,)) for s in job.seeds]


def merge_pieces(job: Job, results: Sequence[dict[str, pd.DataFrame]],
                 tables: Sequence[Tables] = ()) -> tuple[dict[str, pd.DataFrame], Tables | None]:
    """`run_job`'s result and the trained tables of `job` from those of its `split_job` pieces
    (in their order): the training logs one after the other, as `train` orders them; the test
    logs phase by phase ("before", then "after"), each piece's team renumbered to its seed's
    place in the job, as `evaluate` orders them; the tables side by side (None without
    them)."""
    out = {}
    if all(r.get("train") is not None for r in results):
        out["train"] = pd.concat([r["train"] for r in results], ignore_index=True)
    if job.test_rounds:
        phases = []
        for after in ([False] if job.test_before else []) + [True]:
            for team, r in enumerate(results):
                rows = r["test"][r["test"]["after"] == after].copy()
                rows["team"] = team
                phases.append(rows)
        out["test"] = pd.concat(phases, ignore_index=True)
    return out, merge_tables(tables) if tables else None


def merge_training(cache: ResultCache, job: Job, base: Config | None, store: TableStore) -> Tables:
    """Keep the training of `job` merged from its `split_job` pieces' (each trained, its tables
    in `store` and its log in `cache`): its tables in the store and its log in the cache,
    under the job's own keys, as if it had trained whole (a study's training, `multiverse.run_plan`)."""
    pieces = split_job(job)
    kept = [store.get(train_key(p, base), p, base) for p in pieces]
    logs = [(cache.get(train_key(p, base), train_schema(p, base)) or {}).get("train") for p in pieces]
    missing = [p.seeds[0] for p, t, log in zip(pieces, kept, logs) if t is None or log is None]
    if missing:
        raise KeyError(f"{describe_job(job)}: the pieces of seeds {missing} are not all kept; train them again")
    merged, tables = merge_pieces(job, [{"train": log} for log in logs], kept)
    record_training(cache, job, base, merged["train"])
    store.put(train_key(job, base), tables)
    return tables


def describe_job(job: Job) -> str:
    """One line's name of a job: its algorithm, seeds and overrides."""
    return f"{job.algo} seeds {list(job.seeds)} {dict(job.overrides)}"


def make_jobs(algos: Iterable[str], seeds: Sequence[int], rounds: int,
              grid: Mapping[str, Sequence] | None = None, *, seeds_per_job: int = 5,
              test_rounds: int = 0, test_before: bool = False, test_learn: bool = True,
              test_obstacles: int | None = None) -> list[Job]:
    """The grid as jobs: every algorithm × every combination of override values × seed batch."""
    grid = dict(grid or {})
    names = sorted(grid)
    combos = list(itertools.product(*(grid[n] for n in names))) or [()]
    seeds = tuple(int(s) for s in seeds)
    batches = [seeds[i:i + seeds_per_job] for i in range(0, len(seeds), seeds_per_job)]
    return [Job(a, b, rounds, tuple(zip(names, combo)), test_rounds, test_before, test_learn, test_obstacles)
            for a in algos for combo in combos for b in batches]
