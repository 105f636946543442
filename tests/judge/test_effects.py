"""Tests of boxpush.judge.effects: the one set of effects and the improvement rule both verdicts use."""

import numpy as np
import pandas as pd
import pytest

from boxpush.judge.effects import DESIGNS, judge_improvement, normalise, paired_effect, unpaired_effect


def _rounds(steps_of, seeds=6, maps=3, rounds=2, cap=100) -> pd.DataFrame:
    """A normalised test log whose steps are steps_of(seed, map) in every round."""
    rows = [{"seed": s, "map": m, "round": r, "steps": steps_of(s, m), "success": steps_of(s, m) < cap,
             "final_distance": 10.0, "start_distance": 100.0, "contact_steps": 0}
            for s in range(seeds) for m in range(maps) for r in range(rounds)]
    return normalise(pd.DataFrame(rows), cap)


@pytest.mark.parametrize("low, high, five, four", [
    (0.5, 0.6, "reproduced", "reproduced"),
    (0.1, 0.3, "smaller than claimed", "partly"),
    (0.1, 0.6, "size unresolved", "partly"),
    (-0.1, 0.3, "not reproduced", "not reproduced"),
    (-0.1, 0.6, "inconclusive", "inconclusive"),
    (np.nan, np.nan, "inconclusive", "inconclusive"),
])
def test_judge_improvement_has_version_2s_five_outcomes_and_version_1s_four(low, high, five, four):
    """One rule: version 2 tells "smaller than claimed" from "size unresolved"; one_partly merges them."""
    assert judge_improvement(low, high, 0.4) == five
    assert judge_improvement(low, high, 0.4, one_partly=True) == four


@pytest.mark.parametrize("design", DESIGNS)
def test_both_designs_orient_an_effect_so_that_fewer_steps_is_better(design):
    """Trained rounds 40 steps shorter give an effect of +0.4 of the cap, paired or unpaired, in both designs."""
    before, after = _rounds(lambda s, m: 90 + s % 3), _rounds(lambda s, m: 50 + s % 3)
    for e in (paired_effect(before, after, "steps", design=design),
              unpaired_effect(after, before, "steps", design=design)):
        assert e["estimate"] == pytest.approx(0.4) and e["seeds"] == 6
        assert 0 < e["ci_low"] <= e["estimate"] + 1e-12 and e["estimate"] <= e["ci_high"] + 1e-12
    assert ("bound" in e) == (design == "seeds") and ("maps" in e) == (design == "crossed")


def test_an_unknown_design_is_one_clear_error():
    """A design that is neither "seeds" nor "crossed" is refused by name."""
    with pytest.raises(ValueError, match="design 'maps' is unknown"):
        paired_effect(_rounds(lambda s, m: 50), _rounds(lambda s, m: 50), "steps", design="maps")
