"""Tests of boxpush.judge.verdict: rules that can abstain, judged against the zero-table baseline."""

import numpy as np
import pandas as pd
import pytest

from boxpush import figures as F
from boxpush.judge import verdict as V
from boxpush.judge.effects import normalise


@pytest.mark.parametrize("ci, expected", [
    ((0.5, 0.6), "reproduced"),        # whole interval at or above the margin
    ((0.1, 0.6), "partly"),            # a real improvement, its size not established
    ((-0.1, 0.3), "not reproduced"),   # the claimed size excluded, no improvement shown
    ((-0.1, 0.6), "inconclusive"),     # covers both no effect and the claimed effect
])
def test_judge_improvement_regions(ci, expected):
    """The four outcomes of version 1's improvement claim with margin 0.4 follow the interval."""
    assert V.improvement_v1({"estimate": sum(ci) / 2, "ci_low": ci[0], "ci_high": ci[1], "bound": ""}, 0.4) == expected


@pytest.mark.parametrize("ci, expected", [
    ((-0.05, 0.05), "reproduced"),
    ((0.02, 0.08), "partly"),           # improves measurably, by less than the margin
    ((0.15, 0.3), "not reproduced"),
    ((0.05, 0.2), "inconclusive"),      # straddles the margin
])
def test_judge_flat_regions(ci, expected):
    """The four outcomes of a no-improvement claim with margin 0.1."""
    assert V.judge_flat(sum(ci) / 2, *ci, 0.1) == expected


def test_floor_ceiling_and_missing_estimates_abstain():
    """A bound flag or a NaN interval makes every rule answer inconclusive."""
    assert V.improvement_v1({"estimate": 0.9, "ci_low": 0.8, "ci_high": 1.0, "bound": "floor"}, 0.4) == "inconclusive"
    assert V.judge_flat(0.0, -0.01, 0.01, 0.1, bounded=True) == "inconclusive"
    assert V.improvement_v1({"estimate": np.nan, "ci_low": np.nan, "ci_high": np.nan, "bound": ""}, 0.4) \
        == "inconclusive"


def _world(single_after_success: float, seeds=8, rounds=4) -> pd.DataFrame:
    """A synthetic test log: untrained teams always hit the step cap; trained single-agent Q
    succeeds in a given share of rounds; Team Q never does."""
    rows = []
    rng = np.random.default_rng(0)
    for algo in ("single", "team"):
        for after in (False, True):
            for s in range(seeds):
                for m in ("a", "b"):
                    for r in range(rounds):
                        ok = algo == "single" and after and rng.random() < single_after_success
                        rows.append({"algo": algo, "after": after, "seed": s, "map": m, "round": r,
                                     "steps": int(rng.integers(10, 60)) if ok else 100,
                                     "success": ok, "final_distance": 0.0 if ok else 600.0 + rng.random(),
                                     "start_distance": 690.0, "contact_steps": 10})
    return normalise(pd.DataFrame(rows), 100)  # a step cap of 100


def test_everything_at_the_step_cap_is_inconclusive_not_a_verdict():
    """When every round of both conditions fails, steps and success abstain (the issue's
    vacuous "reproduced"); distance can still be judged."""
    out = V.judge_world(_world(0.0)).set_index(["claim", "metric"])
    assert out.loc[("team flat", "steps"), "verdict"] == "inconclusive"
    assert out.loc[("single improves", "success"), "verdict"] == "inconclusive"
    assert out.loc[("single improves", "steps"), "bound"] == "floor"
    assert out.loc[("single improves", "distance"), "verdict"] != "inconclusive"


def test_a_clear_improvement_is_reproduced():
    """Single-agent Q going from never to mostly succeeding is reproduced on every metric,
    and beats a Team Q that never succeeds."""
    out = V.judge_world(_world(0.9)).set_index(["claim", "metric"])["verdict"]
    assert out[("single improves", "success")] == "reproduced"
    assert out[("single improves", "distance")] == "reproduced"
    assert out[("single better", "success")] == "reproduced"
    assert out[("single improves", "steps")] == "reproduced"


def test_the_old_rules_stay_importable_from_figures():
    """Notebooks 07-08 use figures.VerdictRules and friends; they are the verdict module's."""
    for name in ("VerdictRules", "verdict_table", "sensitivity_table", "judge_effect", "combine"):
        assert getattr(F, name) is getattr(V, name)
    assert V.OUTCOMES[-1] == "inconclusive"
