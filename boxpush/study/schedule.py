"""Scheduling a sweep: what each job costs, the order to run them in, progress and the tail.

A sweep's jobs differ in cost by two orders of magnitude (a paper-scale study job trains 10
seeds for 10,000 rounds, an n-robot job 3 seeds for 200), so the order matters on a few
cores: started last, a long job leaves the other cores idle while it finishes. `run_sweep`
submits every job at once, longest first by `job_cost`, so no core idles while work remains
and the run ends on short jobs. `Progress` prints one line per finished job with a running
estimate of what is left, and at the end the tail: the time from the first worker going
idle to the last job ending (`tail`).

The cost model (a decision, see docs/decisions.md) is an estimate in seconds of one core:

* world-steps: seeds x rounds x expected steps per round, for training and for each test
  phase (test rounds are run in batches of `evaluation.evaluate`'s 32 worlds);
* expected steps per round: measured from the logs of cached results of the same
  condition (algorithm, overrides, training rounds and step limit) when there are some,
  whatever code made them (a stale entry still says how long that condition's rounds
  are); else a fraction of `max_steps`:
  `TRAIN_STEP_FRACTION` in training, `TEST_STEP_FRACTION` in the test rounds on the
  11-obstacle map, which untrained and trained teams alike rarely solve;
* seconds per world-step: ``FIXED_US / batch + PER_WORLD_US`` (the step's fixed cost is
  shared by the batch), plus ``TEAM_US_PER_COLUMN x 6^n`` for Team Q, whose every step
  reads rows of 6^n joint actions (fitted to `benchmarks/bench.py` and a paper-scale test
  unit of each learner, 2026-12-16).

Only the order and the estimate depend on this model, never a result. The estimate is
corrected while the sweep runs: `Progress` scales the remaining estimates by the ratio of
measured to estimated time of the jobs finished so far.
"""

from __future__ import annotations

import os
import socket
import sys
import textwrap
import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

WIDTH = 100
"""Columns a line of progress fits in (every command's output: `boxpush.cli.support.WIDTH`)."""


def fit_width(line: str, indent: str = "    ") -> str:
    """`line` wrapped at `WIDTH` columns, its continuation lines indented (a log reader tells
    them from the next line of progress); words (paths, job names) are never cut."""
    return textwrap.fill(line, WIDTH, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False)


TRAIN_STEP_FRACTION = 0.4
"""Expected steps per training round / max_steps, without a cached log (the paper-scale study
averaged ~1,800 of 5,000)."""
TEST_STEP_FRACTION = 1.0
"""Expected steps per test round / max_steps on the 11-obstacle map, without a cached log."""
FIXED_US = 3.0
"""Fixed cost of one batched step (µs), shared by the worlds of the batch (the fused loop,
`boxpush.engine.fused`, left little: 1.9 µs per world-step at batch 10 and at 64 in `make bench`)."""
PER_WORLD_US = 2.2
"""Cost of one world in a batched step (µs), single-agent Q (more than the benchmark's 1.6:
paper-scale rounds spend more of their steps in contact, which costs pymunk more)."""
TEAM_US_PER_COLUMN = 2.5e-3
"""Extra cost per joint-action column of a Team Q row (µs), 6^n columns."""
TEST_BATCH = 32
"""Worlds per batch of test rounds (`evaluation.evaluate`'s default)."""


def _condition(job, config) -> tuple:
    """What decides a job's steps per round: algorithm, overrides, rounds and the step limit."""
    overrides = tuple(sorted((k, _hashable(v)) for k, v in job.overrides))
    return (job.algo, overrides, job.rounds, config.max_steps)


@dataclass
class StepsPerRound:
    """Mean steps per round measured per condition, from cached results: ``train`` and ``test``
    map a condition (algorithm, overrides, training rounds, max_steps) to (mean steps, rounds seen)."""

    train: dict = field(default_factory=dict)
    test: dict = field(default_factory=dict)

    @classmethod
    def from_cache(cls, folder: str | Path) -> StepsPerRound:
        """Read every readable entry of a cache folder (valid or stale); skip the others, and
        entries whose job or steps are not what a sweep writes (a foreign entry in the folder:
        any job, any arrays) without a word, since the estimate only guides the order of work."""
        from ..io.archives import read_npz
        from ..io.cache import RESULT_FORMAT

        out = cls()
        for path in sorted(Path(folder).glob("*.npz")):
            try:
                meta, arrays = read_npz(path, RESULT_FORMAT, "cached result")
                job = meta["job"]
                cond = (job["algo"], tuple(sorted((k, _hashable(v)) for k, v in job["overrides"])),
                        int(job["rounds"]), int(meta["config"]["max_steps"]))
                hash(cond)
                found = {name: arrays.get(f"{name}.steps") for name in ("train", "test")}
                found = {name: (float(np.sum(s)), len(s)) for name, s in found.items()
                         if s is not None and s.ndim == 1 and s.dtype.kind in "iu" and len(s)}
            except Exception:  # noqa: BLE001 - whatever a foreign entry holds, it is skipped
                continue
            for name, table in (("train", out.train), ("test", out.test)):
                if name in found:
                    total, k = found[name]
                    mean, n = table.get(cond, (0.0, 0))
                    table[cond] = ((mean * n + total) / (n + k), n + k)
        return out


def _hashable(v):
    return tuple(_hashable(x) for x in v) if isinstance(v, (list, tuple)) else v


def world_step_seconds(algo: str, n_robots: int, world_steps: float, batch: int) -> float:
    """Estimated seconds of one core for `world_steps` of learner `algo` in batches of `batch`."""
    column_us = TEAM_US_PER_COLUMN * 6**n_robots if algo == "team" else 0.0
    return world_steps * (FIXED_US / max(batch, 1) + PER_WORLD_US * n_robots / 3 + column_us) * 1e-6


def job_cost(job, base=None, steps: StepsPerRound | None = None) -> float:
    """Estimated seconds of one core to run `job` (training, then its test phases)."""
    config = job.config(base)
    cond = _condition(job, config)
    steps = steps or StepsPerRound()

    def seconds(world_steps: float, batch: int) -> float:
        return world_step_seconds(job.algo, config.n_robots, world_steps, batch)

    k = len(job.seeds)
    per_round = steps.train.get(cond, (TRAIN_STEP_FRACTION * config.max_steps, 0))[0]
    cost = seconds(k * job.rounds * per_round, k)
    if job.test_rounds:
        phases = 2 if job.test_before else 1
        per_test = steps.test.get(cond, (TEST_STEP_FRACTION * config.max_steps, 0))[0]
        cost += seconds(phases * k * job.test_rounds * per_test, min(TEST_BATCH, k * job.test_rounds))
    return cost


def longest_first(jobs: Sequence, costs: dict) -> list:
    """The jobs ordered by estimated cost, longest first (ties keep their order)."""
    return sorted(jobs, key=lambda j: -costs[j])


def worker_id() -> str:
    """Who runs this: host, process and thread (a pool's worker, a Dask worker, a test thread)."""
    return f"{socket.gethostname()}:{os.getpid()}:{threading.get_ident()}"


def tail(timings: Iterable[dict], workers: int, start: float) -> float:
    """Seconds from the first worker going idle for good to the last job ending.

    `timings` has one dict per job run, with ``worker``, ``start`` and ``end`` (wall clock,
    seconds). A worker goes idle for good when its last job ends; one that ran nothing was
    idle from `start` on.
    """
    last: dict[str, float] = {}
    for t in timings:
        last[t["worker"]] = max(last.get(t["worker"], -np.inf), t["end"])
    if not last:
        return 0.0
    first_idle = start if len(last) < workers else min(last.values())
    return max(last.values()) - first_idle


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.1f} min" if seconds >= 60 else f"{seconds:.0f} s"


def _describe_job(job) -> str:
    what = job.label or ", ".join(f"{k}={v}" for k, v in job.overrides) or "study"
    return f"{job.algo:6s} {what} ({len(job.seeds)} seeds x {job.rounds} rounds)"


class Progress:
    """Reports a sweep as it runs: the plan, one line per job, a running ETA, the tail.

    `run_sweep` calls `plan` once, `done` per job and `finish` at the end; so does
    `multiverse.run_multiverse`, whose jobs are its pieces (a training or a test unit), each
    named by `describe` (default: a sweep job's algorithm, label and size). One Progress may
    report several plans in turn (a companion phase runs a study's plans one after the
    other): each plan's count, ETA, tail and busy share are its own, while `timings` keeps
    every job timed since the Progress was made.
    """

    def __init__(self, stream=None, clock=time.time, describe=None):
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.describe = describe or _describe_job
        self.timings: list[dict] = []
        self.costs: dict = {}
        self.left: set = set()
        self.count = 0
        self.total = 0
        self.workers = 1
        self.start = clock()
        self.tail_seconds = 0.0
        self.first = 0  # index in `timings` of the current plan's first job

    def _print(self, line: str) -> None:
        print(fit_width(line), file=self.stream, flush=True)

    def plan(self, jobs: Sequence, todo: Sequence, costs: dict, workers: int, *, what: str = "jobs",
             order: str = "longest first") -> None:
        """Called before the first job: what runs, in which order, and the first estimate."""
        self.start, self.first, self.count = self.clock(), len(self.timings), 0
        self.total, self.workers, self.costs, self.left = len(jobs), max(workers, 1), dict(costs), set(todo)
        cpu = sum(costs[j] for j in todo)
        self._print(f"{len(jobs)} {what}: {len(jobs) - len(todo)} cached, {len(todo)} to run on {self.workers} "
                    f"worker(s), {order}; estimated {_minutes(cpu)} of compute, ETA {_minutes(self.eta())}")

    def _own(self) -> list[dict]:
        """The timings of the current plan's jobs."""
        return self.timings[self.first:]

    def _factor(self) -> float:
        ran = [t for t in self._own() if t["job"] in self.costs]
        est = sum(self.costs[t["job"]] for t in ran)
        return sum(t["end"] - t["start"] for t in ran) / est if est > 0 else 1.0

    def eta(self) -> float:
        """Seconds of wall time left: the remaining estimates, scaled by measured/estimated so
        far, less the time already spent on running jobs, over the workers that can share it."""
        if not self.left:
            return 0.0
        k = self._factor()
        remaining = sorted((k * self.costs[j] for j in self.left), reverse=True)
        busy = max(0.0, (self.clock() - self.start) * self.workers - sum(t["end"] - t["start"] for t in self._own()))
        return max(0.0, sum(remaining) - busy) / min(self.workers, len(remaining))

    def done(self, job, how: str, timing: dict | None = None) -> None:
        """One job finished ("cached", "ran", "retried", "failed"): print its line and the ETA."""
        self.count += 1
        self.left.discard(job)
        took = ""
        if timing is not None:
            self.timings.append(dict(timing, job=job))
            took = f" in {_minutes(timing['end'] - timing['start'])} (est. {_minutes(self.costs.get(job, 0))})"
        elapsed = self.clock() - self.start if self.total else 0.0
        eta = f"; {len(self.left)} left, ETA {_minutes(self.eta())}" if self.left else ""
        self._print(f"[{self.count}/{self.total}] {elapsed:7.0f}s {how:7s} {self.describe(job)}{took}{eta}")

    def finish(self) -> float:
        """At the end: print and return the tail (seconds)."""
        own = self._own()
        if not own:
            return 0.0
        wall = self.clock() - self.start
        t = self.tail_seconds = tail(own, self.workers, self.start)
        busy = sum(x["end"] - x["start"] for x in own)
        self._print(f"done in {_minutes(wall)}: tail {_minutes(t)} (first worker idle to last job end), "
                    f"workers busy {100 * busy / max(wall * self.workers, 1e-9):.0f}% of the run")
        return t
