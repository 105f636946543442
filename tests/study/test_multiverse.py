"""Tests of boxpush.study.multiverse: the worlds, the tables store, and the pipeline at quick scale."""

import dataclasses
import io

import numpy as np
import pandas as pd
import pytest

from boxpush import Config
from boxpush.io.cache import ResultCache
from boxpush.judge import worlds as W
from boxpush.judge.verdict import CLAIMS, OUTCOMES
from boxpush.study import multiverse as M
from boxpush.study.schedule import Progress

TINY = Config(max_steps=30)


def test_paper_plan_covers_every_decision_family_protocol_and_learning():
    """At paper scale: 10 seeds x 10,000 rounds per job (30,000 for 3x training), and every
    job tested before and after on 4 families x 3 protocols x learning on/off."""
    jobs, units = M.plan("paper")
    decisions = M.available_decisions()
    assert {j.label for j in jobs} == set(decisions)
    assert all(j.seeds == tuple(range(10)) for j in jobs)
    assert {j.rounds for j in jobs if j.label == "3x training"} == {30_000}
    assert len(units) == len(jobs) * 4 * 3 * 2 * 2
    assert {u.family for u in units} == {"fig6", "ladder", "random11", "obstacles"}
    if "team_tie_break" not in {f for f in Config.__dataclass_fields__}:
        assert "tie-break random" not in decisions  # planned, waiting for Config.team_tie_break


def test_decisions_that_change_only_training_share_the_before_units():
    """Zero tables do not depend on training: baseline and 3x training share their 'before' key."""
    _, units = M.plan("quick", families=("fig6",), protocols=("restart",), learn=(True,))
    team = {u.job.label: u for u in units if u.job.algo == "team" and not u.after}
    after = {u.job.label: u for u in units if u.job.algo == "team" and u.after}
    assert team["baseline"].key() == team["3x training"].key()
    assert after["baseline"].key() != after["3x training"].key()
    assert team["baseline"].key() != team["GLIE c/n(s) (p = 1)"].key()


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The whole multiverse at quick scale with a 30-step cap and 2 seeds (tiny, in-process)."""
    root = tmp_path_factory.mktemp("multiverse")
    store, cache = M.TableStore(root / "tables"), ResultCache(root / "cache")
    done, out = [], io.StringIO()
    log = M.run_multiverse("quick", base=TINY, seeds=(0, 1), store=store, cache=cache, workers=0,
                           on_done=lambda kind, label: done.append(kind),
                           progress=Progress(out, describe=M.describe_piece))
    return {"log": log, "store": store, "cache": cache, "done": done, "progress": out.getvalue()}


def logical_lines(text: str) -> list[str]:
    """The lines of progress `text`, each joined again with its continuation lines (indented:
    `schedule.fit_width` wraps a line at 100 columns)."""
    lines: list[str] = []
    for line in text.splitlines():
        if line.startswith(" ") and lines:
            lines[-1] += " " + line.strip()
        else:
            lines.append(line)
    return lines


@pytest.mark.slow
def test_progress_prints_the_plan_each_piece_with_an_eta_and_the_tail(quick):
    """With a Progress, the multiverse prints its plan, one line per piece run (ETA while some are left), the tail."""
    lines = logical_lines(quick["progress"])
    jobs, units = M.plan("quick", seeds=(0, 1), config=TINY)
    n_units = len({u.key(TINY) for u in units})
    n = len(jobs) + n_units
    assert lines[0].startswith(f"{n} pieces: 0 cached, {n} to run on 1 worker(s), "
                               "decision by decision; estimated")
    body = lines[1:-1]
    assert len(body) == n and all(" ran " in line for line in body)
    assert sum(" train " in line for line in body) == len(jobs)
    assert all("ETA" in line for line in body[:-1]) and "ETA" not in body[-1]
    assert lines[-1].startswith("done in") and "tail" in lines[-1]
    again = io.StringIO()
    M.run_multiverse("quick", base=TINY, seeds=(0, 1), store=quick["store"], cache=quick["cache"], workers=0,
                     progress=Progress(again, describe=M.describe_piece))
    assert again.getvalue().splitlines()[0].startswith(f"{n} pieces: {n} cached, 0 to run")


@pytest.mark.slow
def test_quick_multiverse_runs_end_to_end(quick):
    """Every world has before and after rounds of both algorithms with all metric columns."""
    log = quick["log"]
    assert {"decision", "algo", "family", "protocol", "learn", "after", "map", "seed", "round", "steps",
            "success", "final_distance", "contact_steps", "start_distance"} <= set(log.columns)
    assert set(log["protocol"]) == {"restart", "floor", "greedy"} and set(log["learn"]) == {True, False}
    assert log.groupby(["family", "protocol", "learn", "after"])["algo"].nunique().eq(2).all()
    assert (log["steps"] <= TINY.max_steps).all() and (log["contact_steps"] <= log["steps"]).all()
    assert quick["done"].count("trained") == len(M.plan("quick", config=TINY)[0])


@pytest.mark.slow
def test_rerun_reads_the_store_and_cache_without_computing(quick):
    """A second run finds every table and every test unit: nothing is trained or tested again."""
    again = []
    log = M.run_multiverse("quick", base=TINY, seeds=(0, 1), store=quick["store"], cache=quick["cache"],
                           workers=0, on_done=lambda kind, label: again.append(kind))
    assert again == [] and log.equals(quick["log"])


@pytest.mark.slow
def test_verdicts_and_robustness_table_from_the_quick_run(quick):
    """Every claim is judged in every world; the robustness table counts them consistently."""
    judged = M.verdicts(quick["log"], max_steps=TINY.max_steps)
    assert set(judged["claim"]) == set(CLAIMS) and set(judged["verdict"]) <= set(OUTCOMES)
    table = W.robustness_table(judged)
    assert list(table["claim"]) == list(dict.fromkeys(judged["claim"]))
    assert (table[["reproduced", "partly", "not reproduced", "inconclusive"]].sum(axis=1) == table["worlds"]).all()
    assert (table["worlds"] == judged[judged["metric"] == "steps"].groupby("claim", sort=False).size().values).all()
    head = W.headline(judged)
    assert set(head["family"]) == {"random11"} and set(head["protocol"]) == {"restart"} and len(head) == 9


@pytest.mark.slow
def test_study_tables_trains_only_when_missing(quick, monkeypatch):
    """study_tables returns the stored tables of a job; with them stored, nothing is trained."""
    store = quick["store"]
    monkeypatch.setattr(M, "SCALES", M.SCALES | {"quick": M.SCALES["quick"] | {"seeds": (0, 1)}})
    monkeypatch.setattr(M, "train", lambda *a, **k: pytest.fail("trained although the tables were stored"))
    t = M.study_tables("team", "quick", "baseline", base=TINY, store=store)
    assert t.algo == "team" and t.seeds == (0, 1) and np.abs(t.q).sum() > 0


def test_robustness_table_names_the_dimension_that_flips_a_claim():
    """A claim that holds under one protocol and not under another hinges on the protocol only."""
    rows = [{"claim": "single improves", "metric": "steps", "family": f, "protocol": p, "learn": True,
             "decision": "baseline", "verdict": "reproduced" if p == "floor" else "not reproduced"}
            for f in ("fig6", "random11") for p in ("restart", "floor")]
    table = W.robustness_table(pd.DataFrame(rows))
    assert table.loc[0, "reproduced"] == 2 and table.loc[0, "worlds"] == 4
    assert table.loc[0, "hinges on"].startswith("protocol (2 of 2")
    assert table.loc[0, "verdict moves with"].startswith("protocol (2 of 2")


def test_robustness_table_says_what_a_claim_that_never_holds_moves_with():
    """A claim that never holds hinges on nothing, yet its verdict's moves with the family are named."""
    rows = [{"claim": "team flat", "metric": "steps", "family": f, "protocol": p, "learn": True,
             "decision": "baseline", "verdict": "inconclusive" if f == "fig6" else "not reproduced"}
            for f in ("fig6", "random11") for p in ("restart", "floor", "greedy")]
    table = W.robustness_table(pd.DataFrame(rows))
    assert table.loc[0, "reproduced"] == 0 and table.loc[0, "hinges on"] == "nothing: reproduced in no world"
    assert table.loc[0, "verdict moves with"] == "family (3 of 3: fig6, random11)"


def test_unknown_variant_or_algorithm_is_one_clear_error():
    """study_tables refuses a decision it does not know, or one that does not concern the algorithm."""
    with pytest.raises(ValueError, match="unknown"):
        M.study_tables("single", "quick", "no such decision")
    with pytest.raises(ValueError, match="concerns"):
        M.training_job("single", "3x training", "quick")


def test_plan_takes_a_subset_of_decisions_in_order():
    """`decisions` picks decisions (jobs in the order asked); an unknown one is refused."""
    jobs, units = M.plan("quick", decisions=["tie-break random", "baseline"])
    assert [(j.algo, j.label) for j in jobs] == [("team", "tie-break random"), ("single", "baseline"),
                                                 ("team", "baseline")]
    assert {u.job.label for u in units} == {"tie-break random", "baseline"}
    with pytest.raises(ValueError, match="unknown"):
        M.plan("quick", decisions=["nope"])


def test_trained_tables_leave_their_training_log_for_the_studies(tmp_path):
    """Training in the multiverse caches the log under the sweep's training key: a study job finds it done."""
    from boxpush.study.sweep import job_done, train_key

    job = M.training_job("single", "baseline", "quick", seeds=(0,))
    cache = ResultCache(tmp_path / "c")
    M.trained_tables(job, TINY, M.TableStore(tmp_path / "t"), cache)
    study = dataclasses.replace(job, test_rounds=0)
    assert job_done(cache, study, "no own entry", train_key(study, TINY), TINY) == (True, False)
    assert len(cache.get(train_key(study, TINY))["train"]) == job.rounds


@pytest.mark.slow
def test_cached_tests_need_no_tables(quick, tmp_path):
    """With every test unit cached, an empty table store trains nothing (a fresh clone reads the cache only)."""
    again = []
    log = M.run_multiverse("quick", base=TINY, seeds=(0, 1), store=M.TableStore(tmp_path / "empty"),
                           cache=quick["cache"], workers=0, on_done=lambda kind, label: again.append(kind))
    assert again == [] and log.equals(quick["log"])


@pytest.mark.slow
def test_cached_decisions_are_those_whose_every_unit_is_cached(quick, tmp_path):
    """After the quick run every decision is cached; an empty cache has none."""
    assert M.cached_decisions("quick", base=TINY, seeds=(0, 1), cache=quick["cache"]) == list(M.available_decisions())
    assert M.cached_decisions("quick", base=TINY, seeds=(0, 1), cache=ResultCache(tmp_path)) == []


@pytest.mark.slow
def test_multiverse_on_a_dask_cluster_equals_the_local_run(quick, tmp_path):
    """A slice of the multiverse computed on a two-worker Dask cluster gives the in-process rounds."""
    distributed = pytest.importorskip("distributed")
    kw = {"base": TINY, "seeds": (0, 1), "families": ("fig6",), "protocols": ("greedy",), "learn": (False,),
          "decisions": ["baseline"]}
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = M.run_multiverse("quick", store=M.TableStore(tmp_path / "t"), cache=ResultCache(tmp_path / "c"),
                                  scheduler=cluster.scheduler_address, **kw)
    local = M.run_multiverse("quick", store=quick["store"], cache=quick["cache"], workers=0, **kw)
    pd.testing.assert_frame_equal(remote, local)


def test_a_before_unit_shared_by_two_decisions_runs_with_the_first(tmp_path):
    """Team Q's zero-table rounds are the same for the baseline and 3x training: run once, as the baseline's."""
    done = []
    M.run_multiverse("quick", base=TINY, seeds=(0,), store=M.TableStore(tmp_path / "t"), cache=ResultCache(tmp_path),
                     workers=0, families=("fig6",), protocols=("greedy",), learn=(False,),
                     decisions=["baseline", "3x training"], on_done=lambda kind, label: done.append(label))
    befores = [d for d in done if d.startswith("team") and d.endswith("before")]
    assert befores == ["team baseline fig6 greedy learn=False before"]


SPLIT_PLAN = """
import concurrent.futures as cf, json, tempfile
from pathlib import Path
import numpy as np
from boxpush import Config
from boxpush.io.cache import ResultCache
from boxpush.io.tablestore import TableStore, tables_key
from boxpush.study import multiverse as M

base = Config(max_steps=300)
jobs, units = M.plan("quick", config=base, families=("random11",), protocols=("restart",), learn=(True,),
                     decisions=["baseline"])
out = {}
with tempfile.TemporaryDirectory() as tmp:
    for split in (False, True):
        folder = Path(tmp) / str(split)
        store, cache = TableStore(folder / "tables"), ResultCache(folder / "cache")
        log = M.run_plan(jobs, units, base=base, store=store, cache=cache, workers=2, split=split)
        tables = [store.get(tables_key(j, base), j, base) for j in jobs]
        out[split] = {"test": log.to_csv(index=False),
                      "tables": [[t.arrays[n].tobytes().hex() for n in sorted(t.arrays)] for t in tables],
                      "files": sorted(p.name for p in (folder / "tables").iterdir())}
print(json.dumps({"same": out[True]["test"] == out[False]["test"] and out[True]["tables"] == out[False]["tables"],
                  "jobs": len(jobs), "seeds": [len(j.seeds) for j in jobs],
                  "kept": [len(out[False]["files"]), len(out[True]["files"])]}))
"""


@pytest.mark.slow
def test_a_plan_split_by_seed_tests_the_same_tables_as_whole_trainings():
    """Under results version 2, run_plan(split=True) trains each job as one piece per seed on two
    workers and merges them: the same tables and the same test rows as whole trainings."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    out = subprocess.run([sys.executable, "-c", SPLIT_PLAN], capture_output=True, text=True, timeout=1800,
                         cwd=Path(__file__).resolve().parents[2], env=dict(os.environ, BOXPUSH_RESULTS_VERSION="2"))
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["same"] and got["seeds"] == [3] * got["jobs"]
    assert got["kept"][1] == got["kept"][0] * 4  # each job's merged tables beside its three pieces'
