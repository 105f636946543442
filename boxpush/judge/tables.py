"""The tables of the verdict's version 2: the co-primary comparisons of the confirmatory study
(`coprimary`, `answer`) and the exploratory dashboard of distinct worlds over version 1's
grid (`judge_grid`, `dashboard`, `distinct_worlds`, `outcome_counts`, `versions_side_by_side`),
all judged by `verdict_v2.judge_claim`."""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

from .effects import normalise
from .stats import CONFIDENCE
from .verdict_v2 import CLAIMS, OUTCOMES, judge_claim
from .worlds import BASELINE, WORLD

# --------------------------------------------------------------------------- the co-primary table

READINGS = ("R1", "R2", "R3")
"""Team Q's readings of "the GLIE policy" (`boxpush.study.confirmatory.READINGS`)."""


TEST_MODES = {"learning on": ("restart", True), "learning off": ("restart", False),
              "frozen-greedy": ("frozen-greedy", False)}
"""The co-primary table's protocols, its columns (docs/decisions.md, "The second referee
round"): name -> (the test unit's protocol, learning in the test rounds). Learning on and off
explore as in training (`restart`); frozen-greedy is learning off entirely, a column only
where the log holds its rows."""


MODE_WORDS = {"learning on": "with learning on", "learning off": "with learning off",
              "frozen-greedy": "frozen and greedy"}
"""How a sentence says a test mode: "reproduced with learning on", "... frozen and greedy"."""


def in_mode(log: pd.DataFrame, mode: str) -> pd.DataFrame:
    """The rows of a test log under the test mode `mode` (`TEST_MODES`). Selecting on ``learn``
    alone would pool learning off with frozen-greedy (both have ``learn`` False); a log
    without a ``protocol`` column is the restart protocol's."""
    protocol, learn = TEST_MODES[mode]
    if "protocol" not in log.columns:
        return log[log["learn"] == learn] if protocol == "restart" else log.iloc[:0]
    return log[(log["learn"] == learn) & (log["protocol"] == protocol)]


def with_mode(log: pd.DataFrame) -> pd.DataFrame:
    """A test log with column ``test``: each row's test mode (`TEST_MODES`), None for a row
    of another protocol."""
    protocol = log["protocol"] if "protocol" in log.columns else pd.Series("restart", index=log.index)
    names = {v: k for k, v in TEST_MODES.items()}
    return log.assign(test=[names.get((p, bool(lrn))) for p, lrn in zip(protocol, log["learn"])])


def modes_held(log: pd.DataFrame) -> list[str]:
    """The test modes (`TEST_MODES`, in its order) a log or table holds rows of."""
    if "test" in log.columns:
        return [m for m in TEST_MODES if (log["test"] == m).any()]
    return [m for m in TEST_MODES if len(in_mode(log, m))]


def _pick(log: pd.DataFrame, decision: str, algo: str, after: bool, mode: str) -> pd.DataFrame:
    mine = in_mode(log, mode)
    return mine[(mine["decision"] == decision) & (mine["algo"] == algo) & (mine["after"] == after)]


def _confirmatory_parts(log: pd.DataFrame, mode: str, reading: str, remedy: str | None) -> dict:
    """The parts (`judge_claim`) of a confirmatory log for a reading (and a remedy's training)
    under the test mode `mode` (`TEST_MODES`)."""
    return {"single before": _pick(log, "single", "single", False, mode),
            "single after": _pick(log, "single", "single", True, mode),
            "team before": _pick(log, reading, "team", False, mode),
            "team after": _pick(log, remedy or reading, "team", True, mode),
            "team baseline after": _pick(log, reading, "team", True, mode)}


def coprimary(log: pd.DataFrame, max_steps: int, metrics: tuple[str, ...] = ("steps",), *,
              confidence: float = CONFIDENCE) -> pd.DataFrame:
    """The co-primary comparisons of version 2 on a confirmatory test log
    (`boxpush.study.confirmatory.run`), under each test mode of `TEST_MODES` the log holds
    (column ``test``; ``learn`` as before): C1; per reading C2 (level rule), C3 and C4 (the
    remedy against the reading's own training); and, not co-primary, "3x training" against
    R2 where the log holds an "R2 3x" training. One row per comparison (and per metric of
    `metrics` for C1, C3, C4), intervals of coverage `confidence`."""

    log = normalise(log, max_steps)
    rows = []
    for mode, (_, learn) in TEST_MODES.items():
        todo = [("single improves", "", None, True)]
        for r in READINGS:
            todo += [("team flat", r, None, True), ("single better", r, None, True),
                     ("team improves", r, f"{r} remedy", True)]
        todo.append(("team improves", "R2", "R2 3x", False))
        for claim, reading, remedy, co in todo:
            p = _confirmatory_parts(log, mode, reading or "R2", remedy)
            if any(len(v) == 0 for k, v in p.items() if _needs(claim, k)):
                continue
            for metric in (("steps",) if claim == "team flat" else metrics):
                rows.append({"label": CLAIMS[claim][0], "claim": claim, "reading": reading,
                             "remedy": {None: "", f"{reading} remedy": "more exploration"}.get(remedy, "3x training"),
                             "test": mode, "learn": learn, "co_primary": co,
                             **judge_claim(claim, p, metric, confidence=confidence)})
    return pd.DataFrame(rows)


def _needs(claim: str, part: str) -> bool:
    """Whether `judge_claim` reads `part` for `claim`."""
    return {"single improves": ("single before", "single after"), "single better": ("single after", "team after"),
            "team flat": ("team before", "team after"),
            "team improves": ("team baseline after", "team after")}[claim].__contains__(part)


# --------------------------------------------------------------------------- the exploratory dashboard

def _fingerprint(parts: dict[str, pd.DataFrame], claim: str) -> str:
    """A digest of the test rounds a claim reads: worlds with the same digest are one world."""
    import hashlib

    h = hashlib.sha256(claim.encode())
    for name in sorted(p for p in parts if _needs(claim, p)):
        df = parts[name].sort_values(["seed", "map", "round"])
        h.update(name.encode())
        h.update(df[["seed", "map", "round", "steps", "success", "final_distance"]].to_numpy(float).tobytes())
    return h.hexdigest()


def dashboard(log: pd.DataFrame, max_steps: int, metric: str = "steps", *, decisions: Mapping[str, tuple]
              ) -> pd.DataFrame:
    """Every claim judged by the version-2 rules in every *distinct* world of a version-1
    multiverse log (`multiverse.run_multiverse`): `judge_grid`, then worlds whose test rounds
    for the claim are identical merged (column ``worlds``: how many grid worlds it stands for,
    ``same as`` the others)."""
    return distinct_worlds(judge_grid(log, max_steps, metric, decisions=decisions))


def distinct_worlds(grid: pd.DataFrame) -> pd.DataFrame:
    """A `judge_grid` table with the worlds whose test rounds for a claim are identical merged
    into the first of them (`dashboard`, for a grid already judged)."""
    out = []
    for _, g in grid.groupby(["claim", "key"], sort=False):
        first = g.iloc[0].to_dict()
        first["worlds"] = len(g)
        first["same as"] = "; ".join(" / ".join(map(str, r)) for r in g[list(WORLD)].iloc[1:].itertuples(index=False))
        out.append(first)
    return pd.DataFrame(out).drop(columns="key").reset_index(drop=True)


def judge_grid(log: pd.DataFrame, max_steps: int, metric: str = "steps", *, decisions: Mapping[str, tuple]
               ) -> pd.DataFrame:
    """Every claim judged by the version-2 rules in every world of the version-1 grid (family,
    protocol, learning, decision), identical worlds not merged; column ``key`` is the digest of
    the rounds the claim reads. C4 compares each remedy with baseline-trained Team Q of the
    same family, protocol and learning. An algorithm a decision does not concern comes from
    the baseline. `decisions`: the grid's training decisions (`multiverse.DECISIONS`)."""
    log = normalise(log, max_steps)
    logged = set(log["decision"].unique())  # once: a set of the column per decision walks the whole log each time
    present = {d: v for d, v in decisions.items() if d in logged}
    rows = []
    for (fam, protocol, learn), world in log.groupby(["family", "protocol", "learn"], sort=True):
        for d, (algos, _, _, remedy) in present.items():
            def take(decision: str, algo: str, after: bool, world=world) -> pd.DataFrame:
                own = present[decision][0]
                return world[(world["algo"] == algo) & (world["after"] == after)
                             & (world["decision"] == (decision if algo in own else BASELINE))]

            parts = {"single before": take(d, "single", False), "single after": take(d, "single", True),
                     "team before": take(d, "team", False), "team after": take(d, "team", True),
                     "team baseline after": take(BASELINE, "team", True)}
            claims = ["team improves"] if remedy else [
                c for c in ("single improves", "team flat", "single better")
                if {"single improves": {"single"}, "team flat": {"team"}, "single better": {"single", "team"}}[c]
                & set(algos)]
            for claim in claims:
                if any(len(v) == 0 for k, v in parts.items() if _needs(claim, k)):
                    continue
                rows.append({"claim": claim, "family": fam, "protocol": protocol, "learn": bool(learn),
                             "decision": d, "key": _fingerprint(parts, claim), **judge_claim(claim, parts, metric)})
    return pd.DataFrame(rows)


def versions_side_by_side(judged_v1: pd.DataFrame, grid: pd.DataFrame, metric: str = "steps",
                          by: tuple[str, ...] = ()) -> pd.DataFrame:
    """Per claim, how the verdicts of the grid's worlds move from version 1
    (`multiverse.verdicts`) to version 2 (`judge_grid`) on `metric`: one row per (claim,
    v1 verdict, v2 verdict) with its number of worlds; `by` (columns of `WORLD`, e.g.
    ``("decision",)``) splits each row by them too."""
    v1 = judged_v1[judged_v1["metric"] == metric][["claim", *WORLD, "verdict"]]
    both = v1.merge(grid[["claim", *WORLD, "verdict"]], on=["claim", *WORLD], suffixes=(" v1", " v2"))
    keys = ["claim", *by, "verdict v1", "verdict v2"]
    return both.groupby(keys, sort=False).size().rename("worlds").reset_index()


def outcome_counts(board: pd.DataFrame) -> pd.DataFrame:
    """Per claim, the distinct worlds of each outcome (`OUTCOMES`) and in all: a dashboard's
    summary, not a frequency (worlds share tables, maps and zero-table units)."""
    counts = board.groupby("claim", sort=False)["verdict"].value_counts().unstack(fill_value=0)
    counts = counts.reindex(columns=list(OUTCOMES), fill_value=0)
    counts["distinct worlds"] = counts.sum(axis=1)
    counts["grid worlds"] = board.groupby("claim", sort=False)["worlds"].sum()
    return counts.reset_index()


def answer(table: pd.DataFrame) -> list[str]:
    """The verdict in words, from a `coprimary` table (steps rows; C2 by its level rule): one
    line for C1, then one per reading of Team Q's exploration, each claim with its outcome
    and effect [seeds x maps interval] under each test mode the table holds (`TEST_MODES`)."""
    t = table[(table["metric"] != "success") & table["co_primary"]]

    def said(claim: str, reading: str) -> str:
        bits = []
        for mode in TEST_MODES:
            r = t[(t["claim"] == claim) & (t["reading"] == reading) & (t["test"] == mode)]
            if len(r):
                r = r.iloc[0]
                bits.append(f"{r['verdict']} {MODE_WORDS[mode]} ({r['metric']} {r['estimate']:+.3f} "
                            f"[{r['ci_low']:+.3f}, {r['ci_high']:+.3f}])")
        return "; ".join(bits) if bits else "not computed"

    lines = [f"C1 single-agent Q improves with training: {said('single improves', '')}."]
    for reading in READINGS:
        lines.append(f"Team Q under {reading}: C2 does not improve, always fails: {said('team flat', reading)}. "
                     f"C3 single-agent Q does better after training: {said('single better', reading)}. "
                     f"C4 the remedy (more exploration) against {reading}'s own training: "
                     f"{said('team improves', reading)}.")
    return lines
