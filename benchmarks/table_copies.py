"""Benchmark (not a test): what a test world's copy of its team's tables costs, copy-on-write
(`engine.memory.cow_take` through its in-memory file) against a plain ``np.take``.

For Team Q's tables (8192 states x 216 joint actions, float64: 14 MB a team) and each
(teams, worlds per team): the CPU time of the copy followed by a test round's few writes (one
row in 50 of each world) and its release, median of `--repeats` interleaved repeats, and the
memory the copies would hold. `cow_take` takes the plain copy below `memory.COW_FROM` copies of
the source; this measures both ways whatever it would choose.

Usage: ``python benchmarks/table_copies.py [--repeats 7]``; prints a Markdown table.
"""

from __future__ import annotations

import argparse
import statistics
import time
from unittest import mock

import numpy as np

from boxpush.engine import memory

CASES = [(2, 1), (3, 3), (10, 1), (10, 2), (10, 5)]
"""(teams, worlds per team): the quick scale's 2 seeds up to a paper-scale test unit's 10 teams
of 5 worlds."""


def one(given: np.ndarray, teams: np.ndarray, cow: bool) -> float:
    """CPU seconds of one copy, its writes and its release."""
    start = time.process_time()
    with mock.patch.object(memory, "COW_FROM", 0 if cow else float("inf")):
        rows = memory.cow_take(given, teams)
    rows[:, 0, ::50, 0] += 1.0
    del rows
    return time.process_time() - start


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=7)
    a = p.parse_args(argv)
    if a.repeats < 1:
        p.error("--repeats must be at least 1")
    rng = np.random.default_rng(0)
    print("| teams | worlds a team | copies (MB) | copy-on-write (ms CPU) | np.take (ms CPU) |")
    print("|---:|---:|---:|---:|---:|")
    for n_teams, per in CASES:
        given = rng.random((n_teams, 1, 8192, 216))
        teams = np.repeat(np.arange(n_teams), per)
        times = {True: [], False: []}
        for _ in range(a.repeats):
            for cow in (True, False):
                times[cow].append(one(given, teams, cow))
        print(f"| {n_teams} | {per} | {given[0].nbytes * len(teams) / 1e6:,.0f} | "
              f"{statistics.median(times[True]) * 1e3:.0f} | {statistics.median(times[False]) * 1e3:.0f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
