"""Tests of boxpush.io.invariants: each cached kind's values checked where the cache reads them."""

import concurrent.futures as cf
import re
import shutil

import numpy as np
import pandas as pd
import pytest

from boxpush.cli.app import main
from boxpush.config import Config
from boxpush.io import invariants as inv
from boxpush.io.archives import read_npz, write_npz
from boxpush.io.cache import DEFAULT_CACHE, RESULT_FORMAT, ResultCache
from boxpush.study import confirmatory, contest
from boxpush.study import multiverse as M
from boxpush.study.sweep import make_jobs, run_sweep, train_key, train_schema


def rewrite(path, frame: str, how: str) -> None:
    """Rewrite a cache entry with one frame's values changed as `how` says; its key, schema and
    checksums honestly right (as a hand edit, or a writer's bug, leaves them)."""
    meta, arrays = read_npz(path, RESULT_FORMAT, "cached result", finite=False)
    meta.pop("arrays")
    col = {k.removeprefix(frame + "."): k for k in arrays if k.startswith(frame + ".")}
    if how == "steps negated":
        arrays[col["steps"]] = -arrays[col["steps"]]
    elif how == "final distance NaN":
        arrays[col["final_distance"]] = np.where(np.arange(len(arrays[col["steps"]])) == 3, np.nan,
                                                 arrays[col["final_distance"]])
    elif how == "maps shifted out of the family":
        arrays[col["map"]] = arrays[col["map"]] + 1_000
    elif how == "seed 9's rows replaced by seed 0's":
        seed = arrays[col["seed"]]
        last, first = np.flatnonzero(seed == seed.max()), np.flatnonzero(seed == seed.min())
        for k in col.values():
            arrays[k] = arrays[k].copy()
            arrays[k][last] = arrays[k][first]
    write_npz(path, arrays, meta)


BREAKS = {"steps negated": "'steps in [1, 5,000]'", "final distance NaN": "'final_distance finite and >= 0'",
          "maps shifted out of the family": "'map among the maps of family 'heldout' it plays",
          "seed 9's rows replaced by seed 0's": "'one row per seed x map x round'"}
"""How a unit's entry is changed (issue's hostile cases) -> the invariant its one line names."""
UNITS = {"single-agent Q (confirmatory)": lambda: confirmatory.plan("paper")[1],
         "R1 (confirmatory)": lambda: [u for u in confirmatory.plan("paper")[1] if u.job.label == "R1"],
         "SQKF (contest)": lambda: contest.sqkf_plan("paper")[1]}
"""Committed units, each the first after-training unit learning on of its list."""


def victim(name: str) -> M.TestUnit:
    return next(u for u in UNITS[name]() if u.after and u.learn)


def copied(unit: M.TestUnit, folder) -> ResultCache:
    """A results cache in `folder` holding a copy of `unit`'s committed entry."""
    cache = ResultCache(folder)
    folder.mkdir(exist_ok=True)
    shutil.copy(DEFAULT_CACHE / cache.path(unit.key()).name, folder)
    return cache


@pytest.mark.parametrize("how", sorted(BREAKS))
@pytest.mark.parametrize("name", sorted(UNITS))
def test_a_committed_unit_with_values_its_unit_cannot_make_is_named_and_not_used(tmp_path, capsys, name, how):
    """A committed unit's copy tampered with honest checksums is not read: one line names file and invariant."""
    unit = victim(name)
    cache = copied(unit, tmp_path / "c")
    schema = M.unit_schema(unit)
    assert cache.is_valid(unit.key(), schema)  # the copy as committed passes
    rewrite(cache.path(unit.key()), "test", how)
    assert cache.get(unit.key(), schema) is None
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{cache.path(unit.key()).name} is not used: frame 'test': invariant " in err[0], err
    assert BREAKS[how] in err[0] and re.search(r"e\.g\. row \d+: seed = \d+, map = -?\d+, round = \d+", err[0]), err


def test_the_studies_list_a_tampered_unit_as_missing(tmp_path):
    """The confirmatory study and the SQKF verdict count a tampered unit as not in the cache (to recompute)."""
    for name, missing in (("R1 (confirmatory)", confirmatory.missing), ("SQKF (contest)", contest.missing)):
        unit = victim(name)
        cache = copied(unit, tmp_path / name.split()[0])
        before = missing("paper", cache=cache)
        rewrite(cache.path(unit.key()), "test", "steps negated")
        assert unit not in before and set(missing("paper", cache=cache)) == set(before) | {unit}


def test_verdict_refuses_a_tampered_confirmatory_unit_with_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    """`verdict` (version-2 rules, nothing recomputed) refuses a confirmatory unit with negated steps: exit 2."""
    cache = ResultCache(tmp_path / "c")
    cache.folder.mkdir()
    units = M.plan("paper", decisions=["baseline"])[1] + confirmatory.plan("paper")[1]
    for u in units:
        shutil.copy(DEFAULT_CACHE / cache.path(u.key()).name, cache.folder)
    for module in (M, confirmatory):
        monkeypatch.setattr(module, "default_cache", lambda scale: cache.folder)
    tampered = victim("single-agent Q (confirmatory)")
    rewrite(cache.path(tampered.key()), "test", "steps negated")
    assert main(["verdict", "--scale", "paper", "--decision", "baseline"]) == 2
    err = [line for line in capsys.readouterr().err.strip().splitlines() if not line.startswith("[")]
    named = [line for line in err if "is not used" in line]
    assert named and all(cache.path(tampered.key()).name in line and "'steps in [1, 5,000]'" in line for line in named)
    assert "held-out family" in err[-1] and "1 test unit(s) not in the results cache" in err[-1], err


JOB = make_jobs(["single"], [0, 1], 3, seeds_per_job=2, test_rounds=2, test_before=True)[0]
BASE = Config(max_steps=40)


@pytest.mark.parametrize("frame, how", [("train", "steps negated"), ("train", "final distance NaN"),
                                        ("train", "seed 9's rows replaced by seed 0's"),
                                        ("test", "steps negated"), ("test", "seed 9's rows replaced by seed 0's")])
def test_a_sweep_recomputes_a_tampered_entry_and_gets_the_same_results(tmp_path, capsys, frame, how):
    """A sweep's training or test entry with broken values is named in one line and recomputed, bit for bit."""
    cache = ResultCache(tmp_path)
    with cf.ThreadPoolExecutor(1) as ex:
        first = run_sweep([JOB], base=BASE, cache=cache, executor=ex)
    key = train_key(JOB, BASE) if frame == "train" else next(p for p in tmp_path.glob("*.npz")
                                                             if p != cache.path(train_key(JOB, BASE)))
    path = cache.path(key) if frame == "train" else key
    rewrite(path, frame, how)
    seen = []
    with cf.ThreadPoolExecutor(1) as ex:
        again = run_sweep([JOB], base=BASE, cache=cache, executor=ex, on_done=lambda j, h: seen.append(h))
    err = capsys.readouterr().err.strip().splitlines()
    assert seen == ["ran"] and len(err) == 1 and f"{path.name} is not used: frame {frame!r}: invariant" in err[0], err
    for name in ("train", "test"):
        pd.testing.assert_frame_equal(again[name], first[name])
    assert cache.is_valid(train_key(JOB, BASE), train_schema(JOB, BASE))


def test_a_multiverse_unit_with_broken_values_is_recomputed_bit_for_bit(tmp_path, capsys):
    """`run_plan` recomputes a unit whose maps left its family, naming it, and returns the rounds it first gave."""
    job = M.Job("single", (0, 1), 2, label="tiny")
    unit = M.TestUnit(job, False, "random11", "restart", True, 1, (0, 2))
    base, cache = Config(max_steps=25), ResultCache(tmp_path / "c")
    first = M.run_plan([job], [unit], base=base, cache=cache, workers=0)
    rewrite(cache.path(unit.key(base)), "test", "maps shifted out of the family")
    again = M.run_plan([job], [unit], base=base, cache=cache, workers=0)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invariant 'map among the maps of family 'random11' it plays ([0, 2])'" in err[0], err
    pd.testing.assert_frame_equal(again, first)


FRAME = pd.DataFrame({"seed": [0, 0, 1, 1], "round": [0, 1, 0, 1], "steps": [5, 40, 40, 12],
                      "success": [True, False, False, True], "final_distance": [10.0, 90.0, 41.0, 40.0],
                      "return": [1.0, -2.0, -3.0, 0.5], "contact_steps": [0, 40, 3, 12]})
CHECKS = inv.keyed(("seed", "round"), [
    inv.among("seed", (0, 1), "the seeds its key names"), inv.in_range("round", 0, 1), inv.once(("seed", "round")),
    *inv.round_checks(40, 40.0, FRAME.columns)])


@pytest.mark.parametrize("column, row, value, broken", [
    ("steps", 0, 0, "steps in [1, 40]"), ("steps", 3, 41, "steps in [1, 40]"),
    ("steps", 1, 39, "success exactly when final_distance <= 40, else steps = 40"),
    ("success", 2, True, "success exactly when"), ("final_distance", 0, -1.0, "final_distance finite and >= 0"),
    ("final_distance", 0, np.inf, "final_distance finite"), ("return", 1, np.nan, "return finite"),
    ("contact_steps", 0, 6, "contact_steps <= steps"), ("seed", 3, 2, "seed among the seeds its key names ([0, 1])"),
    ("round", 1, 0, "one row per seed x round"), ("round", 1, 2, "round in [0, 1]")])
def test_each_invariant_names_itself_and_the_first_row_that_breaks_it(column, row, value, broken):
    """One changed value breaks exactly the invariant that says it, reported with the offending row's value."""
    assert inv.problem(FRAME, CHECKS) is None
    bad = FRAME.copy()
    bad.loc[row, column] = value
    got = inv.problem(bad, CHECKS)
    assert got is not None and f"invariant '{broken}" in got and f"{column} = " in got, got
    assert f"e.g. row {row}: seed = {bad['seed'][row]}, round = {bad['round'][row]}" in got, got  # named by its keys
    assert "broken by 1 of 4 rows" in got, got


def test_a_start_distance_must_be_that_of_its_map():
    """`looked_up` flags a row whose value is not its key's in the table, bit for bit."""
    check = inv.looked_up("start_distance", "map", {0: 300.5, 1: 412.25}, "that of its map")
    frame = pd.DataFrame({"map": [0, 1, 1], "start_distance": [300.5, 412.25, 412.25 + 1e-9]})
    assert inv.problem(frame, [check]) == ("invariant 'start_distance that of its map' broken by 1 of 3 rows, "
                                           "e.g. row 2: map = 1, start_distance = 412.250000001")


def test_verdict_refuses_when_a_baseline_unit_is_tampered_though_other_decisions_are_complete(
        tmp_path, monkeypatch, capsys):
    """A multiverse baseline unit with broken values is named, and the verdict refuses (exit 2) to judge without it."""
    cache = ResultCache(tmp_path / "c")
    cache.folder.mkdir()
    units = M.plan("paper", decisions=["baseline", "3x training"])[1]
    for u in units:
        shutil.copy(DEFAULT_CACHE / cache.path(u.key()).name, cache.folder)
    monkeypatch.setattr(M, "default_cache", lambda scale: cache.folder)
    tampered = next(u for u in units if u.job.label == "baseline" and u.after)
    rewrite(cache.path(tampered.key()), "test", "final distance NaN")
    assert main(["verdict", "--scale", "paper", "--rules", "v1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and cache.path(tampered.key()).name in err[0] and "'final_distance finite" in err[0], err
    assert "the decision 'baseline', which every other is compared with, is not (validly) computed" in err[1], err


def test_a_tampered_probe_entry_is_named_and_its_rate_unknown(tmp_path, capsys):
    """The mechanism study's probe counts with more non-greedy actions than actions are not read: no noise rate."""
    from boxpush.study import why

    cache = ResultCache(tmp_path)
    keys = [k for k, schema in why.analysis_keys("paper").items() if "probe" in schema]
    assert len(keys) == 1 and why.measured_noise(cache=ResultCache(DEFAULT_CACHE), cached_only=True) is not None
    shutil.copy(DEFAULT_CACHE / cache.path(keys[0]).name, tmp_path)
    change(cache.path(keys[0]), "probe.non_greedy", lambda a, arrays: arrays["probe.actions"] + 1)
    assert why.measured_noise(cache=cache, cached_only=True) is None
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invariant 'non_greedy <= actions'" in err[0] and "seed = 0" in err[0], err


def change(path, column: str, how) -> None:
    """Rewrite one column of a cache entry as ``how(column's array, all arrays)``, checksums honest."""
    meta, arrays = read_npz(path, RESULT_FORMAT, "cached result", finite=False)
    meta.pop("arrays")
    arrays[column] = how(arrays[column], arrays)
    write_npz(path, arrays, meta)


@pytest.mark.parametrize("kind, column, how, broken", [
    ("coverage", "pairs never tried", lambda a, _: a + 1.0, "'pairs never tried in [0.0, 1.0]'"),
    ("coverage", "seed", lambda a, _: np.zeros_like(a), "'one row per seed'"),
    ("tries", "to", lambda a, _: a[::-1].copy(), "'to the end of its bin'"),
    ("stillness", "at rest", lambda a, arrays: arrays["stillness.steps"] + 1, "'at rest <= steps'"),
    ("stillness", "map", lambda a, _: a + 6, "'map among the first 6 maps of random11"),
])
def test_a_tampered_mechanism_analysis_is_named_by_its_invariant(tmp_path, capsys, kind, column, how, broken):
    """A committed coverage, tries or stillness entry with values its analysis cannot make is not read."""
    from boxpush.study import why

    key, schema = next((k, s) for k, s in why.analysis_keys("paper").items() if kind in s)
    cache = ResultCache(tmp_path)
    shutil.copy(DEFAULT_CACHE / cache.path(key).name, tmp_path)
    assert cache.is_valid(key, schema)
    change(cache.path(key), f"{kind}.{column}", how)
    assert not cache.is_valid(key, schema)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"frame {kind!r}: invariant {broken}" in err[0], err


def test_a_lenient_trace_whose_temperatures_vanish_where_rows_were_updated_is_named(tmp_path, capsys):
    """A committed Lenient Q trace with a NaN mean temperature beside updated rows is not read (the probe reruns)."""
    from boxpush.study import lenient

    setting = lenient.LENIENT_PROBES["defaults"]
    key = lenient.lenient_key(setting)[0]
    cache = ResultCache(tmp_path)
    shutil.copy(DEFAULT_CACHE / cache.path(key).name, tmp_path)
    assert cache.is_valid(key, lenient.trace_schema(setting))
    change(cache.path(key), "trace.mean T", lambda a, _: np.where(np.arange(len(a)) == 5, np.nan, a))
    assert not cache.is_valid(key, lenient.trace_schema(setting))
    err = capsys.readouterr().err.strip().splitlines()
    want = "finite exactly where rows were updated' broken by 1 of 30 rows, e.g. row 5: rounds = 600"
    assert len(err) == 1 and want in err[0], err
