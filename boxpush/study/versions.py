"""The answer's robustness to the physics' last bits: results version 1 beside version 2.

Results version 2 (one pymunk Space per world, `boxpush.engine.version`) changes the last
bits of every contact, so every paper-scale number moves a little; the verdict rules do not
change. What the comparison asks (docs/decisions.md, "Results version 2: what is expected to
move") is whether an *outcome* moves: a co-primary verdict (held-out family, learning on and
off) or the contest's ranking. Version 1's cache is replaced by version 2's when version 2
becomes the default, so version 1's answer is kept as a small snapshot, `data/results_v1`
(the co-primary table and the contest's rankings, written by `write_snapshot` from version
1's cache), and `side_by_side` sets it beside version 2's. A verdict that moves is
*fragile*: the README names it, with its two numbers.
"""

from __future__ import annotations

import math
from pathlib import Path
from statistics import NormalDist

import pandas as pd

from ..config import Config
from ..io.cache import ResultCache, default_cache
from ..safeio import InputError

SNAPSHOT_FILES = ("coprimary.csv", "contest.csv")
"""The snapshot: the co-primary table (`judge.tables.coprimary`) and the contest's rankings
(`contest.best_learner`, learning on and off, held-out family)."""
KEYS = ["label", "claim", "reading", "remedy", "test"]
"""What names one co-primary comparison (``test``: its test mode, `judge.tables.TEST_MODES`)."""
COMPARED_MODES = ("learning on", "learning off")
"""The test modes both versions have: frozen-greedy exists from version 2 on, so it has no
version-1 side and nothing of it can move."""


def snapshot_dir() -> Path:
    """Where version 1's snapshot is kept: ``data/results_v1`` beside the results cache."""
    return Path(default_cache("paper")).parent / "results_v1"


def snapshot(scale: str = "paper", cache: ResultCache | None = None) -> dict[str, pd.DataFrame]:
    """The co-primary table and the contest's rankings of the results in `cache` (default: the
    committed one), computing nothing: a missing result is refused in one line (InputError)."""
    from ..judge import tables as T
    from . import confirmatory, contest

    cache = cache or ResultCache(default_cache(scale))
    missing = confirmatory.missing(scale, cache=cache) + contest.contest_missing(scale, cache=cache)
    if missing:
        raise InputError(f"results cache {cache.folder}: {len(missing)} result(s) of the confirmatory study or the "
                         "contest are missing; compute them first (python -m boxpush study)")
    max_steps = Config().max_steps
    coprimary = T.coprimary(confirmatory.run(scale, cache=cache, workers=0), max_steps)
    log = contest.run_contest(scale, cache=cache, workers=0)
    rankings = [contest.best_learner(log, max_steps, test=mode).assign(learn=mode == "learning on")
                for mode in COMPARED_MODES]
    return {"coprimary": coprimary, "contest": pd.concat(rankings, ignore_index=True)}


def write_snapshot(folder: Path, tables: dict[str, pd.DataFrame]) -> None:
    """Write `snapshot`'s tables into `folder` as CSV, together (`io.archives.write_together`)."""
    from ..io.archives import write_together

    folder.mkdir(parents=True, exist_ok=True)
    write_together([(folder / f"{name}.csv", tables[name].to_csv(index=False)) for name in ("coprimary", "contest")])


def read_snapshot(folder: Path | None = None) -> dict[str, pd.DataFrame]:
    """Version 1's snapshot (`write_snapshot`), each file checked for its columns."""
    folder = folder or snapshot_dir()
    out = {}
    for name, needs in (("coprimary", [*KEYS, "estimate", "ci_low", "ci_high", "verdict"]),
                        ("contest", ["best", "against", "estimate", "ci_low", "ci_high", "ahead", "learn"])):
        path = folder / f"{name}.csv"
        try:
            frame = pd.read_csv(path)
        except (OSError, ValueError) as e:
            raise InputError(f"{path}: cannot be read as version 1's snapshot ({e})") from None
        lacking = [c for c in needs if c not in frame.columns]
        if lacking:
            raise InputError(f"{path}: lacks the column(s) {lacking} of version 1's snapshot")
        out[name] = frame
    return out


def _key_frame(table: pd.DataFrame) -> pd.DataFrame:
    """The co-primary rows of a `judge.tables.coprimary` table under `COMPARED_MODES`, keyed by `KEYS`."""
    table = table[table["co_primary"].astype(bool) & table["test"].isin(COMPARED_MODES)]
    return table.assign(**{k: table[k].fillna("").astype(str) for k in KEYS})


def expected_shift(seeds_low, seeds_high, confidence: float = 0.95):
    """The registered scale of a version-2 shift (docs/decisions.md, "Results version 2: what
    is expected to move"): s = √2 × the standard error of the version-1 estimate, read off its
    seeds-only interval (half its width over the normal quantile of `confidence`)."""
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    return math.sqrt(2) * (seeds_high - seeds_low) / (2 * z)


def side_by_side(v1: pd.DataFrame, v2: pd.DataFrame) -> pd.DataFrame:
    """Every co-primary comparison's estimate, interval and verdict under version 1 and version
    2 (the test modes both have, `COMPARED_MODES`), one row each, and whether its verdict moved
    (``fragile``); with version 1's seeds-only interval, the registered scale ``s`` of a shift
    (`expected_shift`) and the shift in units of it (``shift in s``, the prediction's "more than
    3 s" refutes it). A comparison only one version has is kept, its other side empty (and
    counted as moved)."""
    cols = ["estimate", "ci_low", "ci_high", "verdict"]
    first = _key_frame(v1)
    first = first.assign(s=expected_shift(first["seeds_low"], first["seeds_high"])) if "seeds_low" in first else first
    both = first[KEYS + cols + [c for c in ("s",) if c in first]].merge(
        _key_frame(v2)[KEYS + cols], on=KEYS, how="outer", suffixes=(" v1", " v2"), sort=False)
    if "s" in both:
        both["shift in s"] = (both["estimate v2"] - both["estimate v1"]) / both["s"]
    return both.assign(fragile=both["verdict v1"].ne(both["verdict v2"]))


def ranking_side_by_side(v1: pd.DataFrame, v2: pd.DataFrame) -> pd.DataFrame:
    """The contest's rankings of both versions: per protocol (learning on, off) and learner
    compared with the best, the best learner, the effect and whether it is *ahead of* or *tied
    with* it under each version, and whether that word (or the best learner) moved."""
    def words(r: pd.DataFrame) -> pd.DataFrame:
        return r.assign(learn=r["learn"].astype(bool), word=r["ahead"].astype(bool).map({True: "ahead of",
                                                                                       False: "tied with"}))

    cols = ["best", "estimate", "ci_low", "ci_high", "word"]
    both = words(v1)[["learn", "against", *cols]].merge(words(v2)[["learn", "against", *cols]],
                                                        on=["learn", "against"], how="outer", suffixes=(" v1", " v2"))
    return both.assign(moved=both["word v1"].ne(both["word v2"]) | both["best v1"].ne(both["best v2"]))
