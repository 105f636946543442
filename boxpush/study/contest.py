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
from ..engine import RESULTS_VERSION
from ..io.cache import ResultCache, default_cache
from ..io.tablestore import TableStore
from . import confirmatory
from .declaration import Study
from .maps import HELDOUT
from .multiverse import TestUnit, run_plan, unit_schema
from .sweep import Job

SQKF = "sqkf"
"""The label of SQKF's training at its defaults."""
AGAINST = ("single", "R1", "R2")
"""The confirmatory trainings SQKF is compared with (the primary comparisons)."""


def _cache(cache: ResultCache | str | None, scale: str) -> ResultCache:
    """The results cache given (a folder or a cache), else `scale`'s default."""
    return cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))


def _uncached(units, base: Config | None, cache: ResultCache) -> list[TestUnit]:
    """The test units not (validly) in `cache`."""
    base = base or Config()
    return [u for u in units if not cache.is_valid(u.key(base), unit_schema(u, base))]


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
    return run_plan(*sqkf_plan(scale, family), base=base, store=store, cache=_cache(cache, scale), workers=workers,
                    scheduler=scheduler, on_done=on_done, progress=progress)


def missing(scale: str = "paper", family: str = HELDOUT, *, base: Config | None = None,
            cache: ResultCache | str | None = None) -> list[TestUnit]:
    """SQKF's test units on `family` not (validly) in the results cache."""
    return _uncached(sqkf_plan(scale, family)[1], base, _cache(cache, scale))


def sqkf_verdict(held: pd.DataFrame, sqkf: pd.DataFrame, max_steps: int, metrics=("steps", "success"),
                 against=AGAINST) -> pd.DataFrame:
    """The SQKF claim against each of `against` (trainings of the confirmatory log `held`),
    under each test mode both logs hold (`judge.tables.TEST_MODES`): one row per (against,
    test, metric) with the effect (SQKF minus the other, positive = SQKF better), its seeds x
    maps interval, the margin and the version-2 outcome (`verdict_v2.judge_claim("single better")`)."""
    from ..judge.effects import normalise
    from ..judge.tables import TEST_MODES, in_mode
    from ..judge.verdict_v2 import judge_claim

    held, sqkf = normalise(held, max_steps), normalise(sqkf, max_steps)
    rows = []
    for mode, (_, learn) in TEST_MODES.items():
        mine = in_mode(sqkf, mode)
        mine = mine[mine["after"]]
        theirs_all = in_mode(held, mode)
        for other in against:
            theirs = theirs_all[(theirs_all["decision"] == other) & theirs_all["after"]]
            if not len(mine) or not len(theirs):
                continue
            for metric in metrics:
                r = judge_claim("single better", {"single after": mine, "team after": theirs}, metric)
                rows.append({"claim": "SQKF better", "against": other, "learn": learn, "test": mode, **r})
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
    parameters by name too, `learners.registry.field_names`)."""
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
    return run_plan(*tuning_plan(scale, learners), base=base, store=store, cache=_cache(cache, scale),
                    workers=workers, scheduler=scheduler, on_done=on_done, progress=progress)


def tuning_missing(scale: str = "paper", *, base: Config | None = None,
                   cache: ResultCache | str | None = None) -> list[TestUnit]:
    """The tuning trials' validation units at `scale` not (validly) in the results cache."""
    return _uncached(tuning_plan(scale)[1], base, _cache(cache, scale))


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




# --------------------------------------------------------------------------- the contest

TUNED_BY_VERSION: dict[int, dict[str, dict]] = {
    1: {
        "single": {"epsilon": 0.4315, "tau": 2.752, "tau_decay": 0.998771, "tau_min": 0.06453},
        "team": {"epsilon": 0.814, "glie_c": 0.9936, "glie_exponent": 0.2094, "team_exploration": "robot"},
        "distributed": {"distributed_q0": -0.3899, "glie_c": 0.7334, "glie_exponent": 0.2361},
        "hysteretic": {"hysteretic_decrease": 0.3634, "hysteretic_increase": 0.7354, "tau": 0.3941,
                       "tau_decay": 0.99967, "tau_min": 0.0204},
        "lenient": {"lenient_alpha": 0.8267, "lenient_max_temp": 3.696, "lenient_min_temp": 0.0209,
                    "lenient_selection": 0.09912, "lenient_temp_decay": 0.998788, "lenient_theta": 0.2815},
        "sqkf": {"epsilon": 0.3908, "sqkf_observe": "none", "sqkf_process_var": 0.4521, "tau": 3.94,
                 "tau_decay": 0.999056, "tau_min": 0.02516},
    },
}
"""Per results version, each learner's tuned setting at paper scale, as
`tuned(tuning_table(run_tuning("paper")))` gives it from that version's cached tuning trials
(a test checks the two agree). The tuning is a procedure, so each version's contest trains
at the settings its own tuning chose: under version 2, Team Q's best trial is its defaults
(trial 0; empty overrides, so its contest training is the confirmatory study's R2), and
single-agent Q's and Lenient Q's best trials are others than version 1's; the other three
are version 1's. Written down so the contest's plan does not depend on what the cache
holds; the quick scale uses it too."""
TUNED_BY_VERSION[2] = {**TUNED_BY_VERSION[1],  # version 2's tuning kept the other three learners' best trials
                       "single": {"epsilon": 0.2705, "tau": 0.7315, "tau_decay": 0.998606, "tau_min": 0.08369},
                       "team": {},
                       "lenient": {"lenient_alpha": 0.7647, "lenient_max_temp": 7.751, "lenient_min_temp": 3.711,
                                   "lenient_selection": 0.04487, "lenient_temp_decay": 0.995668,
                                   "lenient_theta": 0.1896}}
TUNED: dict[str, dict] = TUNED_BY_VERSION[RESULTS_VERSION]
"""The tuned settings of the results version this process computes (`TUNED_BY_VERSION`)."""

CONTEST_FAMILIES = {"paper": (HELDOUT, "fig6", "ladder", "random11", "obstacles"), "quick": (HELDOUT, "random11")}
"""Per scale, the families the contest tests on: the held-out family (the verdict's headline)
first, then the exploratory ones (`maps.FAMILY_NAMES`)."""


def tuned_label(learner: str) -> str:
    """The label of `learner`'s contest training ("tuned LEARNER")."""
    return f"tuned {learner}"


def contest_job(learner: str, scale: str = "paper") -> Job:
    """`learner` at its tuned setting (`TUNED`), trained with the confirmatory study's seeds
    and rounds at `scale` (paper: 10 seeds x 10,000 rounds)."""
    if learner not in TUNED:
        raise ValueError(f"learner {learner!r} is not in the contest: choose one of {list(TUNED)}")
    s = confirmatory.SCALES[scale]
    return Job(learner, s["seeds"], s["rounds"], overrides(TUNED[learner]), label=tuned_label(learner))


def contest_plan(scale: str = "paper", learners=LEARNERS, families=None) -> tuple[list[Job], list[TestUnit]]:
    """The contest's trainings and test units: every tuned learner tested on each family of
    `CONTEST_FAMILIES` (held-out first) with the confirmatory protocol, learning on and off."""
    s = confirmatory.SCALES[scale]
    jobs = [contest_job(a, scale) for a in learners]
    units = [TestUnit(j, True, fam, confirmatory.PROTOCOL, learn, s["rounds_per_map"], s["maps"])
             for fam in (families or CONTEST_FAMILIES[scale]) for j in jobs for learn in (True, False)]
    return jobs, units


def run_contest(scale: str = "paper", *, families=None, base: Config | None = None, store: TableStore | None = None,
                cache: ResultCache | str | None = None, workers: int | None = None, scheduler: str | None = None,
                on_done=None, progress=None, learners=LEARNERS) -> pd.DataFrame:
    """The contest's test log (``decision`` = "tuned LEARNER", ``family`` per family), computing
    what is missing; every training and test unit is cached as it completes."""
    return run_plan(*contest_plan(scale, learners, families), base=base, store=store, cache=_cache(cache, scale),
                    workers=workers, scheduler=scheduler, on_done=on_done, progress=progress)


def contest_missing(scale: str = "paper", *, base: Config | None = None,
                    cache: ResultCache | str | None = None) -> list[TestUnit]:
    """The contest's test units at `scale` not (validly) in the results cache."""
    return _uncached(contest_plan(scale)[1], base, _cache(cache, scale))


def learner_memory(learner: str, setting: dict | None = None, n_robots: int = 3) -> float:
    """MB of everything one team of `learner` at `setting` learns and keeps (the arrays of its
    learner for one world: tables, visits, temperatures, filters), measured, not modelled:
    SQKF's depends on what a robot observes (`sqkf_observe`)."""
    from ..training import Trainer

    config = Config(algorithm=learner, n_robots=n_robots).replace(**(setting or {}))
    arrays = Trainer(learner, (0,), 1, config).learner.arrays
    return sum(v.nbytes for v in arrays.values()) / 2**20


def contest_table(log: pd.DataFrame) -> pd.DataFrame:
    """Per learner, family and test mode (``test``, `judge.tables.TEST_MODES`; ``learn`` beside it) of a
    `run_contest` log: success and
    steps per test round, each the mean over the (seed, map) cells with its 95% interval over
    seeds x maps (`verdict_v2.summarise_crossed`), and the learner's memory per team
    (`learner_memory` at its tuned setting). Learners in `LEARNERS` order, the held-out family
    first."""
    from ..judge.tables import TEST_MODES, with_mode
    from ..judge.verdict_v2 import summarise_crossed

    log = with_mode(log).assign(learner=log["decision"].str.removeprefix("tuned "),
                                steps=log["steps"].astype(float), success=log["success"].astype(float))
    out = summarise_crossed(log, ("success", "steps"), by=("learner", "family", "test"))
    learns = {mode: learn for mode, (_, learn) in TEST_MODES.items()}
    out.insert(out.columns.get_loc("test") + 1, "learn", out["test"].map(learns))
    memory = {a: learner_memory(a, TUNED.get(a)) for a in out["learner"].unique()}
    families = [f for f in CONTEST_FAMILIES["paper"] if f in set(out["family"])]
    families += sorted(set(out["family"]) - set(families))
    order = {a: i for i, a in enumerate(LEARNERS)}
    out = out.assign(**{"MB per team": out["learner"].map(memory),
                        "_l": out["learner"].map(lambda a: order.get(a, len(order))),
                        "_f": out["family"].map(families.index), "_t": out["test"].map(list(TEST_MODES).index)})
    return out.sort_values(["_f", "_l", "_t"], kind="stable").drop(columns=["_l", "_f", "_t"]).reset_index(drop=True)


def best_learner(log: pd.DataFrame, max_steps: int, family: str = HELDOUT, test: str = "learning on") -> pd.DataFrame:
    """The contest's answer on `family` (rule written before the contest's results): the learner
    with the highest mean success over its (seed, map) cells, and its unpaired success effect
    against every other learner (best minus other, 95% interval over seeds x maps,
    `judge.effects.unpaired_effect`); it is *ahead of* a learner when the interval lies above 0,
    *tied with* it otherwise. On the test rounds of one test mode, `test` (`judge.tables.TEST_MODES`)."""
    from ..judge.effects import normalise, unpaired_effect
    from ..judge.stats import cell_means
    from ..judge.tables import in_mode

    d = normalise(in_mode(log[log["family"] == family], test), max_steps)
    parts = {a.removeprefix("tuned "): g for a, g in d.groupby("decision", sort=False)}
    means = {a: float(np.nanmean(cell_means(g, "success_frac"))) for a, g in parts.items()}
    best = max(means, key=lambda a: (means[a], -LEARNERS.index(a) if a in LEARNERS else 0))
    rows = []
    for other, g in parts.items():
        if other == best:
            continue
        e = unpaired_effect(parts[best], g, "success")
        rows.append({"best": best, "against": other, "estimate": e["estimate"], "ci_low": e["ci_low"],
                     "ci_high": e["ci_high"], "ahead": bool(e["ci_low"] > 0)})
    return pd.DataFrame(rows)


def _describe(prefix: str, units) -> list[str]:
    from .multiverse import describe_piece

    return [f"{prefix} {describe_piece(('test', u))} unit" for u in units]


SQKF_VERDICT = Study("SQKF verdict", confirmatory.SCALES, run_sqkf,
                     lambda scale, cache: _describe("the SQKF verdict's", missing(scale, cache=cache)),
                     lambda scale, base=None, cache=None: {"SQKF verdict": sqkf_plan(scale)}, run_sqkf, what="SQKF")
"""SQKF at its defaults on the held-out family, for its verdict."""

TUNING = Study("tuning", TUNE_SCALES, run_tuning,
               lambda scale, cache: [f"the contest's tuning trial {u.job.label!r}"
                                     for u in tuning_missing(scale, cache=cache)],
               lambda scale, base=None, cache=None: {"tuning": tuning_plan(scale)}, run_tuning, what="tuning")
"""The tuning trials of every learner on the validation family."""

CONTEST = Study("contest", confirmatory.SCALES, run_contest,
                lambda scale, cache: _describe("the contest's", contest_missing(scale, cache=cache)),
                lambda scale, base=None, cache=None: {"contest": contest_plan(scale)}, run_contest, what="contest")
"""The contest of the tuned learners on every family."""
