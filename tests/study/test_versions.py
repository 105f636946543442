"""Tests of boxpush.study.versions: version 1's snapshot and the side-by-side of the two results versions."""

import pytest

from boxpush.engine import RESULTS_VERSION
from boxpush.safeio import InputError
from boxpush.study import versions as V


@pytest.mark.skipif(RESULTS_VERSION != 1, reason="the snapshot is of version 1's cache, which version 2's replaces")
def test_the_snapshot_is_what_version_1s_cache_gives():
    """data/results_v1 holds, byte for byte, the co-primary table and contest rankings computed from the committed
    version-1 cache."""
    got = V.snapshot()
    for name in ("coprimary", "contest"):
        assert (V.snapshot_dir() / f"{name}.csv").read_text() == got[name].to_csv(index=False), name


def test_a_verdict_that_moves_is_fragile_and_one_that_stays_is_not():
    """side_by_side pairs each comparison of the two versions and marks the one whose verdict changed."""
    v1 = V.read_snapshot()["coprimary"]
    v2 = v1.copy()
    i = v2.index[(v2["label"] == "C4") & (v2["reading"] == "R2") & ~v2["learn"]][0]
    v2.loc[i, ["estimate", "verdict"]] = [0.2, "reproduced"]
    both = V.side_by_side(v1, v2)
    assert len(both) == len(v1) and both["fragile"].sum() == 1
    moved = both[both["fragile"]].iloc[0]
    assert (moved["label"], moved["reading"], moved["verdict v2"], moved["estimate v2"]) == ("C4", "R2", "reproduced",
                                                                                                0.2)
    assert moved["verdict v1"] == v1.loc[i, "verdict"]


def test_a_contest_word_or_winner_that_moves_is_marked():
    """ranking_side_by_side marks a learner whose 'ahead of' became 'tied with', and nothing else."""
    v1 = V.read_snapshot()["contest"]
    v2 = v1.copy()
    v2.loc[0, "ahead"] = not v1.loc[0, "ahead"]
    both = V.ranking_side_by_side(v1, v2)
    assert both["moved"].sum() == 1 and len(both) == len(v1)


def test_a_damaged_snapshot_is_refused_by_name(tmp_path):
    """A snapshot file without its columns, or missing, is one InputError naming the file."""
    (tmp_path / "coprimary.csv").write_text("label,claim\nC1,x\n")
    with pytest.raises(InputError, match=r"coprimary.csv: lacks the column\(s\)"):
        V.read_snapshot(tmp_path)
    (tmp_path / "coprimary.csv").unlink()
    with pytest.raises(InputError, match="coprimary.csv: cannot be read"):
        V.read_snapshot(tmp_path)


def test_a_shift_is_measured_in_the_registered_units_of_s():
    """s is sqrt(2) x the seeds-only standard error of version 1; an estimate moved by 2 s reads 2 in 'shift in s'."""
    v1 = V.read_snapshot()["coprimary"]
    row = v1[(v1["label"] == "C1") & v1["learn"]].iloc[0]
    s = V.expected_shift(row["seeds_low"], row["seeds_high"])
    assert s == pytest.approx(2 ** 0.5 * (row["seeds_high"] - row["seeds_low"]) / (2 * 1.959964), rel=1e-6)
    v2 = v1.copy()
    v2.loc[row.name, "estimate"] = row["estimate"] + 2 * s
    both = V.side_by_side(v1, v2).set_index(["label", "test"])
    assert both.loc[("C1", "learning on"), "shift in s"] == pytest.approx(2.0)
    assert (both.drop(("C1", "learning on"))["shift in s"] == 0).all()
