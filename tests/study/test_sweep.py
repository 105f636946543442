"""Tests of boxpush.study.sweep: grids of jobs on executors, retries, and Dask."""

import concurrent.futures as cf

import pandas as pd
import pytest

import boxpush.study.sweep as sweep
from boxpush import Config
from boxpush.io.cache import ResultCache
from boxpush.study.sweep import SweepError, make_jobs, run_sweep

HANG = 1800.0
"""Seconds after which a subprocess counts as hung: a guard against a hang, not a time limit (a
machine three times slower under load stays far below it)."""

BASE = Config(max_steps=120)


def small_jobs():
    return make_jobs(["single", "team"], [0, 1, 2], 2, {"tau_min": [0.01, 0.2]}, seeds_per_job=2,
                     test_rounds=1, test_before=True)


def test_make_jobs_covers_the_grid_in_seed_batches():
    """Every algorithm × override value × seed batch becomes one job."""
    jobs = small_jobs()
    assert len(jobs) == 2 * 2 * 2
    assert {j.seeds for j in jobs} == {(0, 1), (2,)}
    assert {dict(j.overrides)["tau_min"] for j in jobs} == {0.01, 0.2}


def test_sweep_results_equal_direct_training_and_are_labelled(tmp_path):
    """A sweep's training log for a job equals train() of the same seeds and config."""
    jobs = small_jobs()
    with cf.ThreadPoolExecutor(2) as ex:
        res = run_sweep(jobs, base=BASE, cache=ResultCache(tmp_path), executor=ex)
    from boxpush import train

    direct = train("team", [0, 1], 2, BASE.replace(tau_min=0.2)).log
    got = res["train"].query("algo == 'team' and tau_min == 0.2 and seed in (0, 1)")
    pd.testing.assert_frame_equal(got.drop(columns=["algo", "label", "tau_min"]).reset_index(drop=True), direct)
    assert set(res["test"].after) == {False, True}


def test_rerun_skips_finished_jobs_and_recomputes_corrupt_ones(tmp_path):
    """Cached jobs are not run again; a damaged entry is detected and recomputed."""
    jobs = small_jobs()[:2]
    cache = ResultCache(tmp_path)
    seen = []
    with cf.ThreadPoolExecutor(1) as ex:
        first = run_sweep(jobs, base=BASE, cache=cache, executor=ex)
        run_sweep(jobs, base=BASE, cache=cache, executor=ex, on_done=lambda j, how: seen.append(how))
        assert seen == ["cached", "cached"]
        victim = sorted(tmp_path.glob("*.npz"))[0]
        victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 2])  # cut short
        seen.clear()
        again = run_sweep(jobs, base=BASE, cache=cache, executor=ex, on_done=lambda j, how: seen.append(how))
    assert sorted(seen) == ["cached", "ran"]
    pd.testing.assert_frame_equal(first["train"], again["train"])


def test_a_failing_job_is_retried_once_then_reported(tmp_path, monkeypatch):
    """A job failing once is retried and succeeds; failing twice raises SweepError naming it."""
    calls = {"single": 0, "team": 0}
    real = sweep.run_job

    def flaky(job, base=None, *rest):  # team always fails, single's first try fails (in any order)
        calls[job.algo] += 1
        if job.algo == "team" or calls["single"] == 1:
            raise RuntimeError("worker lost")
        return real(job, base, *rest)

    monkeypatch.setattr(sweep, "run_job", flaky)
    jobs = make_jobs(["single", "team"], [0], 1)
    seen = []
    with cf.ThreadPoolExecutor(1) as ex, pytest.raises(SweepError, match="team seeds \\[0\\].*worker lost"):
        run_sweep(jobs, base=BASE, cache=ResultCache(tmp_path), executor=ex,
                  on_done=lambda j, how: seen.append((j.algo, how)))
    assert ("single", "retried") in seen and ("team", "failed") in seen
    assert len(list(tmp_path.glob("*.npz"))) == 2  # the good job's result was kept: its training log and its own entry


@pytest.mark.slow
def test_sweep_on_a_dask_local_cluster_equals_the_local_run(tmp_path):
    """The same small sweep on a dask.distributed LocalCluster gives the local results."""
    distributed = pytest.importorskip("distributed")
    jobs = small_jobs()[:4]
    local = run_sweep(jobs, base=BASE, cache=ResultCache(tmp_path / "local"), workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = run_sweep(jobs, base=BASE, cache=ResultCache(tmp_path / "dask"), scheduler=cluster.scheduler_address)
    for name in ("train", "test"):
        pd.testing.assert_frame_equal(local[name], remote[name])


def test_run_job_keeps_the_trained_tables_when_given_a_store(tmp_path):
    """run_job(keep_tables=folder) stores the job's tables under the key the multiverse looks up."""
    from boxpush.io.tablestore import TableStore, tables_key
    from boxpush.study.sweep import Job, run_job

    job = Job("single", (0,), 2, (("max_steps", 20),), test_rounds=1)
    run_job(job, keep_tables=str(tmp_path))
    stored = TableStore(tmp_path).get(tables_key(job))
    assert stored is not None and stored.seeds == (0,) and stored.algo == "single"
    assert tables_key(job) == tables_key(Job("single", (0,), 2, (("max_steps", 20),)))  # tests aside


def test_random_scene_tests_are_part_of_the_job_key_and_fig6_keys_are_unchanged():
    """test_obstacles enters a job's key only when set, so fig6-protocol jobs keep their keys."""
    (fig6,) = make_jobs(["single"], [0], 5, test_rounds=2)
    (rand,) = make_jobs(["single"], [0], 5, test_rounds=2, test_obstacles=11)
    assert "test_obstacles" not in fig6.to_dict() and rand.to_dict()["test_obstacles"] == 11
    assert fig6 != rand


def _counting_train(monkeypatch):
    calls = []
    real = sweep.train

    def counted(algo, seeds, rounds, config):
        calls.append(algo)
        return real(algo, seeds, rounds, config)

    monkeypatch.setattr(sweep, "train", counted)
    return calls


def test_jobs_sharing_a_training_train_once_and_test_its_stored_tables(tmp_path, monkeypatch):
    """Two jobs that differ only in their test rounds train once; the second tests the kept tables."""
    from boxpush.evaluation import evaluate
    from boxpush.training import train

    calls = _counting_train(monkeypatch)
    a = sweep.Job("single", (0, 1), 2, test_rounds=1)
    b = sweep.Job("single", (0, 1), 2, test_rounds=2, test_learn=False)
    with cf.ThreadPoolExecutor(2) as ex:
        out = run_sweep([a, b], base=BASE, cache=ResultCache(tmp_path / "c"), executor=ex,
                        tables=str(tmp_path / "t"))
    assert calls == ["single"] * (len(a.seeds) if sweep.RESULTS_VERSION >= 2 else 1)  # version 2: a piece per seed
    tables = train("single", [0, 1], 2, BASE).tables
    want = evaluate(tables, None, 2, BASE, learn=False)
    got = out["test"].iloc[2:].reset_index(drop=True)  # rows of a (2 seeds x 1 round), then of b
    assert len(out["train"]) == 2 * 2 * 2  # each job's rows of the one training log
    pd.testing.assert_frame_equal(got[list(want.columns)], want, check_dtype=False)


def test_without_a_table_store_a_shared_training_runs_again_and_must_match(tmp_path, monkeypatch):
    """No store: the follower retrains; a log that differs from the cached one is an error, not a result."""
    calls = _counting_train(monkeypatch)
    a = sweep.Job("single", (0,), 2, test_rounds=1)
    b = sweep.Job("single", (0,), 2, test_rounds=2)
    cache = ResultCache(tmp_path)
    with cf.ThreadPoolExecutor(1) as ex:
        run_sweep([a, b], base=BASE, cache=cache, executor=ex)
    assert calls == ["single", "single"]
    real = sweep.train

    def drifting(algo, seeds, rounds, config):
        res = real(algo, seeds, rounds, config)
        res.log["steps"] += 1
        return res

    monkeypatch.setattr(sweep, "train", drifting)
    c = sweep.Job("single", (0,), 2, test_rounds=3)
    with cf.ThreadPoolExecutor(1) as ex, pytest.raises(SweepError, match="another log"):
        run_sweep([c], base=BASE, cache=cache, executor=ex)


@pytest.fixture
def dask_pair(tmp_path):
    """A `dask scheduler` and a two-process `dask worker` on loopback, as a user starts them; yields the address."""
    import json
    import os
    import signal
    import subprocess
    import sys
    import time

    distributed = pytest.importorskip("distributed")
    info = tmp_path / "scheduler.json"
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    procs = [subprocess.Popen([sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(info)], **quiet)]
    try:
        deadline = time.monotonic() + HANG
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(0.2)  # the file is written whole, but give the writer its moment
        address = json.loads(info.read_text())["address"]
        procs.append(subprocess.Popen([sys.executable, "-m", "dask", "worker", address, "--nworkers", "2",
                                       "--nthreads", "1", "--no-dashboard"], **quiet))
        with distributed.Client(address, timeout=HANG) as client:
            client.wait_for_workers(2, timeout=HANG)
        yield address
    finally:
        for p in procs[::-1]:
            os.killpg(p.pid, signal.SIGTERM)
            try:
                p.wait(timeout=HANG)  # dask's processes end at once on SIGTERM; the guard only bounds a hang
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


@pytest.mark.slow
def test_the_sweep_command_runs_on_a_dask_scheduler_and_worker_pair(tmp_path, dask_pair):
    """`python -m boxpush sweep --scheduler ADDR` on a real `dask scheduler`/`dask worker` pair equals --workers 1."""
    import subprocess
    import sys

    args = [sys.executable, "-m", "boxpush", "sweep", "--algo", "single", "team", "--seed", "0", "1", "--rounds",
            "2", "--max-steps", "60", "--seeds-per-job", "1", "--test-rounds", "1"]
    for where, extra in (("local", ["--workers", "1"]), ("dask", ["--scheduler", dask_pair])):
        r = subprocess.run([*args, *extra, "--cache", str(tmp_path / where / "cache"), "--out", str(tmp_path / where)],
                           capture_output=True, text=True, timeout=HANG)
        assert r.returncode == 0, r.stderr
    for name in ("train.csv", "test.csv"):
        assert (tmp_path / "local" / name).read_bytes() == (tmp_path / "dask" / name).read_bytes()


def test_make_reproduce_hands_its_scheduler_to_the_companion():
    """`make reproduce SCHEDULER=tcp://HOST:PORT` runs the companion's experiments with --scheduler on that address."""
    import shutil
    import subprocess
    from pathlib import Path

    assert shutil.which("make"), "make is needed: the README's test command is `make test`"
    top = Path(__file__).resolve().parents[2]
    r = subprocess.run(["make", "-n", "-B", "reproduce", "SCHEDULER=tcp://10.0.0.7:8786"], cwd=top,
                       capture_output=True, text=True, timeout=HANG)
    assert r.returncode == 0, r.stderr
    assert "-m boxpush.study.companion --scale paper --scheduler tcp://10.0.0.7:8786" in r.stdout


SPLIT = """
import json, sys, tempfile
import numpy as np
from boxpush import Config
from boxpush.io.tablestore import TableStore, tables_key
from boxpush.study.sweep import Job, merge_pieces, run_job, split_job

base = Config(max_steps=1500, sync_rounds=2)
job = Job("single", (4, 1, 7), 3, (("tau_min", 0.1),), test_rounds=4, test_before=True, test_obstacles=11)
with tempfile.TemporaryDirectory() as folder:
    whole = run_job(job, base, keep_tables=folder)
    pieces = split_job(job, version=2)
    results = [run_job(p, base, keep_tables=folder) for p in pieces]
    store = TableStore(folder)
    merged, tables = merge_pieces(job, results, [store.get(tables_key(p, base), p, base) for p in pieces])
    own = store.get(tables_key(job, base), job, base)
same_tables = tables.seeds == own.seeds and all(np.array_equal(tables.arrays[n], own.arrays[n]) for n in own.arrays)
print(json.dumps({"train": merged["train"].equals(whole["train"]), "test": merged["test"].equals(whole["test"]),
                  "tables": bool(same_tables), "contacts": int(whole["test"]["contact_steps"].sum()),
                  "rows": len(whole["test"])}))
"""


@pytest.mark.slow
@pytest.mark.parametrize("version", ["2", "1"])
def test_a_job_split_by_seed_merges_into_exactly_the_whole_job_under_version_2(version):
    """merge_pieces of a job's split_job pieces (one seed each) gives run_job's training log, test log
    (before and after training, on random 11-obstacle scenes) and tables bit for bit under results
    version 2; under version 1 (seeds depend on their batch) the merged result differs."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    out = subprocess.run([sys.executable, "-c", SPLIT], capture_output=True, text=True, timeout=HANG,
                         cwd=Path(__file__).resolve().parents[2], env=dict(os.environ, BOXPUSH_RESULTS_VERSION=version))
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["rows"] == 3 * 4 * 2 and got["contacts"] > 0
    if version == "2":
        assert got["train"] and got["test"] and got["tables"]
    else:
        assert not (got["train"] and got["test"] and got["tables"])


def test_a_job_does_not_split_under_results_version_1():
    """split_job refuses results version 1, where a seed's result depends on its batch, and gives one
    job per seed, in order, under version 2."""
    job = sweep.Job("team", (3, 0), 5, test_rounds=1)
    with pytest.raises(ValueError, match="splits by seed only under results version 2"):
        sweep.split_job(job, version=1)
    assert [p.seeds for p in sweep.split_job(job, version=2)] == [(3,), (0,)]


SPLIT_SWEEP = """
import concurrent.futures as cf, json, sys, tempfile
from pathlib import Path
import numpy as np
from boxpush import Config
from boxpush.io.cache import ResultCache
from boxpush.io.tablestore import TableStore, tables_key
from boxpush.study.sweep import Job, run_sweep

base = Config(max_steps=200, sync_rounds=2)
jobs = [Job("single", (3, 0, 2), 2, test_rounds=2, test_before=True, test_obstacles=11),
        Job("single", (3, 0, 2), 2, test_rounds=3),  # the same training, tested otherwise
        Job("team", (1, 4), 2, (("tau_min", 0.1),), test_rounds=1)]
out = {}
with tempfile.TemporaryDirectory() as tmp:
    for split in (False, True):
        folder = Path(tmp) / str(split)
        ran = []
        with cf.ThreadPoolExecutor(4) as ex:
            res = run_sweep(jobs, base=base, cache=ResultCache(folder / "cache"), executor=ex, split=split,
                            tables=str(folder / "tables"), on_done=lambda j, how: ran.append((len(j.seeds), how)))
            again = []
            run_sweep(jobs, base=base, cache=ResultCache(folder / "cache"), executor=ex, split=split,
                      tables=str(folder / "tables"), on_done=lambda j, how: again.append(how))
        store = TableStore(folder / "tables")
        kept = [store.get(tables_key(j, base), j, base) for j in jobs]
        out[split] = {"train": res["train"].to_csv(index=False), "test": res["test"].to_csv(index=False),
                      "tables": [{n: np.asarray(t.arrays[n]).tobytes().hex()[:0] + str(hash(t.arrays[n].tobytes()))
                                  for n in sorted(t.arrays)} for t in kept],
                      "ran": sorted(ran), "again": sorted(set(again))}
print(json.dumps({"same": all(out[True][k] == out[False][k] for k in ("train", "test", "tables")),
                  "ran": out[True]["ran"], "whole": out[False]["ran"], "again": out[True]["again"]}))
"""


@pytest.mark.slow
def test_a_sweep_split_by_seed_gives_the_results_and_tables_of_the_whole_jobs():
    """Under results version 2, run_sweep(split=True) trains each job as one piece per seed and
    merges them: the same training and test logs and the same kept tables as whole jobs (a job
    that shares the training tests the merged tables), and a rerun finds everything cached."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    out = subprocess.run([sys.executable, "-c", SPLIT_SWEEP], capture_output=True, text=True, timeout=HANG,
                         cwd=Path(__file__).resolve().parents[2], env=dict(os.environ, BOXPUSH_RESULTS_VERSION="2"))
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["same"]
    assert got["ran"] == [[2, "ran"], [3, "ran"], [3, "ran"]]  # the jobs, each once (their pieces: the progress's)
    assert got["whole"] == [[2, "ran"], [3, "ran"], [3, "ran"]]
    assert got["again"] == ["cached"]
