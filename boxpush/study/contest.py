"""The contest of the learners and the SQKF verdict (notebook 09; docs/decisions.md, "The
contest and the SQKF verdict (pre-registered)").

* `sqkf_plan` / `run_sqkf`: SQKF (Wang & de Silva 2010, `learners.sqkf`) at its documented
  defaults, trained 10 seeds x 10,000 rounds and tested on the held-out family with the
  confirmatory protocol (`confirmatory.PROTOCOL`, `confirmatory.ROUNDS_PER_MAP`, learning on
  and off), cached like every other result.
* `sqkf_verdict`: the claim "SQKF performs better than single-agent Q and Team Q" judged as
  version 2 judges C3 (`verdict_v2.judge_claim("single better")`, margin `BETTER_MARGIN`),
  against the confirmatory study's single-agent Q and Team Q under R1 and R2.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..config import Config
from ..io.cache import ResultCache, default_cache
from ..io.tablestore import TableStore
from . import confirmatory
from .maps import HELDOUT
from .multiverse import TestUnit, run_plan, unit_schema
from .sweep import Job

SQKF = "sqkf"
"""The label of SQKF's training at its defaults."""
AGAINST = ("single", "R1", "R2")
"""The confirmatory trainings SQKF is compared with (the primary comparisons)."""


def sqkf_job(scale: str = "paper") -> Job:
    """SQKF at its defaults, with the confirmatory study's seeds and rounds at `scale`."""
    s = confirmatory.SCALES[scale]
    return Job("sqkf", s["seeds"], s["rounds"], (), label=SQKF)


def sqkf_plan(scale: str = "paper", family: str = HELDOUT) -> tuple[list[Job], list[TestUnit]]:
    """SQKF's training and its test units on `family`, learning on and off, as the
    confirmatory study tests its trainings."""
    s = confirmatory.SCALES[scale]
    job = sqkf_job(scale)
    units = [TestUnit(job, True, family, confirmatory.PROTOCOL, learn, s["rounds_per_map"], s["maps"])
             for learn in (True, False)]
    return [job], units


def run_sqkf(scale: str = "paper", family: str = HELDOUT, *, base: Config | None = None,
             store: TableStore | None = None, cache: ResultCache | str | None = None, workers: int | None = None,
             scheduler: str | None = None, on_done=None, progress=None) -> pd.DataFrame:
    """SQKF's test log on `family` (``decision`` = "sqkf"), computing what is missing."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    jobs, units = sqkf_plan(scale, family)
    return run_plan(jobs, units, base=base, store=store, cache=cache, workers=workers, scheduler=scheduler,
                    on_done=on_done, progress=progress)


def missing(scale: str = "paper", family: str = HELDOUT, *, base: Config | None = None,
            cache: ResultCache | str | None = None) -> list[TestUnit]:
    """SQKF's test units on `family` not (validly) in the results cache."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    base = base or Config()
    return [u for u in sqkf_plan(scale, family)[1] if not cache.is_valid(u.key(base), unit_schema(u))]


def sqkf_verdict(held: pd.DataFrame, sqkf: pd.DataFrame, max_steps: int, metrics=("steps", "success"),
                 against=AGAINST) -> pd.DataFrame:
    """The SQKF claim against each of `against` (trainings of the confirmatory log `held`),
    with learning on and off: one row per (against, learn, metric) with the effect (SQKF
    minus the other, positive = SQKF better), its seeds x maps interval, the margin and the
    version-2 outcome (`verdict_v2.judge_claim("single better")`)."""
    from .verdict import normalise
    from .verdict_v2 import judge_claim

    held, sqkf = normalise(held, max_steps), normalise(sqkf, max_steps)
    rows = []
    for learn in (True, False):
        mine = sqkf[(sqkf["learn"] == learn) & sqkf["after"]]
        for other in against:
            theirs = held[(held["decision"] == other) & (held["learn"] == learn) & held["after"]]
            if not len(mine) or not len(theirs):
                continue
            for metric in metrics:
                r = judge_claim("single better", {"single after": mine, "team after": theirs}, metric)
                rows.append({"claim": "SQKF better", "against": other, "learn": learn, **r})
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- the tuning budget

CONTEST_SEED = 20261219
"""The seed of every tuning trial's draw: `SeedSequence([CONTEST_SEED, learner, trial])`."""
LEARNERS = ("single", "team", "distributed", "hysteretic", "lenient", "sqkf")
"""The learners of the contest, in the order of their draws."""
TRIALS = {"paper": 16, "quick": 2}
"""Random-search trials per learner (besides its default setting, trial 0)."""
TUNE_SCALES = {"paper": {"seeds": (100, 101, 102, 103), "rounds": 1_000, "rounds_per_map": 2, "maps": None},
               "quick": {"seeds": (100, 101), "rounds": 6, "rounds_per_map": 1, "maps": (0, 1)}}
"""Per scale: each trial's training seeds and rounds, and its validation rounds per seed and
map on the validation family (None: all 20 maps)."""

_TAU = {"tau": ("log", 0.1, 10.0), "1 - tau_decay": ("log", 1e-4, 1e-2), "tau_min": ("log", 1e-3, 0.1)}
_GLIE = {"glie_c": ("uniform", 0.1, 1.0), "glie_exponent": ("log", 1 / 6, 1.0)}
_RATE = {"epsilon": ("uniform", 0.1, 0.9)}
SPACES: dict[str, dict[str, tuple]] = {
    "single": {**_RATE, **_TAU},
    "team": {**_RATE, **_GLIE, "team_exploration": ("choice", "robot", "team")},
    "distributed": {**_GLIE, "distributed_q0": ("uniform", -1.0, 1.0)},
    "hysteretic": {"hysteretic_increase": ("uniform", 0.1, 0.9), "decrease / increase": ("log", 0.01, 1.0), **_TAU},
    "lenient": {"lenient_alpha": ("uniform", 0.1, 0.9), "lenient_max_temp": ("log", 0.5, 100.0),
                "min_temp / max_temp": ("log", 1e-3, 0.5), "1 - lenient_temp_decay": ("log", 1e-4, 0.05),
                "lenient_theta": ("log", 0.1, 100.0), "lenient_selection": ("log", 0.01, 10.0)},
    "sqkf": {**_RATE, **_TAU, "sqkf_process_var": ("log", 0.005, 0.5),
             "sqkf_observe": ("choice", "previous", "all", "none")},
}
"""Each learner's search space, as registered (docs/decisions.md): a dimension is
``("uniform", lo, hi)``, ``("log", lo, hi)`` (log-uniform) or ``("choice", value, ...)``; a
name with " / " or "1 - " is a derived dimension (`settings` turns it into the fields)."""


def _draw(rng, spec: tuple):
    kind, *args = spec
    if kind == "choice":
        return args[int(rng.integers(len(args)))]
    lo, hi = args
    x = np.exp(rng.uniform(np.log(lo), np.log(hi))) if kind == "log" else rng.uniform(lo, hi)
    return float(f"{x:.4g}")  # four significant digits: a setting one can read and type


def settings(learner: str, trial: int) -> dict:
    """The Config fields and learner parameters of `learner`'s tuning trial `trial` (0: its
    defaults, {}), drawn from `SeedSequence([CONTEST_SEED, learner index, trial])`."""
    if learner not in SPACES:
        raise ValueError(f"learner {learner!r} is not in the contest: choose one of {list(SPACES)}")
    if trial == 0:
        return {}
    rng = np.random.default_rng(np.random.SeedSequence([CONTEST_SEED, LEARNERS.index(learner), trial]))
    raw = {name: _draw(rng, spec) for name, spec in SPACES[learner].items()}
    out = {}
    for name, v in raw.items():
        if name == "1 - tau_decay":
            out["tau_decay"] = float(f"{1 - v:.6g}")
        elif name == "1 - lenient_temp_decay":
            out["lenient_temp_decay"] = float(f"{1 - v:.6g}")
        elif name == "decrease / increase":
            out["hysteretic_decrease"] = float(f"{v * raw['hysteretic_increase']:.4g}")
        elif name == "min_temp / max_temp":
            out["lenient_min_temp"] = float(f"{v * raw['lenient_max_temp']:.4g}")
        else:
            out[name] = v
    if "tau_min" in out:
        out["tau_min"] = min(out["tau_min"], out["tau"])
    return out


def overrides(setting: dict) -> tuple[tuple[str, object], ...]:
    """A setting as a `sweep.Job`'s overrides, sorted by name (a `Config` takes the learners'
    parameters by name too, `config.field_names`)."""
    return tuple(sorted(setting.items()))


def trial_job(learner: str, trial: int, scale: str = "paper") -> Job:
    """The training of one tuning trial (label "LEARNER trial K")."""
    s = TUNE_SCALES[scale]
    return Job(learner, s["seeds"], s["rounds"], overrides(settings(learner, trial)), label=f"{learner} trial {trial}")


def tuning_plan(scale: str = "paper", learners=LEARNERS) -> tuple[list[Job], list[TestUnit]]:
    """Every learner's default (trial 0) and `TRIALS` random trials, each validated on the
    validation family (restart protocol, learning on), trial by trial across learners."""
    from .maps import VALIDATION

    s = TUNE_SCALES[scale]
    jobs = [trial_job(a, k, scale) for k in range(TRIALS[scale] + 1) for a in learners]
    units = [TestUnit(j, True, VALIDATION, confirmatory.PROTOCOL, True, s["rounds_per_map"], s["maps"]) for j in jobs]
    return jobs, units


def run_tuning(scale: str = "paper", *, base: Config | None = None, store: TableStore | None = None,
               cache: ResultCache | str | None = None, workers: int | None = None, scheduler: str | None = None,
               on_done=None, progress=None, learners=LEARNERS) -> pd.DataFrame:
    """The validation log of every tuning trial (``decision`` = "LEARNER trial K"), computing
    what is missing; each trial is cached as it completes."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    jobs, units = tuning_plan(scale, learners)
    return run_plan(jobs, units, base=base, store=store, cache=cache, workers=workers, scheduler=scheduler,
                    on_done=on_done, progress=progress)


def tuning_missing(scale: str = "paper", *, base: Config | None = None,
                   cache: ResultCache | str | None = None) -> list[TestUnit]:
    """The tuning trials' validation units at `scale` not (validly) in the results cache."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    base = base or Config()
    return [u for u in tuning_plan(scale)[1] if not cache.is_valid(u.key(base), unit_schema(u))]


def tuning_table(log: pd.DataFrame) -> pd.DataFrame:
    """Per learner and trial: the validation score (mean success), mean steps, the setting,
    whether it is the learner's best so far (ties: fewer steps, then the earlier trial) and
    the best score so far (the tuning curve)."""
    t = log.groupby("decision", sort=False).agg(success=("success", "mean"), steps=("steps", "mean")).reset_index()
    parts = t["decision"].str.extract(r"^(\w+) trial (\d+)$")
    t = t.assign(learner=parts[0], trial=parts[1].astype(int)).sort_values(["learner", "trial"], kind="stable")
    rows = []
    for learner, g in t.groupby("learner", sort=False):
        best = None
        for r in g.itertuples():
            better = best is None or (r.success, -r.steps) > (best.success, -best.steps)
            best = r if better else best
            rows.append({"learner": learner, "trial": r.trial, "success": r.success, "steps": r.steps,
                         "best so far": best.success, "best trial so far": best.trial,
                         "setting": ", ".join(f"{k}={v}" for k, v in settings(learner, r.trial).items()) or "defaults"})
    return pd.DataFrame(rows)


def tuned(table: pd.DataFrame) -> dict[str, dict]:
    """Each learner's tuned setting: its best trial of `tuning_table` (by score, then steps,
    then the earlier trial), as the dict `settings` gives."""
    last = table.groupby("learner", sort=False).tail(1)
    return {r["learner"]: settings(r["learner"], int(r["best trial so far"])) for _, r in last.iterrows()}


# --------------------------------------------------------------------------- Lenient Q's unlearning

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


def run_lenient_diagnosis(scale: str = "paper", *, cache: ResultCache | str | None = None,
                          probes: dict | None = None) -> pd.DataFrame:
    """`lenient_trace` of every probe of `LENIENT_PROBES` at `scale`, each read from the results
    cache or computed and cached (keyed by its setting, seeds, rounds and chunk: `lenient_key`)."""
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    s = LENIENT_SCALES[scale]
    parts = []
    for label, setting in (probes or LENIENT_PROBES).items():
        key, what, config = lenient_key(setting, scale)
        got = cache.get(key)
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
