"""Lenient Q's unlearning, diagnosed (notebook 09; docs/decisions.md, "Lenient Q's
unlearning"): Lenient Q at its defaults falls from about 30% training success in its first
1,000 rounds to about 1% in its last. Each probe of `LENIENT_PROBES` changes one default aimed
at one suspected cause; `lenient_trace` records what the learner's temperatures and values do
while it trains, `run_lenient_diagnosis` caches every probe's trace, and `lenient_falls` says
whether a probe removes the fall (`FALL_GONE`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..config import Config
from ..io import invariants as inv
from ..io.cache import Frame, ResultCache, Schema, default_cache
from .declaration import Study

LENIENT_PROBES = {
    "defaults": {},
    "never greedy (MinTemp 1e-6)": {"lenient_min_temp": 1e-6},
    "no leniency (theta 1e-6)": {"lenient_theta": 1e-6},
    "Boltzmann at the rewards' scale (omega 0.02)": {"lenient_selection": 0.02},
}
"""The diagnosis's settings (docs/decisions.md, "Lenient Q's unlearning"): Lenient Q's
defaults and one change each, aimed at one suspected cause."""


def lenient_trace(setting: dict | None = None, seeds=(0, 1, 2, 3), rounds: int = 3_000, chunk: int = 100,
                  label: str = "") -> pd.DataFrame:
    """Train Lenient Q with `setting` and, every `chunk` rounds, record the chunk's training
    success and mean steps and, over the (robot, state) rows it has updated (some T(s, a)
    below MaxTemp): the mean temperature T̄(s), the share of rows greedy (T̄(s) < MinTemp) and
    the mean spread max Q − min Q of a row. One row per chunk, all seeds pooled."""
    from ..training import Trainer

    config = Config(algorithm="lenient", sync_rounds=chunk).replace(**(setting or {}))
    params = dict(config.params)
    max_temp = params.get("lenient_max_temp", 50.0)
    min_temp = params.get("lenient_min_temp", 2.0)
    trainer = Trainer("lenient", seeds, rounds, config)
    rows = []

    def on_chunk(t) -> None:
        temp, q = t.learner.arrays["temperature"], t.learner.arrays["q"]
        used = (temp < max_temp).any(axis=-1)  # (B, n, S): rows with an update
        tbar = temp.mean(axis=-1)[used]
        spread = (q.max(axis=-1) - q.min(axis=-1))[used]
        log = t.log[t.log["round"] >= t.rounds_done - chunk]
        rows.append({"training": label, "rounds": t.rounds_done, "success": log["success"].mean(),
                     "steps": log["steps"].mean(), "rows updated": int(used.sum()),
                     "mean T": float(tbar.mean()) if len(tbar) else float("nan"),
                     "share greedy": float((tbar < min_temp).mean()) if len(tbar) else float("nan"),
                     "Q spread": float(spread.mean()) if len(spread) else float("nan")})

    trainer.run(on_chunk=on_chunk)
    return pd.DataFrame(rows)


LENIENT_SCALES = {"paper": {"seeds": (0, 1, 2, 3), "rounds": 3_000, "chunk": 100},
                  "quick": {"seeds": (0,), "rounds": 4, "chunk": 2}}
"""Per scale: the diagnosis's seeds, training rounds and trace interval."""


def lenient_key(setting: dict, scale: str = "paper") -> tuple[str, dict, Config]:
    """The results-cache key of one probe's trace at `scale`, with what it describes and its
    config."""
    from ..io.cache import entry_key

    s = LENIENT_SCALES[scale]
    config = Config(algorithm="lenient", sync_rounds=s["chunk"]).replace(**setting)
    what = {"kind": "lenient-trace", "seeds": list(s["seeds"]), "rounds": s["rounds"], "chunk": s["chunk"]}
    return entry_key(what, config.to_dict()), what, config


TRACE = {"rounds": "int64", "success": "float64", "steps": "float64", "rows updated": "int64", "mean T": "float64",
         "share greedy": "float64", "Q spread": "float64"}
"""The columns of a cached `lenient_trace` and their dtypes."""


def trace_schema(setting: dict, scale: str = "paper") -> Schema:
    """What the cache entry of a probe's trace at `scale` holds: one row per chunk of training,
    ``rounds`` the chunk's end; a share of success, mean steps within the step limit; the
    temperatures, greedy share and spread finite exactly where some row was updated."""
    s = LENIENT_SCALES[scale]
    ends = [min(end, s["rounds"]) for end in range(s["chunk"], s["rounds"] + s["chunk"], s["chunk"])]
    cap = lenient_key(setting, scale)[2].max_steps

    def unmeasured(f):  # no row updated: nothing measured (NaN); else finite
        seen = f["rows updated"].to_numpy() > 0
        measured = np.isfinite(f[["mean T", "share greedy", "Q spread"]].to_numpy())
        return (measured != seen[:, None]).any(axis=1)

    def share(f):
        x = f["share greedy"].to_numpy()
        return ~(np.isnan(x) | ((x >= 0) & (x <= 1)))

    checks = [inv.among("rounds", ends, "the chunks' ends"), inv.once(("rounds",)), inv.in_range("success", 0.0, 1.0),
              inv.in_range("steps", 1, cap), inv.in_range("rows updated", 0, np.inf),
              inv.Check("mean T, share greedy and Q spread finite exactly where rows were updated", unmeasured,
                        reads=("rows updated", "mean T", "share greedy", "Q spread")),
              inv.Check("share greedy in [0, 1]", share, reads=("share greedy",))]
    return {"trace": Frame(TRACE, len(ends), inv.keyed(("rounds",), checks))}


def run_lenient_diagnosis(scale: str = "paper", *, cache: ResultCache | str | None = None,
                          probes: dict | None = None) -> pd.DataFrame:
    """`lenient_trace` of every probe of `LENIENT_PROBES` at `scale`, each read from the results
    cache or computed and cached (keyed by its setting, seeds, rounds and chunk: `lenient_key`)."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    s = LENIENT_SCALES[scale]
    parts = []
    for label, setting in (probes or LENIENT_PROBES).items():
        key, what, config = lenient_key(setting, scale)
        got = cache.get(key, trace_schema(setting, scale))
        if got is None:
            frame = lenient_trace(setting, s["seeds"], s["rounds"], s["chunk"]).drop(columns="training")
            cache.put(key, {"trace": frame}, what, config.to_dict())
        else:
            frame = got["trace"]
        parts.append(frame.assign(training=label))
    return pd.concat(parts, ignore_index=True)


FALL_GONE = 0.05
"""A probe removes the fall when its success over the last 1,000 traced rounds is at most
this much below its success over the first 1,000 (written after the defaults' trace, before
any probe's)."""


def lenient_falls(trace: pd.DataFrame, window: int = 1_000) -> pd.DataFrame:
    """Per probe of a `run_lenient_diagnosis` trace: success over the first and the last
    `window` rounds, the fall between them, and whether the fall is gone (`FALL_GONE`)."""
    rows = []
    for label, g in trace.groupby("training", sort=False):
        first = g.loc[g["rounds"] <= window, "success"].mean()
        last = g.loc[g["rounds"] > g["rounds"].max() - window, "success"].mean()
        rows.append({"probe": label, "success, first rounds": first, "success, last rounds": last,
                     "fall": first - last, "fall gone": bool(first - last <= FALL_GONE),
                     "share greedy at the end": g["share greedy"].iloc[-1], "mean T at the end": g["mean T"].iloc[-1]})
    return pd.DataFrame(rows)


def _missing(scale: str, cache: ResultCache) -> list[str]:
    return [f"Lenient Q's diagnosis trace {label!r}" for label, setting in LENIENT_PROBES.items()
            if not cache.is_valid(lenient_key(setting, scale)[0], trace_schema(setting, scale))]


def _plans(scale: str, base: Config | None = None, cache: ResultCache | None = None) -> dict:
    """The diagnosis's trainings (one per probe, labelled by it), for the scale-out model."""
    from .sweep import Job

    s = LENIENT_SCALES[scale]
    jobs = [Job("lenient", s["seeds"], s["rounds"], tuple(sorted(setting.items())), label=label)
            for label, setting in LENIENT_PROBES.items()]
    return {"Lenient Q's diagnosis": (jobs, [])}


DIAGNOSIS = Study("Lenient Q's diagnosis", LENIENT_SCALES, run_lenient_diagnosis, _missing, _plans,
                  run_lenient_diagnosis, rule="in process")
"""Lenient Q's diagnosis: four traces, in this process."""
