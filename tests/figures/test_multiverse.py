"""Tests of boxpush.figures.multiverse: world slices, family and obstacle summaries, verdict grids."""

import numpy as np
import pandas as pd
import pytest

from boxpush.figures import multiverse as MF
from boxpush.judge import worlds as W
from boxpush.judge.verdict import OUTCOMES, Rules


def synthetic_log(seeds=4):
    """A multiverse-shaped log: after training halves the steps of single-agent Q, not Team Q's."""
    rows = []
    counts = MF.obstacle_counts()
    for fam, maps in (("fig6", [0]), ("random11", [0, 1]), ("obstacles", [0, 10, 49])):
        for protocol in ("restart", "greedy"):
            for algo in ("single", "team"):
                for after in (False, True):
                    for seed in range(seeds):
                        for m in maps:
                            steps = 4000 if (algo == "team" or not after) else 2000
                            steps += 10 * seed + (counts[m] if fam == "obstacles" else 0)
                            rows.append({"decision": "baseline", "algo": algo, "family": fam, "protocol": protocol,
                                         "learn": True, "after": after, "map": m, "seed": seed, "round": 0,
                                         "steps": steps, "success": steps < 3000, "final_distance": steps / 10,
                                         "contact_steps": steps // 4, "start_distance": 690.0})
    return pd.DataFrame(rows)


def test_world_takes_the_headline_protocol_by_default():
    """Without arguments a world is the pre-registered one's protocol and learning mode, baseline decisions."""
    log = synthetic_log()
    w = MF.world(log)
    assert set(w["protocol"]) == {Rules().headline_protocol} and set(w["decision"]) == {"baseline"}
    assert set(MF.world(log, protocol="greedy", family="fig6")["family"]) == {"fig6"}


def test_family_summary_averages_per_seed_with_intervals():
    """Per family, algorithm and phase: the mean steps share over seeds, inside its interval."""
    fam = MF.family_summary(synthetic_log())
    row = fam[(fam["family"] == "random11") & (fam["algo"] == "single") & fam["after"]].iloc[0]
    assert row["seeds"] == 4
    assert row["steps_frac"] == pytest.approx(np.mean([2000 + 10 * s for s in range(4)]) / 5000)
    assert row["steps_frac_low"] <= row["steps_frac"] <= row["steps_frac_high"]
    assert list(dict.fromkeys(fam["family"])) == ["fig6", "random11", "obstacles"]  # the families' order


def test_obstacle_summary_groups_maps_by_their_obstacle_count():
    """The obstacles family is summarised per obstacle count, read from the maps themselves."""
    counts = MF.obstacle_counts()
    assert len(counts) == 50 and sorted(set(counts)) == [0, 3, 6, 11, 15]
    obs = MF.obstacle_summary(synthetic_log())
    assert sorted(set(obs["obstacles"])) == sorted({counts[0], counts[10], counts[49]})


def test_verdict_counts_count_every_world_once():
    """Counts per claim add up to the number of worlds judged on that metric."""
    judged = pd.DataFrame({"claim": ["a", "a", "a", "b"], "metric": ["steps"] * 3 + ["success"],
                           "verdict": ["reproduced", "inconclusive", "reproduced", "partly"]})
    out = MF.verdict_counts(judged, "steps")
    assert list(out.columns) == ["claim", *OUTCOMES, "worlds"]
    assert out.iloc[0]["reproduced"] == 2 and out.iloc[0]["worlds"] == 3


def test_figures_draw_from_a_real_verdict():
    """The family, obstacle and verdict-grid figures draw from a log judged by multiverse.verdicts."""
    from boxpush.study import multiverse

    log = synthetic_log()
    judged = multiverse.verdicts(log)
    grid = MF.verdict_grid(judged)
    assert grid.axes[0].get_title().startswith("Verdict in every world (metric: steps)")
    assert len(MF.family_figure(MF.family_summary(log)).axes) == 3
    assert len(MF.obstacle_figure(MF.obstacle_summary(log)).axes) == 2


def test_family_table_keeps_one_learner_before_and_after():
    """The notebooks' family table: one learner, a phase column, every family before and after."""
    table = MF.family_table(MF.family_summary(synthetic_log()), "team")
    assert set(table["phase"]) == {"before", "after"} and len(table) == 2 * 3
    assert list(table.columns[:3]) == ["family", "phase", "seeds"]


def test_verdict_grid_marks_the_headline_world_and_names_seeds_scenes_and_interval():
    """The headline world (random11 restart learn, baseline rows) is framed and bold; the title names 4 seeds,
    every family's maps and the bootstrap interval; nothing is drawn past the figure's edge."""
    from boxpush import figures as F
    from boxpush.study import multiverse

    judged = multiverse.verdicts(synthetic_log())
    ax = MF.verdict_grid(judged).axes[0]
    labels = [t.get_text() for t in ax.get_xticklabels()]
    j = labels.index("random11 restart learn")
    rows = [t.get_text() for t in ax.get_yticklabels()]
    framed = [p for p in ax.patches if p.get_gid() == "headline"]
    assert sorted(int(round(p.get_y() + 0.5)) for p in framed) == [i for i, r in enumerate(rows)
                                                                    if r.endswith("| baseline")]
    assert {round(p.get_x() + 0.5) for p in framed} == {j}
    assert ax.get_xticklabels()[j].get_fontweight() == "bold"
    assert any("headline world" in t.get_text() for t in ax.get_legend().get_texts())
    title = ax.get_title()
    assert "4 seeds per world" in title and "random11 (24 maps)" in title and "fig6 (1 map)" in title
    assert "95% percentile-bootstrap interval" in title
    assert F.texts_outside(ax.figure) == []


def test_family_and_obstacle_figures_name_seeds_scenes_and_interval():
    """The family and obstacle figures' suptitles name the seeds (by number when given), the maps and the interval."""
    log = synthetic_log()
    fam = MF.family_figure(MF.family_summary(log), seeds=log["seed"].unique())._suptitle.get_text()
    assert "seeds 0-3" in fam and "obstacles (50 maps)" in fam and "95% percentile bootstrap" in fam
    obs = MF.obstacle_figure(MF.obstacle_summary(log))._suptitle.get_text()
    assert "4 seeds" in obs and "obstacles (50 maps)" in obs and "fig6" not in obs


def test_headline_table_gives_one_coloured_row_per_claim():
    """The headline table: a row per claim with its margin, a cell per metric holding the verdict, the effect
    and its interval, coloured by outcome; the caption names the seeds."""
    from boxpush.study import multiverse

    head = W.headline(multiverse.verdicts(synthetic_log()))
    html = MF.headline_table(head).data
    for claim, margin in (("single improves", "0.4"), ("team flat", "0.1"), ("single better", "0.2")):
        assert f">{claim}\n(margin {margin})</td>" in html
    row = head[(head["claim"] == "single improves") & (head["metric"] == "steps")].iloc[0]
    assert f">{row['verdict']}\n{row['estimate']:.3f}" in html
    assert MF.OUTCOME_COLOURS[row["verdict"]] in html and "over 4 seeds" in html
