"""Tests of boxpush.judge.secondary: the secondary analyses (success, a 3,000-step cap) and the
Bonferroni column of the co-primary table, on synthetic confirmatory logs."""

import numpy as np
import pandas as pd
import pytest

from boxpush.judge import secondary as S
from boxpush.judge.tables import coprimary

CAP = 5_000
TRAININGS = {"single": "single", "R1": "team", "R2": "team", "R3": "team",
             "R1 remedy": "team", "R2 remedy": "team", "R3 remedy": "team"}


def _log(steps_of, modes=(("restart", True), ("restart", False)), seeds=4, maps=3) -> pd.DataFrame:
    """A confirmatory test log: every training (and zero tables for the baselines) under each
    (protocol, learn) of `modes`; a round's steps are steps_of(decision, after, seed, map), a
    round succeeds when it ends before the cap."""
    rows = []
    for protocol, learn in modes:
        for decision, algo in TRAININGS.items():
            for after in ((False, True) if " " not in decision else (True,)):
                for s in range(seeds):
                    for m in range(maps):
                        steps = int(steps_of(decision, after, s, m))
                        rows.append({"after": after, "learn": learn, "protocol": protocol, "algo": algo,
                                     "decision": decision, "map": m, "seed": s, "round": 0, "steps": steps,
                                     "success": steps < CAP, "final_distance": 50.0, "contact_steps": 0,
                                     "start_distance": 100.0})
    return pd.DataFrame(rows)


def _row(table: pd.DataFrame, label: str, reading: str = "", test: str = "learning on") -> pd.Series:
    return table[(table["label"] == label) & (table["reading"] == reading) & (table["test"] == test)].iloc[0]


def test_capped_cuts_steps_and_fails_a_round_past_the_cap():
    """A round of 4,000 steps that reached the goal counts 3,000 steps and fails; one of 2,000 is kept."""
    log = pd.DataFrame({"steps": [4000, 2000, 5000], "success": [True, True, False]})
    out = S.capped(log)
    assert out["steps"].tolist() == [3000, 2000, 3000]
    assert out["success"].tolist() == [False, True, False]


def test_secondary_judges_c1_on_success_and_on_the_3000_step_cap():
    """Trained single-agent Q ending near 1,000 steps against zero tables at the cap: success +1, and
    about 2/3 of the 3,000-step cap ("reproduced", margin 0.4, on both), where the full cap gives 0.8."""
    log = _log(lambda d, after, s, m: (1000 + 10 * s + m) if after and d == "single" else CAP)
    out = S.secondary(log, CAP)
    on_success = _row(out[out["analysis"] == "success"], "C1")
    on_cap = _row(out[out["analysis"] == "steps, 3,000-step cap"], "C1")
    assert on_success["metric"] == "success" and on_success["estimate"] == pytest.approx(1.0)
    assert on_cap["estimate"] == pytest.approx((3000 - 1016) / 3000)
    assert on_success["verdict"] == on_cap["verdict"] == "reproduced"
    full = _row(coprimary(log, CAP), "C1")
    assert full["estimate"] == pytest.approx((CAP - 1016) / CAP)


def test_a_round_past_the_secondary_cap_is_a_failure_there():
    """Trained rounds of 3,500 steps succeed, but under the 3,000-step cap they fail like the zero
    tables: C1 on the capped steps is 0, "not reproduced"."""
    log = _log(lambda d, after, s, m: (3500 + s) if after else CAP)
    on_cap = S.secondary(log, CAP)
    c1 = _row(on_cap[on_cap["analysis"] == "steps, 3,000-step cap"], "C1")
    assert c1["estimate"] == pytest.approx(0.0) and c1["verdict"] == "not reproduced"


def test_the_bonferroni_interval_is_wider_and_a_changed_verdict_is_marked():
    """A remedy whose gain clears 0 at 95% ("smaller than claimed") but not at 1 − 0.05/30 ("not
    reproduced"): its C4 row is marked; C1's, far from every bound, is not."""
    rng = np.random.default_rng(2)
    noise = {(s, m): rng.normal(0, 400) for s in range(8) for m in range(6)}

    def steps(d, after, s, m):
        if d == "single":
            return 1000 if after else CAP
        return 3000 - (200 + noise[s, m] if d == "R2 remedy" else 0)

    log = _log(steps, seeds=8, maps=6)
    table = S.with_multiplicity(log, CAP)
    c4, c1 = _row(table, "C4", "R2"), _row(table, "C1")
    assert c4["adjusted_low"] < c4["ci_low"] and c4["adjusted_high"] > c4["ci_high"]
    assert (c4["verdict"], c4["adjusted_verdict"]) == ("smaller than claimed", "not reproduced")
    assert c4["multiplicity"] == S.CHANGES
    assert c1["multiplicity"] == "" and c1["adjusted_verdict"] == c1["verdict"] == "reproduced"


def test_multiplicity_marks_exactly_the_rows_whose_verdicts_differ():
    """Two comparisons, one whose adjusted verdict differs: only that one carries the mark."""
    keys = {"label": ["C1", "C4"], "claim": ["single improves", "team improves"], "reading": ["", "R2"],
            "remedy": ["", "more exploration"], "test": ["learning on"] * 2, "learn": [True] * 2,
            "metric": ["steps"] * 2}
    table = pd.DataFrame({**keys, "co_primary": [True, True], "ci_low": [0.5, 0.02], "ci_high": [0.6, 0.2],
                          "verdict": ["reproduced", "size unresolved"]})
    adjusted = pd.DataFrame({**keys, "ci_low": [0.45, -0.02], "ci_high": [0.65, 0.24],
                             "verdict": ["reproduced", "inconclusive"]})
    out = S.multiplicity(table, adjusted)
    assert out["multiplicity"].tolist() == ["", S.CHANGES]
    assert out["adjusted_verdict"].tolist() == ["reproduced", "inconclusive"]


def test_the_bonferroni_level_is_the_registered_one():
    """Two-sided 1 − 0.05/30: the 0.083% and 99.917% percentiles."""
    assert (1 - S.BONFERRONI) / 2 == pytest.approx(0.000833, abs=1e-6)


def test_a_frozen_greedy_protocol_becomes_a_third_column():
    """Rows of the frozen-greedy protocol are judged as their own test mode, not mixed into learning off."""
    log = _log(lambda d, after, s, m: 1000 if after and d == "single" else CAP,
               modes=(("restart", True), ("restart", False), ("frozen-greedy", False)))
    frozen = log["protocol"] == "frozen-greedy"
    log.loc[frozen & (log["decision"] == "single") & log["after"], "steps"] = 4000
    table = coprimary(log, CAP)
    assert list(dict.fromkeys(table["test"])) == ["learning on", "learning off", "frozen-greedy"]
    assert _row(table, "C1", test="learning off")["estimate"] == pytest.approx(0.8)
    assert _row(table, "C1", test="frozen-greedy")["estimate"] == pytest.approx(0.2)
    assert len(S.secondary(log, CAP).query("test == 'frozen-greedy'")) == 20
