"""What the values of a cached result must be: each kind's invariants, as named checks.

A cache entry whose checksums and schema are right can still hold values its job cannot make
(a hand edit with its checksums recomputed looks the same as a bug in a writer): negated
steps, a NaN distance, maps of another family, one seed's rows in place of another's. Each
result kind declares its invariants as a list of `Check` over its frame, beside its schema
(`sweep.train_schema`, `sweep.job_schema`, `multiverse.unit_schema`, `why.derived_schema`,
`lenient.trace_schema`); the cache reader (`cache.ResultCache.get`) runs them once, and an
entry that breaks one is named in one line (the invariant, how many rows break it, the first
of them by its keys) and treated as absent: recomputed, or refused by a reader that cannot
recompute. The builders below are the invariants the kinds share; each gives the mask of the
rows that break it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..safeio import clip


@dataclass(frozen=True)
class Check:
    """One invariant of a frame: what it says (the report names it) and `broken`, the rows
    (a boolean mask) that break it."""

    name: str
    broken: Callable[[pd.DataFrame], np.ndarray]
    shows: tuple[str, ...] = ()
    """The columns that name an offending row in a report (before those the check reads)."""
    reads: tuple[str, ...] = ()
    """The columns the check reads (shown with their offending values)."""


def problem(frame: pd.DataFrame, checks: Sequence[Check]) -> str | None:
    """The first of `checks` that `frame` breaks, in one line (the invariant, how many rows
    break it and the first of them), or None."""
    for check in checks:
        bad = np.asarray(check.broken(frame), bool)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            shown = [c for c in dict.fromkeys((*check.shows, *check.reads)) if c in frame.columns]
            example = ", ".join(f"{c} = {_value(frame[c].iloc[i])}" for c in shown)
            return (f"invariant '{check.name}' broken by {int(bad.sum()):,} of {len(frame):,} rows, "
                    f"e.g. row {i}: {clip(example, 160)}")
    return None


def _value(v) -> str:
    return repr(v.item() if isinstance(v, np.generic) else v)


def _span(values: Sequence) -> str:
    """Sorted values in short: integers "0..9" when contiguous, else the list (clipped)."""
    whole = all(isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_)) for x in values)
    if whole and len(values) > 2 and list(values) == list(range(values[0], values[-1] + 1)):
        return f"{values[0]}..{values[-1]}"
    return clip(list(values), 60)


def in_range(column: str, low: float, high: float, what: str = "") -> Check:
    """`column` in [low, high] (NaN breaks it)."""
    def broken(f):
        x = f[column].to_numpy()
        return ~((x >= low) & (x <= high))
    return Check(f"{column} in [{low:,}, {high:,}]{what}", broken, reads=(column,))


def finite(column: str, low: float | None = None) -> Check:
    """`column` finite (and at least `low`, if given)."""
    def broken(f):
        x = f[column].to_numpy(float)
        return ~np.isfinite(x) | (x < low if low is not None else False)
    return Check(f"{column} finite" + (f" and >= {low:g}" if low is not None else ""), broken, reads=(column,))


def among(column: str, values: Iterable, what: str) -> Check:
    """`column` one of `values` (`what` names them: "the seeds its key names")."""
    allowed = sorted(set(values))

    def broken(f):
        return ~f[column].isin(allowed).to_numpy()
    return Check(f"{column} among {what} ({_span(allowed)})", broken, reads=(column,))


def key_seeds(seeds: Iterable[int]) -> Check:
    """``seed`` among the seeds the entry's key names (its job's)."""
    return among("seed", seeds, "the seeds its key names")


def once(columns: Sequence[str]) -> Check:
    """No two rows with the same `columns` (with the schema's row count and `among` on each
    column: every combination exactly once, nothing missing or duplicated)."""
    def broken(f):
        return f.duplicated(list(columns), keep="first").to_numpy()
    return Check("one row per " + " x ".join(columns), broken, reads=tuple(columns))


def looked_up(column: str, by: str, table: Mapping, what: str) -> Check:
    """`column` equal to ``table[by]``, bit for bit (`what` names the table: "its map's")."""
    def broken(f):
        want = f[by].map(table).to_numpy(float)
        return ~(f[column].to_numpy(float) == want)
    return Check(f"{column} {what}", broken, reads=(by, column))


def at_most(column: str, bound: str) -> Check:
    """`column` at most column `bound`, row by row."""
    return Check(f"{column} <= {bound}", lambda f: ~(f[column].to_numpy() <= f[bound].to_numpy()),
                 reads=(column, bound))


def keyed(keys: Sequence[str], checks: Iterable[Check]) -> list[Check]:
    """`checks` reporting an offending row by its `keys` (its seed, map, round, ...)."""
    return [Check(c.name, c.broken, tuple(keys), c.reads) for c in checks]


def round_checks(max_steps: int, goal_tolerance: float, columns: Iterable[str]) -> list[Check]:
    """What every row of a log of rounds satisfies (`rounds.run_rounds`), for the `columns`
    it logs: steps in [1, max_steps]; success exactly when the final distance is within the
    goal tolerance, and a round that failed ran to the step limit; the final distance finite
    and non-negative; the return (where logged) finite; contact steps (where logged) in
    [0, steps]."""
    def success_rule(f):
        success = f["success"].to_numpy(bool)
        return (success != (f["final_distance"].to_numpy(float) <= goal_tolerance)) | (
            ~success & (f["steps"].to_numpy() != max_steps))

    checks = [in_range("steps", 1, max_steps), finite("final_distance", 0.0),
              Check(f"success exactly when final_distance <= {goal_tolerance:g}, else steps = {max_steps:,}",
                    success_rule, reads=("success", "steps", "final_distance"))]
    columns = set(columns)
    checks += [finite("return")] if "return" in columns else []
    checks += [in_range("contact_steps", 0, max_steps), at_most("contact_steps", "steps")] \
        if "contact_steps" in columns else []
    return checks
