"""Tests of docs/findings.md's fragments on version 1's multiverse and Lenient Q's diagnosis
(boxpush.study.findings_v1, boxpush.study.findings): each number is the results' and moves with them."""

import dataclasses
from pathlib import Path

import pytest

from boxpush.study import answer as A
from boxpush.study import findings, findings_v1, findings_worlds

ROOT = Path(__file__).resolve().parents[2]


def test_the_dashboard_counts_the_distinct_worlds_of_each_outcome(results):
    """One reproduced C2 world judged otherwise in a copy of the results moves the table's count and the sentence."""
    before = findings_v1.findings_dashboard(results)
    assert "| C2 Team Q does not improve | 19 | 0 | 0 | 36 | 9 | 64 (96) |" in before
    board = results.board.copy()
    hit = board.index[(board["claim"] == "team flat") & (board["verdict"] == "reproduced")
                      & (board["decision"] == "baseline")][0]
    board.loc[hit, "verdict"] = "not reproduced"
    after = findings_v1.findings_dashboard(dataclasses.replace(results, board=board))
    assert "| C2 Team Q does not improve | 18 | 0 | 0 | 37 | 9 | 64 (96) |" in after
    assert "16 of 19 (l = 30 in 2, the baseline in 1)" in before and "16 of 18 (l = 30 in 2)" in after


def test_what_moved_quotes_both_versions_headline_intervals_and_the_moves(results):
    """The headline interval of version 1 comes from its judged worlds: tampered there, the paragraph changes."""
    before = findings_v1.findings_moved(results)
    assert "from [+0.356, +0.403] to [+0.292, +0.463]" in before and "lose all 27" in before
    judged = results.judged_v1.copy()
    head = judged.index[(judged["claim"] == "single improves") & (judged["family"] == "random11")
                        & (judged["protocol"] == "restart") & judged["learn"] & (judged["decision"] == "baseline")
                        & (judged["metric"] == "steps")]
    judged.loc[head, ["ci_low", "ci_high"]] = [0.2, 0.6]
    after = findings_v1.findings_moved(dataclasses.replace(results, judged_v1=judged))
    assert "narrows from [+0.200, +0.600] to [+0.292, +0.463]" in after


def test_lenient_words_follow_the_registered_fall_test(results):
    """A probe whose fall is not gone in a copy of the diagnosis is said not to remove it, with its numbers."""
    before = findings.findings_lenient(results)
    assert "removes the fall (30.8% → 38.4%), so by the registered test the cause is (a)" in before
    falls = results.lenient.copy()
    cool = falls.index[falls["probe"] == "never greedy (MinTemp 1e-6)"]
    falls.loc[cool, ["success, last rounds", "fall", "fall gone"]] = [0.1, 0.19675, False]
    after = findings.findings_lenient(dataclasses.replace(results, lenient=falls))
    assert "does not remove the fall (30.8% → 10.0%)." in after and "(a)" not in after


@pytest.mark.parametrize("name, old, new", [("dashboard", "64 (96)", "64 (95)"),
                                            ("moved", "lose all 27", "lose all 26"), ("lenient", "30.8%", "31%"),
                                            ("compute", "1,799 million", "1,798 million"),
                                            ("v1headline", "partly in 11", "partly in 12"),
                                            ("v1worlds", "1.6% of random11", "2% of random11"),
                                            ("v1sensitivity", "0.2% of its last", "0.4% of its last"),
                                            ("v1beyond", "13.5 MB", "13.6 MB")])
def test_check_names_a_findings_fragment_edited_in_a_copy(results, tmp_path, name, old, new):
    """A number edited inside one new fragment of a copy of docs/findings.md is named by `differing`, alone."""
    for path in A.FRAGMENTS:
        (tmp_path / path).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / path).write_text((ROOT / path).read_text(encoding="utf-8"), encoding="utf-8")
    doc = tmp_path / "docs/findings.md"
    text = doc.read_text(encoding="utf-8")
    start = text.index(f"<!--answer:{name}-->")
    doc.write_text(text[:start] + text[start:].replace(old, new, 1), encoding="utf-8")
    assert A.differing(tmp_path, A.render(results)) == [f"docs/findings.md:{name}"]


def test_compute_quotes_the_training_logs_and_the_shipped_tables(results):
    """A training's simulated steps come from its cached log: doubled in a copy, the total and its number move."""
    before = findings.findings_compute(results)
    assert "Team Q R1 and R3 498 million and 499 million" in before and "hold 6 of the trainings" in before
    t = results.trainings.copy()
    t.loc[t["training"] == "R1", "steps"] *= 2
    t.loc[t["training"] == "R3", "shipped bytes"] = 0
    after = findings.findings_compute(dataclasses.replace(results, trainings=t))
    assert "Team Q R1 and R3 996 million and 499 million" in after and "2,297 million steps" in after
    assert "hold 5 of the trainings; not shipped: R3, R2 remedy" in after


def test_version_1s_headline_row_follows_its_judged_world(results):
    """Version 1's headline verdict and interval come from its judged worlds: tampered, the row's words change."""
    before = findings_v1.findings_v1_headline(results)
    assert "| +0.381 [+0.356, +0.403] (4,744 → 2,840 steps; success 7.7% → 71.6%) | **partly**" in before
    judged = results.judged_v1.copy()
    head = judged.index[(judged["claim"] == "single improves") & (judged["family"] == "random11")
                        & (judged["protocol"] == "restart") & judged["learn"] & (judged["decision"] == "baseline")
                        & (judged["metric"] == "steps")]
    judged.loc[head, ["ci_low", "ci_high", "verdict"]] = [0.41, 0.45, "reproduced"]
    after = findings_v1.findings_v1_headline(dataclasses.replace(results, judged_v1=judged))
    assert "[+0.410, +0.450]" in after and "**reproduced**: single-agent Q improves (the interval is above" in after
    assert "reproduced in 4, partly in 19" in after


def test_version_1s_bullets_follow_the_multiverse_log_and_its_verdicts(results):
    """The tie-break's untrained level comes from the test log, GLIE's headline word from its judged world."""
    before = findings_worlds.findings_v1_worlds(results)
    assert "gives 61.3% [58.7%, 63.9%] before training" in before
    assert '"Single-agent Q better than Team Q" is reproduced in the headline world' in before
    log = results.multiverse.copy()
    log.loc[(log["decision"] == "tie-break random") & ~log["after"], "success"] = False
    judged = results.judged_v1.copy()
    judged.loc[(judged["claim"] == "single better") & (judged["decision"] == "GLIE c/n(s) (p = 1)")
               & (judged["family"] == "random11") & (judged["protocol"] == "restart") & judged["learn"]
               & (judged["metric"] == "steps"), "verdict"] = "partly"
    after = findings_worlds.findings_v1_worlds(dataclasses.replace(results, multiverse=log, judged_v1=judged))
    assert "gives 0.0% [0.0%, 0.0%] before training" in after
    assert '"Single-agent Q better than Team Q" is partly in the headline world' in after


def test_the_sensitivity_and_defaults_bullets_follow_their_sweeps(results):
    """The GLIE team's late success comes from its training log, the learners' order from the defaults' table."""
    before_sens, before_beyond = findings_worlds.findings_v1_sensitivity(results), findings_worlds.findings_v1_beyond(
        results)
    assert "succeeds in 0.2% of its last 2,000 training rounds" in before_sens
    assert "after training, Team Q 89.6% [87.4%, 91.8%], single-agent Q 85.8%" in before_beyond
    train = results.sensitivity["train"].copy()
    train.loc[(train["label"] == "GLIE c/n(s) (p = 1)") & (train["round"] >= 8_000), "success"] = True
    table = results.beyond.copy()
    table.loc["Lenient Q", "success"] = 0.95
    after = dataclasses.replace(results, sensitivity={**results.sensitivity, "train": train}, beyond=table)
    assert "succeeds in 100.0% of its last 2,000 training rounds" in findings_worlds.findings_v1_sensitivity(after)
    assert "after training, Lenient Q 95.0% [" in findings_worlds.findings_v1_beyond(after)


def test_the_glie_headings_claim_only_what_the_verdicts_show(results):
    """Without a reproduction under GLIE c/n(s) in a copy of version 1's verdicts, neither bullet says there is one."""
    assert "**The paper's finding appears under one decision" in findings_worlds.findings_v1_worlds(results)
    judged = results.judged_v1.copy()
    judged.loc[(judged["decision"] == "GLIE c/n(s) (p = 1)") & (judged["verdict"] == "reproduced"),
               "verdict"] = "not reproduced"
    after = findings_worlds.findings_v1_worlds(dataclasses.replace(results, judged_v1=judged))
    assert "- **The textbook GLIE schedule.** With" in after and "it is under the textbook" not in after
