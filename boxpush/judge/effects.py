"""The effects every verdict judges, and the one improvement rule, shared by both versions.

A test log is first `normalise`d: each metric on its 0..1 scale (``steps``: steps /
max_steps; ``success``; ``distance``: final / start–goal distance; ``contact``: the share of
steps touching an obstacle). An effect is oriented by `SIGN` so that positive is better
(fewer steps, more success, less distance), and measured in one of two designs:

* ``"seeds"`` (version 1, `boxpush.judge.verdict`): per-seed means (rounds within a map,
  then maps: `stats.seed_means`), the percentile bootstrap over seeds; with a floor/ceiling
  flag (`bounded`).
* ``"crossed"`` (version 2, `boxpush.judge.verdict_v2`): per-(seed, map) cell means
  (`stats.cell_means`), the bootstrap over seeds × maps (`stats.crossed_ci`), and beside it
  the seeds-only interval of the per-seed means over maps.

`judge_improvement` turns an interval into an outcome; version 1 keeps one word ("partly")
for the two version 2 tells apart.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .stats import CONFIDENCE, bootstrap_ci, bootstrap_diff_ci, cell_means, crossed_ci, seed_means

SIGN = {"steps": -1.0, "success": +1.0, "distance": -1.0}
"""+1 where more is better, -1 where less is better: effect = SIGN·(after - before)."""

DESIGNS = ("seeds", "crossed")
"""How an effect's interval is drawn: over seeds (version 1) or over seeds × maps (version 2)."""

BOUND_SHARE = 0.9
"""Version 1's floor/ceiling (`verdict.Rules.bound_share`): more than this share of the rounds
of both compared conditions at the same bound of the scale."""


def normalise(test: pd.DataFrame, max_steps: int) -> pd.DataFrame:
    """Add the metric columns (module docstring) to a test log with columns steps, success,
    final_distance, start_distance and contact_steps."""
    out = test.copy()
    out["steps_frac"] = out["steps"] / max_steps
    out["success_frac"] = out["success"].astype(float)
    out["distance_frac"] = out["final_distance"] / out["start_distance"]
    out["contact_frac"] = out["contact_steps"] / out["steps"]
    return out


def column(metric: str) -> str:
    """The `normalise`d column of `metric`."""
    return f"{metric}_frac"


def bounded(a: pd.DataFrame, b: pd.DataFrame, metric: str, share: float = BOUND_SHARE) -> str:
    """"floor", "ceiling" or "" for `metric` compared between the rounds a and b."""
    fail_a, fail_b = 1 - a["success"].astype(float).mean(), 1 - b["success"].astype(float).mean()
    if metric in ("steps", "success") and fail_a > share and fail_b > share:
        return "floor"
    if metric in ("success", "distance") and 1 - fail_a > share and 1 - fail_b > share:
        return "ceiling"
    return ""


def _common(*parts: pd.DataFrame) -> tuple[list, list]:
    """The seeds common to every part (paired) and the maps common to every part."""
    seeds = sorted(set.intersection(*(set(p["seed"]) for p in parts)))
    maps = sorted(set.intersection(*(set(p["map"]) for p in parts)))
    return seeds, maps


def _design(design: str) -> None:
    if design not in DESIGNS:
        raise ValueError(f"design {design!r} is unknown: choose one of {DESIGNS}")


def paired_effect(before: pd.DataFrame, after: pd.DataFrame, metric: str, *, design: str = "crossed",
                  confidence: float = CONFIDENCE, bound_share: float = BOUND_SHARE) -> dict:
    """SIGN·(after − before) of `metric` for the same seeds (normalised logs): its estimate and
    interval (``estimate``, ``ci_low``, ``ci_high``, ``seeds``) in `design`; "seeds" adds the
    floor/ceiling flag ``bound``, "crossed" the seeds-only interval (``seeds_low``,
    ``seeds_high``) and the number of common ``maps``."""
    _design(design)
    c, k = column(metric), SIGN[metric]
    if design == "seeds":
        b = seed_means(before, [c]).set_index("seed")[c]
        a = seed_means(after, [c]).set_index("seed")[c]
        common = b.index.intersection(a.index)
        d = k * (a[common] - b[common]).to_numpy(dtype=float)
        lo, hi = bootstrap_ci(d, confidence=confidence)
        return {"estimate": float(d.mean()) if len(d) else math.nan, "ci_low": lo, "ci_high": hi,
                "bound": bounded(before, after, metric, bound_share), "seeds": len(d)}
    seeds, maps = _common(before, after)
    x, y = cell_means(after, c, seeds, maps), cell_means(before, c, seeds, maps)
    est, lo, hi = crossed_ci(k * x, k * y, paired=True, confidence=confidence)
    s_lo, s_hi = (bootstrap_ci(np.nanmean(k * (x - y), axis=1), confidence=confidence) if len(seeds) > 1
                  else (math.nan, math.nan))
    return {"estimate": est, "ci_low": lo, "ci_high": hi, "seeds_low": s_lo, "seeds_high": s_hi,
            "seeds": len(seeds), "maps": len(maps)}


def unpaired_effect(better: pd.DataFrame, worse: pd.DataFrame, metric: str, *, design: str = "crossed",
                    confidence: float = CONFIDENCE, bound_share: float = BOUND_SHARE) -> dict:
    """SIGN·(better − worse) of `metric` for two independently trained learners (seeds resampled
    separately; in "crossed", maps jointly, on the maps both were tested on), with the same
    columns as `paired_effect` (``seeds``: the smaller seed count)."""
    _design(design)
    c, k = column(metric), SIGN[metric]
    if design == "seeds":
        x = seed_means(better, [c])[c].to_numpy(dtype=float)
        y = seed_means(worse, [c])[c].to_numpy(dtype=float)
        if k < 0:
            x, y = y, x
        lo, hi = bootstrap_diff_ci(x, y, confidence=confidence)
        est = float(x.mean() - y.mean()) if len(x) and len(y) else math.nan
        return {"estimate": est, "ci_low": lo, "ci_high": hi,
                "bound": bounded(better, worse, metric, bound_share), "seeds": min(len(x), len(y))}
    maps = _common(better, worse)[1]
    x, y = cell_means(better, c, maps=maps), cell_means(worse, c, maps=maps)
    est, lo, hi = crossed_ci(k * x, k * y, paired=False, confidence=confidence)
    ok = x.shape[0] > 1 and y.shape[0] > 1
    s_lo, s_hi = (bootstrap_diff_ci(k * np.nanmean(x, axis=1), k * np.nanmean(y, axis=1), confidence=confidence)
                  if ok else (math.nan,) * 2)
    return {"estimate": est, "ci_low": lo, "ci_high": hi, "seeds_low": s_lo, "seeds_high": s_hi,
            "seeds": min(x.shape[0], y.shape[0]), "maps": len(maps)}


def judge_improvement(low: float, high: float, margin: float, *, one_partly: bool = False) -> str:
    """An improvement claim of size `margin` (effect oriented so that positive is better):
    reproduced when low ≥ margin; smaller than claimed when 0 < low and high < margin;
    size unresolved when 0 < low < margin ≤ high (both "partly" when `one_partly`, version 1's
    word: real, size not established); not reproduced when low ≤ 0 and high < margin;
    inconclusive when low ≤ 0 and high ≥ margin, or without an interval."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return "inconclusive"
    if low >= margin:
        return "reproduced"
    if low > 0:
        return "partly" if one_partly else "smaller than claimed" if high < margin else "size unresolved"
    return "not reproduced" if high < margin else "inconclusive"
