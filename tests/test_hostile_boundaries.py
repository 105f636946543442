"""Hostile input at the package's trust boundaries (issue 26): what a plugin learner returns,
what a cache entry holds, values of the wrong type, a verdict without its comparison
decision, and a read-only install. Each case ends in one clear error line (exit 2 from the
CLI), in a recomputation, or reads back identical."""

import concurrent.futures as cf
import json
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import boxpush
import boxpush.study.sweep as sweep_module
from boxpush import Config, ConfigError, SingleQ, TeamQ, learner_names, register_learner, train
from boxpush.cli.app import main
from boxpush.config import BOOL_FIELDS, as_int, check_seeds, is_int
from boxpush.env import BoxPushingEnv
from boxpush.io.archives import array_spec, read_npz
from boxpush.io.cache import DEFAULT_CACHE, RESULT_FORMAT, ResultCache, entry_key
from boxpush.io.tablestore import TableStore
from boxpush.learners import LearnerError, LearnerTypeError, registry
from boxpush.study import confirmatory, experiments
from boxpush.study import multiverse as M
from boxpush.study.sweep import job_schema, make_jobs, run_sweep, train_key, train_schema
from boxpush.training import seed_streams

PACKAGE = Path(boxpush.__file__).resolve().parent


# --------------------------------------------------------------------------- read-only install


def test_a_read_only_install_imports_and_compiles_without_a_cache(tmp_path):
    """With the package folder, NUMBA_CACHE_DIR and HOME unwritable, import, --version and a kernel
    work; the first compile warns once (no cache)."""
    # As root, permission bits do not stop a write; a regular file where a folder should be does:
    # the package's __pycache__, HOME and NUMBA_CACHE_DIR's parent are files.
    shutil.copytree(PACKAGE, tmp_path / "pkg" / "boxpush", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "pkg" / "boxpush" / "__pycache__").write_text("")
    (tmp_path / "home").write_text("")
    env = os.environ | {"HOME": str(tmp_path / "home"), "NUMBA_CACHE_DIR": str(tmp_path / "home" / "numba"),
                        "PYTHONPATH": str(tmp_path / "pkg"), "MPLCONFIGDIR": str(tmp_path / "home" / "mpl")}
    env.pop("BOXPUSH_JIT_CACHE", None)
    code = ("import numpy as np, boxpush, boxpush.engine.jitcache as j\n"
            "from boxpush.engine import kernels\n"
            "out = np.zeros(1)\n"
            "kernels.goal_distance(np.zeros((1, 2)), np.array([[3.0, 4.0]]), out)\n"
            "print(boxpush.__file__, j.cache_enabled(), out[0])\n")
    got = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tmp_path)
    assert got.returncode == 0, got.stderr
    assert got.stdout.split() == [str(tmp_path / "pkg" / "boxpush" / "__init__.py"), "False", "5.0"]
    warnings = got.stderr.strip().splitlines()
    assert len(warnings) == 1 and "compiling them without one" in warnings[0], got.stderr
    got = subprocess.run([sys.executable, "-m", "boxpush", "--version"], env=env, capture_output=True, text=True,
                         cwd=tmp_path)
    assert got.returncode == 0 and got.stdout.startswith("boxpush "), got.stderr
    assert got.stderr == ""  # nothing compiled, so no warning


# --------------------------------------------------------------------------- types


@pytest.mark.parametrize("value", ["no", None, 2, 0, 1, np.bool_(True), "false"])
def test_config_bool_fields_take_only_real_bools(value):
    """A Config yes/no field (its own, or a learner's switch) refuses "no", None, 2, 0/1 and numpy bools with
    one message."""
    from boxpush.learners.sqkf import SqkfParams

    assert BOOL_FIELDS == ("tau_reset_each_round",)
    for name in BOOL_FIELDS:
        with pytest.raises(ConfigError, match=f"{name} .* must be true or false"):
            Config(**{name: value})
        assert getattr(Config(**{name: False}), name) is False
    for name in ("sqkf_sequential", "sqkf_kalman", "sqkf_exclusive"):  # checked when the learner is made
        with pytest.raises(ConfigError, match=f"{name} .* must be true or false"):
            registry.check_config(Config(algorithm="sqkf", params={name: value}))
        assert getattr(SqkfParams.of(Config(params={name: False})), name.removeprefix("sqkf_")) is False


def test_the_integer_helper_refuses_bools_floats_and_strings_and_keeps_numpy_integers_as_ints():
    """`as_int` is the package's one "integer, not bool" test; Config stores NumPy integers as ints."""
    for v in (True, False, np.bool_(False), 2.0, 2.7, "3", None, np.array([3]), np.float64(3)):
        assert as_int(v) is None and not is_int(v), v
    for v in (3, np.int8(3), np.uint64(3), np.array(3)):
        assert as_int(v) == 3 and type(as_int(v)) is int, v
    c = Config(max_steps=np.int64(30), n_obstacles_train=(np.int32(1), 4))
    assert type(c.max_steps) is int and all(type(k) is int for k in c.n_obstacles_train)
    with pytest.raises(ConfigError, match="max_steps"):
        Config(max_steps=True)
    with pytest.raises(ConfigError, match="seed"):
        check_seeds([True])


@pytest.fixture
def registry_copy():
    """The learner registry, restored after the test."""
    with registry.temporary_registrations():
        yield registry


def test_registering_an_instance_or_a_function_is_refused(registry_copy):
    """Only a class registers as a learner: an instance (training would fail later) or a function is refused."""
    config = Config()
    instance = SingleQ(config, 1, seed_streams([0], config)[1])
    with pytest.raises(TypeError, match="instance of SingleQ, not a class"):
        register_learner("inst", instance)
    with pytest.raises(TypeError, match="not a class"):
        register_learner("func", lambda *a, **k: instance)
    assert not registry.is_learner("inst") and not registry.is_learner("func")


@pytest.mark.parametrize("name", ["ok\n", "ok\n\n", "\nok", "ok "])
def test_a_learner_name_must_match_whole(registry_copy, name):
    """A learner name with a trailing newline (which `$` would let through) is refused."""
    with pytest.raises(ValueError, match="invalid"):
        register_learner(name, type("Plug", (SingleQ,), {}))


def test_a_broken_entry_point_is_skipped_with_one_warning(registry_copy, capsys):
    """An installed package's entry point that loads an instance, or fails to load, is skipped with one
    line each (the instance: a string); the other learners stay usable."""
    from importlib.metadata import EntryPoint

    eps = [EntryPoint("broken", "no_such_module_xyz:Learner", registry.ENTRY_POINT_GROUP),
           EntryPoint("instance", "boxpush.learners.registry:ENTRY_POINT_GROUP", registry.ENTRY_POINT_GROUP),
           EntryPoint("plugged", "boxpush.learners.hysteretic_q:HystereticQ", registry.ENTRY_POINT_GROUP)]
    registry.register_entry_points(eps)
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and "'broken'" in lines[0] and "'instance'" in lines[1] and "not a class" in lines[1]
    assert "plugged" in learner_names() and "broken" not in learner_names()


@pytest.mark.parametrize("action", [2.7, "3", True, np.bool_(False), 6, -1, np.float64(3.0), None, 2**40])
def test_the_pettingzoo_env_refuses_actions_that_are_not_integers_0_to_5(action):
    """The env refuses 2.7, "3", bools and out-of-range actions instead of playing them as integers."""
    env = BoxPushingEnv(n_robots=2)
    env.reset(seed=0)
    before = env.scene, env.steps
    with pytest.raises(ValueError, match=r"robot_0: .* not in Discrete\(6\)"):
        env.step({"robot_0": action, "robot_1": 0})
    assert (env.scene, env.steps) == before
    env.step({"robot_0": np.int64(3), "robot_1": np.array(2)})  # NumPy integers (what sample() gives) play
    assert env.steps == 1


# --------------------------------------------------------------------------- a plugin learner's actions

BAD_ACTIONS = {
    "past_the_row": (lambda a: np.full_like(a, 6), LearnerError, "action 6, outside 0..5"),
    "minus_one": (lambda a: a * 0 - 1, LearnerError, "action -1, outside 0..5"),
    "huge": (lambda a: a + 2**40, LearnerError, r"action 10995116277\d\d, outside 0..5"),
    "short_batch": (lambda a: a[:-1], LearnerError, r"shape \(1, 3\)"),
    "flat": (lambda a: a[:, 0], LearnerError, r"shape \(2,\)"),
    "nan": (lambda a: np.full(a.shape, np.nan), LearnerTypeError, "float64 values"),
    "floats": (lambda a: a + 0.5, LearnerTypeError, "float64 values"),
    "bools": (lambda a: a > 2, LearnerTypeError, "bool values"),
    "none": (lambda a: None, LearnerTypeError, "NoneType None"),
    "text": (lambda a: a.astype(str), LearnerTypeError, "<U21 values"),
}


def plugin(name: str, change, base=SingleQ) -> type:
    """Register a learner that acts as `base` and then changes its actions with `change`."""

    class Plugin(base):
        def act(self, s, active):
            return change(super().act(s, active))

    return register_learner(name, Plugin)


@pytest.mark.parametrize("case", sorted(BAD_ACTIONS))
def test_a_plugin_learners_bad_actions_are_refused_before_any_kernel_reads_them(registry_copy, case):
    """6, -1, 2**40, a short or flat batch, NaN, floats, bools, None or text from `act` is one clear error
    naming the learner, not a write past a table, a crash or a numba page."""
    change, error, message = BAD_ACTIONS[case]
    plugin(case, change)
    with pytest.raises(error, match=f"learner '{case}' .*act returned {message}"):
        train(case, [0, 1], rounds=1, config=Config(max_steps=5))
    assert issubclass(error, ValueError)  # the CLI's one-line errors


def test_a_plugin_learners_bad_actions_from_the_cli_exit_2_with_one_line(registry_copy, tmp_path, capsys):
    """`train --algo` a learner returning action 6: exit 2, one line on stderr naming it."""
    plugin("past_the_row", lambda a: np.full_like(a, 6), base=TeamQ)
    code = main(["train", "--algo", "past_the_row", "--rounds", "1", "--max-steps", "5", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "learner 'past_the_row'" in err[0] and "action 6" in err[0], err


def test_integer_actions_of_another_dtype_or_a_list_play_as_int64(registry_copy):
    """Valid actions as int32 or a nested list play exactly as the int64 ones do."""
    plugin("as_int32", lambda a: a.astype(np.int32))
    plugin("as_list", lambda a: a.tolist())
    plugin("as_is", lambda a: a)
    logs = [train(n, [0, 1], rounds=2, config=Config(max_steps=20)).log for n in ("as_is", "as_int32", "as_list")]
    assert logs[0].equals(logs[1]) and logs[0].equals(logs[2])


def _user_kernels():
    """Compiled act and learn kernels of a user's module (they would write action 5 everywhere)."""
    import numba

    @numba.njit
    def act(s, active, u, out, *rest):
        out[:] = 5

    @numba.njit
    def learn(s, a, r, s2, terminal, active, u, *rest):
        pass

    from boxpush.engine.fused import Kernels

    return Kernels(act, learn)


def test_a_user_learners_own_fused_loop_gives_way_to_the_checked_step_by_step_loop(registry_copy):
    """A fused form from outside the package is not run (its actions would reach the kernels unchecked);
    the step-by-step loop computes the same as the package's own fused loop."""

    class OwnLoop(SingleQ):
        def fused_step(self):
            return _user_kernels(), ()

    register_learner("own_loop", OwnLoop)
    config = Config(max_steps=30)
    mine, builtin = (train(n, [0, 1], rounds=2, config=config) for n in ("own_loop", "single"))
    assert mine.log.equals(builtin.log) and mine.tables.q.tobytes() == builtin.tables.q.tobytes()


# --------------------------------------------------------------------------- verdict without its baseline


def test_verdict_for_one_decision_always_includes_the_baseline_and_says_so(tmp_path, capsys):
    """`verdict --decision X` judges X against the baseline as `--decision baseline --decision X` does
    (same verdicts, a headline), and says it added the baseline."""
    args = ["verdict", "--rules", "v1", "--scale", "paper", "--decision", "3x training"]
    assert main([*args, "--out", str(tmp_path / "alone")]) == 0
    out = capsys.readouterr().out
    flat = " ".join(out.split())  # the line is wrapped at 100 columns
    assert "decisions: baseline, 3x training ('baseline' added: every decision is compared with it)" in flat
    assert "single improves    steps" in out  # the headline table is not empty
    assert main([*args, "--decision", "baseline", "--out", str(tmp_path / "both")]) == 0
    assert "added" not in capsys.readouterr().out
    alone, both = (pd.read_csv(tmp_path / d / "verdicts.csv") for d in ("alone", "both"))
    assert set(alone["decision"]) == {"baseline", "3x training"}
    assert alone.equals(both)


def test_the_multiverse_verdicts_refuse_a_log_without_the_baseline():
    """`multiverse.verdicts` of a log that lacks the baseline is refused with one message, not judged
    against nothing."""
    log = M.run_multiverse("paper", decisions=["baseline", "tau never restarts"], workers=0)
    with pytest.raises(ValueError, match="not 'baseline', which each of them is compared with"):
        M.verdicts(log[log["decision"] != "baseline"])


# --------------------------------------------------------------------------- cache entries


def write_entry(path: Path, arrays: dict, meta: dict) -> None:
    """An entry as `archives.write_npz` writes it (honest checksums), but of any dtype, text included."""
    arrays = {k: np.ascontiguousarray(a) for k, a in arrays.items()}
    meta = dict(meta) | {"arrays": {k: array_spec(a) for k, a in arrays.items()}}
    entries = {"metadata": np.array(json.dumps(meta, sort_keys=True))} | arrays
    with zipfile.ZipFile(path, "w") as zf:
        for name, a in entries.items():
            with zf.open(name + ".npy", "w") as member:
                np.lib.format.write_array(member, a, allow_pickle=False)


def tamper(path: Path, frame: str, how: str) -> None:
    """Rewrite a cache entry, key and checksums right, with one frame changed as `how` says."""
    meta, arrays = read_npz(path, RESULT_FORMAT, "cached result", finite=False)
    meta.pop("arrays")
    cols = meta["columns"][frame]
    steps = f"{frame}.steps"
    if how == "short column":
        arrays[steps] = arrays[steps][:-1]
    elif how == "2-D column":
        arrays[steps] = np.stack([arrays[steps]] * 2, axis=1)
    elif how == "text column":
        arrays[steps] = arrays[steps].astype(str)
    elif how == "float column":
        arrays[steps] = arrays[steps] + 0.5
    elif how == "rows missing":
        arrays = {k: a[:-1] if k.startswith(frame + ".") else a for k, a in arrays.items()}
    elif how == "column missing":
        cols.remove("steps")
        del arrays[steps]
    elif how == "columns swapped":
        cols[0], cols[1] = cols[1], cols[0]
    elif how == "another frame":
        meta["columns"] = {"other": cols}
        arrays = {k.replace(frame + ".", "other.", 1): a for k, a in arrays.items()}
    write_entry(path, arrays, meta)


TAMPERS = {"short column": "differ in length", "2-D column": r"steps has shape \(\d+, 2\)",
           "text column": r"steps is <U\d+, its job makes int64",
           "float column": "steps is float64, its job makes int64",
           "rows missing": r"has \d+ rows, its job makes", "column missing": "has columns",
           "columns swapped": "has columns", "another frame": r"holds frames \['other'\]"}
"""How an entry is changed -> what the one line says of it."""
JOB = make_jobs(["single"], [0, 1], 2, seeds_per_job=2, test_rounds=1, test_before=True)[0]
SWEEP_BASE = Config(max_steps=60)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A one-job sweep's cache folder (a training entry and the job's test entry) and its results."""
    folder = tmp_path_factory.mktemp("cache")
    with cf.ThreadPoolExecutor(1) as ex:
        res = run_sweep([JOB], base=SWEEP_BASE, cache=ResultCache(folder), executor=ex)
    return folder, res


@pytest.mark.parametrize("how", sorted(TAMPERS))
@pytest.mark.parametrize("frame", ["train", "test"])
def test_a_cache_entry_that_is_not_what_its_job_makes_is_reported_and_recomputed(swept, tmp_path, capsys, frame,
                                                                                   how):
    """A short, 2-D, text or float column, missing rows or columns, or another frame under the right key
    and checksums: one line naming the entry, the job runs again, the results are the same."""
    folder, first = swept
    cache = ResultCache(tmp_path / "c")
    shutil.copytree(folder, cache.folder)
    base_key = entry_key(JOB.to_dict(), JOB.config(SWEEP_BASE).to_dict())
    key = train_key(JOB, SWEEP_BASE) if frame == "train" else base_key
    tamper(cache.path(key), frame, how)
    seen = []
    with cf.ThreadPoolExecutor(1) as ex:
        again = run_sweep([JOB], base=SWEEP_BASE, cache=cache, executor=ex, on_done=lambda j, h: seen.append(h))
    err = capsys.readouterr().err.strip().splitlines()
    assert seen == ["ran"]
    assert len(err) == 1 and f"{cache.path(key).name} is not used: " in err[0], err
    assert re.search(TAMPERS[how], err[0]), err
    for name in ("train", "test"):
        pd.testing.assert_frame_equal(again[name], first[name])
    assert cache.is_valid(key, train_schema(JOB, SWEEP_BASE) if frame == "train" else job_schema(JOB, SWEEP_BASE))


def test_a_foreign_entry_in_the_cache_folder_does_not_break_a_sweep(swept, tmp_path):
    """An unrelated entry (any job, text steps, 2-D arrays) beside the real ones: a sweep with work runs."""
    cache = ResultCache(tmp_path / "c")
    cache.folder.mkdir()
    for i, job in enumerate([{"algo": "single", "overrides": [[{"a": 1}, 2]], "rounds": 1},
                             {"algo": "single", "overrides": [], "rounds": 1}, ["not", "a", "job"]]):
        arrays = {"train.steps": np.array(["1", "2"]) if i == 1 else np.ones((2, 2), np.int64)}
        write_entry(cache.folder / f"foreign{i}.npz", arrays,
                    {"format": RESULT_FORMAT, "format_version": 1, "key": "x", "job": job, "config": {"max_steps": 5},
                     "columns": {"train": ["steps"]}})
    with cf.ThreadPoolExecutor(1) as ex:
        res = run_sweep([JOB], base=SWEEP_BASE, cache=cache, executor=ex)
    pd.testing.assert_frame_equal(res["train"], swept[1]["train"])


def test_stored_tables_of_another_job_are_reported_and_trained_again(tmp_path, capsys):
    """Tables of other seeds under a job's store key are not tested: one line, the job trains again."""
    store = TableStore(tmp_path / "tables")
    other = train("single", [5, 6], 2, SWEEP_BASE).tables
    store.put(train_key(JOB, SWEEP_BASE), other)
    assert store.get(train_key(JOB, SWEEP_BASE)) is not None  # readable: only the job's check refuses it
    assert store.get(train_key(JOB, SWEEP_BASE), JOB, SWEEP_BASE) is None
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "tables of another seeds" in err[0]
    mine = sweep_module.run_job(JOB, SWEEP_BASE, str(store.folder), trained=True)
    assert "train" in mine  # trained again, not tested from the other job's tables
    assert store.get(train_key(JOB, SWEEP_BASE), JOB, SWEEP_BASE) is not None


def test_committed_cache_entries_all_pass_their_jobs_schema():
    """Every entry of data/cache reads back through its job's schema and the invariants of its values (units,
    trainings, study jobs, the confirmatory study's, the mechanism study's and its analyses)."""
    cache, base = ResultCache(DEFAULT_CACHE), Config()
    jobs, units = M.plan("paper", config=base)
    jobs += M.plan("quick", config=base)[0]
    held_jobs, held_units = confirmatory.plan("paper")  # the version-2 study on the held-out family
    jobs, units = jobs + held_jobs, units + held_units
    # the mechanism study (notebook 10) with its paper-scale points, the SQKF verdict's training, the tuning trials
    from boxpush.study import contest, lenient, why

    for w_jobs, w_units in (why.plan("paper", cache=cache), why.paper_points("paper")):
        jobs, units = jobs + w_jobs, units + w_units
    analyses = why.analysis_keys("paper", cache=cache)
    assert all(cache.is_valid(key, schema) for key, schema in analyses.items() if cache.path(key).exists())
    read = {cache.path(key).name for key in analyses if cache.path(key).exists()}
    read |= {cache.path(lenient.lenient_key(setting)[0]).name for setting in lenient.LENIENT_PROBES.values()}
    from boxpush.study import rerank

    for c_jobs, c_units in (contest.sqkf_plan("paper"), contest.tuning_plan("paper"),
                           contest.contest_plan("paper"), rerank.plan("paper")):  # computed piece by piece
        jobs += c_jobs
        for u in c_units:
            if cache.path(u.key(base)).exists():
                assert cache.is_valid(u.key(base), M.unit_schema(u, base)), u
                read.add(cache.path(u.key(base)).name)
    for u in units:
        assert cache.is_valid(u.key(base), M.unit_schema(u, base)), u
        read.add(cache.path(u.key(base)).name)
    studies = [j for f in (experiments.study_jobs, experiments.sensitivity_jobs, experiments.robots_jobs,
                           experiments.beyond_jobs) for j in f("paper")]
    for j in jobs + studies:
        for key, schema in ((train_key(j, base), train_schema(j, base)),
                            (entry_key(j.to_dict(), j.config(base).to_dict()), job_schema(j, base))):
            if cache.path(key).exists():
                assert cache.is_valid(key, schema), j
                read.add(cache.path(key).name)
    assert read == {p.name for p in DEFAULT_CACHE.glob("*.npz")}


def test_verdict_without_compute_refuses_a_decision_with_a_tampered_unit(tmp_path, monkeypatch, capsys):
    """Where nothing is recomputed (verdict without --compute), a unit entry that is not what its unit makes
    is named in one line and the decision refused in one line (exit 2), not judged from it."""
    cache = ResultCache(tmp_path / "c")
    cache.folder.mkdir()
    base = Config()
    _, units = M.plan("paper", config=base, decisions=["baseline"])
    for u in units:
        shutil.copy(DEFAULT_CACHE / cache.path(u.key(base)).name, cache.folder)
    monkeypatch.setattr(M, "default_cache", lambda scale: cache.folder)
    victim = cache.path(units[3].key(base))
    tamper(victim, "test", "text column")
    assert main(["verdict", "--scale", "paper", "--decision", "baseline"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and victim.name in err[0] and "test.steps is <U" in err[0], err
    assert "'baseline' not computed at paper scale" in err[1]
