"""Tests of boxpush.study.sentences: the answer's comparative words, computed, and its premises, checked."""

import pandas as pd
import pytest

from boxpush.study import sentences as S


def test_against_size_says_where_the_interval_lies():
    """An interval below, above or across a size is short of, beyond or straddling it."""
    row = lambda lo, hi: pd.Series({"ci_low": lo, "ci_high": hi})  # noqa: E731
    assert S.against_size(row(0.37, 0.48), 0.8, "x") == "short of x"
    assert S.against_size(row(0.81, 0.9), 0.8, "x") == "beyond x"
    assert S.against_size(row(0.37, 0.48), 0.4, "x") == "straddling x"


def test_changes_names_growth_by_distance_from_zero():
    """A second effect further from 0 than the first grows (a lead widens), whatever its sign."""
    assert S.changes(-0.186, -0.258, ("widen", "narrow")) == "widen"
    assert S.changes(0.429, 0.070, ("grow", "shrink")) == "shrink"


def test_a_false_premise_stops_the_generator_naming_the_sentence():
    """holds passes a true premise and raises Unsupported, a ValueError naming the sentence, for a false one."""
    S.holds(True, "anything")
    with pytest.raises(S.Unsupported, match="'Team Q leads'"):
        S.holds(False, "Team Q leads")
    assert issubclass(S.Unsupported, ValueError)
