"""Tests of boxpush.study.readme: the README's fragment on the physics' last bits, from version 1's snapshot."""

import pandas as pd

from boxpush.study import readme, versions
from boxpush.study.numbers import Results


def _results(coprimary: pd.DataFrame, contest: pd.DataFrame) -> Results:
    empty = pd.DataFrame()
    rankings = contest.assign(test=contest["learn"].map({True: "learning on", False: "learning off"}))
    return Results(coprimary=coprimary, levels=empty, test=empty, why=empty, noise=0.0, contest=empty,
                   ranking=empty, rankings=rankings)


def test_the_same_results_under_both_versions_move_nothing():
    """Version 1's snapshot set beside itself: no verdict moves, the ranking stays, the largest shift is 0 s."""
    v1 = versions.read_snapshot()
    text = readme.readme_fragile(_results(v1["coprimary"], v1["contest"]))
    assert "of 20 co-primary verdicts none moves" in text
    assert "the contest's ranking stays" in text and "(no shift over the registered 3 s)" in text


def test_a_moved_verdict_is_named_fragile_with_both_numbers():
    """One co-primary verdict changed in version 2: the fragment names it, its two labels and two effects."""
    v1 = versions.read_snapshot()
    v2 = v1["coprimary"].copy()
    i = v2.index[(v2["label"] == "C4") & (v2["reading"] == "R2") & (v2["test"] == "learning off")][0]
    before = v2.loc[i, "verdict"]
    v2.loc[i, ["estimate", "verdict"]] = [0.2, "reproduced"]
    text = readme.readme_fragile(_results(v2, v1["contest"]))
    assert f"fragile: C4 under R2 with learning off, *{before}* +0.082 → *reproduced* +0.200" in text
