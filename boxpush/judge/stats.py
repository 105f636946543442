"""Statistics of the companion: the seed is the unit of replication.

Every interval is a 95% percentile bootstrap over seeds (`scipy.stats.bootstrap`, 10,000
resamples, a fixed generator: the same data give the same interval). A seed is one trained
team; what it does on several maps and in several test rounds is averaged within the seed
first (`seed_means`: rounds within a map, then maps within the seed), so a family of 24
maps tested 5 times per seed still gives one number per seed, not 120 pseudo-replicates.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import lru_cache

import numpy as np
import pandas as pd

CONFIDENCE = 0.95
N_RESAMPLES = 10_000


def bootstrap_ci(values, statistic: Callable = np.mean, *, confidence: float = CONFIDENCE,
                 n_resamples: int = N_RESAMPLES, seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of `statistic` over `values` (one value per seed).

    Parameters
    ----------
    values : array_like, shape (n,)
        One number per seed; NaNs are dropped.
    statistic : callable
        Vectorised statistic taking ``axis=`` (default the mean).
    confidence : float
        Coverage of the interval.
    n_resamples : int
        Bootstrap resamples.
    seed : int
        Seed of the resampling generator (the same data give the same interval).

    Returns
    -------
    (float, float)
        The interval; both ends equal the value when all values are equal, NaN when fewer
        than two values remain.

    Examples
    --------
    >>> lo, hi = bootstrap_ci([1.0, 2.0, 3.0, 4.0])
    >>> lo <= 2.5 <= hi
    True
    """
    from scipy.stats import bootstrap

    x = np.asarray(values, dtype=float).ravel()
    x = x[~np.isnan(x)]
    if len(x) < 2:
        return (math.nan, math.nan)
    if np.ptp(x) == 0:
        v = float(statistic(x))
        return (v, v)
    res = bootstrap((x,), statistic, confidence_level=confidence, n_resamples=n_resamples,
                    method="percentile", rng=np.random.default_rng(seed))
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def bootstrap_diff_ci(a, b, *, confidence: float = CONFIDENCE, n_resamples: int = N_RESAMPLES,
                      seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of mean(a) - mean(b) for two independent sets of seeds."""
    from scipy.stats import bootstrap

    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    if len(a) < 2 or len(b) < 2:
        return (math.nan, math.nan)
    if np.ptp(a) == 0 and np.ptp(b) == 0:
        v = float(a.mean() - b.mean())
        return (v, v)
    res = bootstrap((a, b), lambda x, y, axis=-1: x.mean(axis=axis) - y.mean(axis=axis), paired=False,
                    confidence_level=confidence, n_resamples=n_resamples, method="percentile",
                    rng=np.random.default_rng(seed))
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def mean_band(matrix, *, confidence: float = CONFIDENCE, n_resamples: int = N_RESAMPLES,
              seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over seeds and its bootstrap interval at every x: matrix (n_seeds, n_x) -> three (n_x,).

    Columns where all seeds agree get a zero-width band; with one seed the band is NaN.
    """
    from scipy.stats import bootstrap

    m = np.asarray(matrix, dtype=float)
    mean = m.mean(axis=0)
    if m.shape[0] < 2:
        nan = np.full_like(mean, np.nan)
        return mean, nan, nan.copy()
    flat = np.ptp(m, axis=0) == 0
    lo, hi = mean.copy(), mean.copy()
    if (~flat).any():
        res = bootstrap((m[:, ~flat],), np.mean, axis=0, confidence_level=confidence, n_resamples=n_resamples,
                        method="percentile", rng=np.random.default_rng(seed))
        lo[~flat], hi[~flat] = res.confidence_interval.low, res.confidence_interval.high
    return mean, lo, hi


def per_seed(df: pd.DataFrame, value: str, by: Sequence[str] = ()) -> pd.DataFrame:
    """Mean of `value` per seed (and per the columns `by`): one row per seed, the unit of replication."""
    keys = [*by, "seed"]
    return df.groupby(keys, sort=True, observed=True)[value].mean().reset_index()


def binned_rounds(train: pd.DataFrame, value: str, bins: int = 100) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Training rounds in `bins` equal blocks: block centres (n_bins,), seeds (n_seeds,),
    and the per-seed mean of `value` in each block (n_seeds, n_bins)."""
    rounds = int(train["round"].max()) + 1
    bins = max(1, min(bins, rounds))
    edges = np.linspace(0, rounds, bins + 1)
    block = np.clip(np.searchsorted(edges, train["round"].to_numpy(), side="right") - 1, 0, bins - 1)
    table = (train.assign(block=block).groupby(["seed", "block"])[value].mean().astype(float)
             .unstack("block").reindex(columns=range(bins)))
    centres = (edges[:-1] + edges[1:]) / 2 - 0.5
    return centres, table.index.to_numpy(), table.to_numpy()


def density(values, lo: float, hi: float, grid: np.ndarray | None = None, *, bandwidth: float | None = None
            ) -> tuple[np.ndarray, np.ndarray]:
    """Gaussian kernel density of values bounded to [lo, hi], reflected at both bounds.

    Steps per round pile up at the step limit (a failed round), where a plain kernel estimate
    would leak half its mass past 5,000; reflection keeps it inside. The bandwidth is
    Scott's rule, or (hi - lo)/50 when the values do not vary. Returns (grid, density).
    """
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    grid = np.linspace(lo, hi, 401) if grid is None else np.asarray(grid, dtype=float)
    if len(x) == 0:
        return grid, np.zeros_like(grid)
    sd = x.std(ddof=1) if len(x) > 1 else 0.0
    h = bandwidth or (1.06 * sd * len(x) ** -0.2 if sd > 0 else (hi - lo) / 50)
    h = max(h, (hi - lo) / 500)
    pts = np.concatenate([x, 2 * lo - x, 2 * hi - x])
    z = (grid[:, None] - pts[None, :]) / h
    f = np.exp(-0.5 * z**2).sum(axis=1) / (len(x) * h * math.sqrt(2 * math.pi))
    return grid, f


def relative_drop(before: pd.DataFrame, after: pd.DataFrame, value: str = "steps") -> np.ndarray:
    """Per seed, (mean before - mean after) / mean before of `value`; seeds present in both."""
    b = per_seed(before, value).set_index("seed")[value]
    a = per_seed(after, value).set_index("seed")[value]
    common = b.index.intersection(a.index)
    return ((b[common] - a[common]) / b[common]).to_numpy(dtype=float)


def training_drop(train: pd.DataFrame, share: float = 0.1) -> np.ndarray:
    """Per seed, the relative drop in mean steps from the first to the last `share` of training rounds."""
    rounds = int(train["round"].max()) + 1
    k = max(1, int(round(share * rounds)))
    first = train[train["round"] < k]
    last = train[train["round"] >= rounds - k]
    return relative_drop(first, last)



def seed_means(df: pd.DataFrame, values: Sequence[str], by: Sequence[str] = ()) -> pd.DataFrame:
    """One row per seed (and per the columns `by`) with the mean of each of `values`:
    first over the rounds of each map (column ``map``, if present), then over the maps.

    Averaging per map first weighs every map equally whatever its number of rounds.
    """
    values, by = list(values), list(by)
    inner = [*by, "seed"] + (["map"] if "map" in df.columns else [])
    per_map = df.groupby(inner, sort=True, observed=True)[values].mean(numeric_only=False).astype(float)
    return per_map.groupby(level=[*by, "seed"], sort=True, observed=True).mean().reset_index()


def summarise(df: pd.DataFrame, values: Sequence[str], by: Sequence[str] = (), *,
              confidence: float = CONFIDENCE) -> pd.DataFrame:
    """Per group of `by`: for each of `values`, the mean over seeds of `seed_means` and its
    bootstrap interval (columns ``<value>``, ``<value>_low``, ``<value>_high``, and ``seeds``)."""
    per = seed_means(df, values, by)
    rows = []
    groups = per.groupby(list(by), sort=True, observed=True) if by else [((), per)]
    for key, g in groups:
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(by, key)) | {"seeds": len(g)}
        for v in values:
            x = g[v].to_numpy(dtype=float)
            lo, hi = bootstrap_ci(x, confidence=confidence)
            row |= {v: float(np.nanmean(x)) if len(x) else math.nan, f"{v}_low": lo, f"{v}_high": hi}
        rows.append(row)
    return pd.DataFrame(rows)


def cell_means(test: pd.DataFrame, column: str, seeds=None, maps=None) -> np.ndarray:
    """The seeds × maps matrix of the mean of `column` over each (seed, map)'s test rounds
    (NaN where a seed has no round on a map); rows and columns in the order of `seeds` and
    `maps` (default: sorted)."""
    means = test.groupby(["seed", "map"])[column].mean().unstack("map")
    seeds = sorted(means.index) if seeds is None else list(seeds)
    maps = sorted(means.columns) if maps is None else list(maps)
    return means.reindex(index=seeds, columns=maps).to_numpy(dtype=float)


def _weights(rng: np.random.Generator, n: int, draws: int) -> np.ndarray:
    """How often each of n items is drawn in each of `draws` resamples of n with replacement."""
    return rng.multinomial(n, np.full(n, 1.0 / n), size=draws).astype(float)


@lru_cache(maxsize=16)
def _crossed_weights(counts: tuple[int, ...], n_resamples: int, seed: int) -> tuple[np.ndarray, ...]:
    """The resample weights `crossed_ci` draws, in its order, for `counts` items each (maps,
    seeds, and the seeds of an unpaired second sample), from a generator seeded with `seed`:
    the same draws every call, so they are drawn once per process (read-only)."""
    rng = np.random.default_rng(seed)
    out = tuple(_weights(rng, n, n_resamples) for n in counts)
    for a in out:
        a.setflags(write=False)
    return out


def _weighted_means(x: np.ndarray, w: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Per resample, the mean of the present cells of x (S, M) with seed weights w (B, S) and
    map weights v (B, M)."""
    present = ~np.isnan(x)
    num = np.einsum("bs,sm,bm->b", w, np.where(present, x, 0.0), v)
    den = np.einsum("bs,sm,bm->b", w, present.astype(float), v)
    with np.errstate(invalid="ignore", divide="ignore"):
        return num / den


def crossed_ci(x, y=None, *, paired: bool = True, confidence: float = CONFIDENCE,
               n_resamples: int = N_RESAMPLES, seed: int = 0) -> tuple[float, float, float]:
    """Estimate and percentile bootstrap interval over seeds × maps.

    Parameters
    ----------
    x : array_like, shape (S, M)
        Per-(seed, map) means (`cell_means`); NaN marks a missing cell.
    y : array_like, optional
        None: the interval of the mean of x. Paired (`paired=True`, same shape as x): of the
        mean of x − y per cell, both sharing each resample's seeds and maps (trained vs zero
        tables; a remedy vs the baseline training). Unpaired (shape (S2, M)): of mean(x) −
        mean(y), seeds resampled separately for each, maps jointly (two learners trained
        independently, tested on the same maps).
    confidence, n_resamples, seed
        Coverage, resamples, the resampling generator's seed (same data, same interval).

    Returns
    -------
    (estimate, low, high); NaN when fewer than two seeds or no map remain.

    Examples
    --------
    >>> est, lo, hi = crossed_ci([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    >>> round(est, 2), lo <= est <= hi
    (3.5, True)
    """
    x = np.asarray(x, dtype=float)
    if y is not None and paired:
        y = np.asarray(y, dtype=float)
        if y.shape != x.shape:
            raise ValueError(f"paired cells differ in shape: {x.shape} and {y.shape}")
        x, y = x - y, None
    if x.ndim != 2 or x.shape[0] < 2 or x.shape[1] < 1 or np.isnan(x).all():
        return (math.nan, math.nan, math.nan)
    s, m = x.shape
    paired_only = y is None or np.ndim(y) != 2
    v, w, *y_weights = _crossed_weights((m, s) if paired_only else (m, s, np.shape(y)[0]), n_resamples, seed)
    ones_s, ones_m = np.ones((1, s)), np.ones((1, m))
    estimate = float(_weighted_means(x, ones_s, ones_m)[0])
    stats = _weighted_means(x, w, v)
    if y is not None:
        y = np.asarray(y, dtype=float)
        if y.ndim != 2 or y.shape[1] != m or y.shape[0] < 2 or np.isnan(y).all():
            return (math.nan, math.nan, math.nan)
        estimate -= float(_weighted_means(y, np.ones((1, y.shape[0])), ones_m)[0])
        stats = stats - _weighted_means(y, y_weights[0], v)
    stats = stats[np.isfinite(stats)]
    alpha = (1 - confidence) / 2
    low, high = np.quantile(stats, [alpha, 1 - alpha])
    return (estimate, float(low), float(high))
