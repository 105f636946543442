"""The dynamic world's sentence for the README's answer, from the results cache: a fragment
function in the style of `boxpush.study.answer`'s (its numbers written once by
`numbers.percent` and `numbers.interval`, its outcome words the registered rules' own).

Not yet in `answer.FRAGMENTS`: the answer refuses while any result it quotes is missing, and
the dynamic world's paper-scale results are not in the committed cache yet. Once they are,
the README gains ``<!--answer:dynamic-->`` and `answer.FRAGMENTS` the entry
``"dynamic": lambda res: readme_dynamic(load())`` (or `Results` a field for it).
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from ..config import Config
from ..io.cache import ResultCache, default_cache
from . import dynamic
from .numbers import MissingResults, interval, percent

QUOTED = 1 / 100
"""The rate the sentence quotes: the fastest registered, mean obstacle lifetime 100 pushes."""


@dataclass(frozen=True)
class DynamicResults:
    """What the sentence quotes: the study's success levels (`judge.dynamic.levels_table`), its C3
    per reading and rate (`judge.dynamic.c3_table`) and the six predictions' outcomes."""

    levels: pd.DataFrame
    c3: pd.DataFrame
    predictions: pd.DataFrame

    def success(self, learner: str, rate: float, after: bool = True) -> pd.Series:
        """The level row of `learner` trained and tested at `rate` (zero tables unless `after`)."""
        t = self.levels
        return t[(t["learner"] == learner) & ((t["trained"] - rate).abs() < 1e-12)
                 & ((t["tested"] - rate).abs() < 1e-12) & (t["after"] == after)].iloc[0]


def load(scale: str = "paper", cache: ResultCache | str | None = None) -> DynamicResults:
    """The dynamic world's results from the cache; `numbers.MissingResults` naming the first gap
    when one is missing. Computes nothing."""
    from ..judge import dynamic as judged

    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    gaps = dynamic.missing(scale, cache=cache)
    if gaps:
        raise MissingResults(f"{len(gaps)} dynamic-world unit(s) are not in {cache.folder}, e.g. the "
                             f"{gaps[0].job.label!r} unit")
    log = dynamic.run(scale, cache=cache, workers=0)
    max_steps = dynamic.training_job("single", 0.0, scale).config(Config()).max_steps
    best = tuple(dynamic.tuned(a) for a in dynamic.best_two(scale, cache))
    normal = judged.normalise(log, max_steps)
    return DynamicResults(levels=judged.levels_table(log), c3=judged.c3_table(normal),
                          predictions=judged.predictions(log, max_steps, best))


def _level(res: DynamicResults, learner: str, after: bool = True) -> str:
    r = res.success(learner, QUOTED, after)
    return f"{percent(r['success'])} {interval(r['success_low'], r['success_high'], percent)}"


def readme_dynamic(res: DynamicResults) -> str:
    """The README's dynamic-world sentence."""
    c3 = res.c3[(res.c3["rate"] - QUOTED).abs() < 1e-12].set_index("reading")["verdict"]
    said = res.predictions.set_index("prediction")["outcome"]
    return (f"With obstacles that come and go (λ = {dynamic.rate_text(QUOTED)} per push, Sec. IV's world), "
            f"trained single-agent Q succeeds in {_level(res, 'single')} of test rounds against "
            f"{_level(res, 'single', after=False)} untrained, Team Q under R2 in {_level(res, 'R2')}; "
            f"C3 there is {c3['R1']} under R1 and {c3['R2']} under R2, and the registered prediction that "
            f"learning teams cope is {said[6]}.")
