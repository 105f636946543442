"""Hostile input at the package's trust boundaries (issue 26): what a plugin learner returns,
what a cache entry holds, values of the wrong type, a verdict without its comparison
decision, and a read-only install. Each case ends in one clear error line (exit 2 from the
CLI), in a recomputation, or reads back identical."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import boxpush
from boxpush import Config, ConfigError, SingleQ, learner_names, register_learner, registry
from boxpush.config import BOOL_FIELDS, as_int, check_seeds, is_int
from boxpush.env import BoxPushingEnv
from boxpush.training import _streams

PACKAGE = Path(boxpush.__file__).resolve().parent


# --------------------------------------------------------------------------- read-only install


def test_a_read_only_install_imports_and_compiles_without_a_cache(tmp_path):
    """With the package folder, NUMBA_CACHE_DIR and HOME unwritable, import, --version and a kernel
    work, after one warning line (no cache)."""
    # As root, permission bits do not stop a write; a regular file where a folder should be does:
    # the package's __pycache__, HOME and NUMBA_CACHE_DIR's parent are files.
    shutil.copytree(PACKAGE, tmp_path / "pkg" / "boxpush", ignore=shutil.ignore_patterns("__pycache__"))
    (tmp_path / "pkg" / "boxpush" / "__pycache__").write_text("")
    (tmp_path / "home").write_text("")
    env = os.environ | {"HOME": str(tmp_path / "home"), "NUMBA_CACHE_DIR": str(tmp_path / "home" / "numba"),
                        "PYTHONPATH": str(tmp_path / "pkg"), "MPLCONFIGDIR": str(tmp_path / "home" / "mpl")}
    env.pop("BOXPUSH_JIT_CACHE", None)
    code = ("import numpy as np, boxpush, boxpush.jitcache as j\n"
            "from boxpush import kernels\n"
            "out = np.zeros(1)\n"
            "kernels.goal_distance(np.zeros((1, 2)), np.array([[3.0, 4.0]]), out)\n"
            "print(boxpush.__file__, j.CACHE, out[0])\n")
    got = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=tmp_path)
    assert got.returncode == 0, got.stderr
    assert got.stdout.split() == [str(tmp_path / "pkg" / "boxpush" / "__init__.py"), "False", "5.0"]
    warnings = got.stderr.strip().splitlines()
    assert len(warnings) == 1 and "compiling them without one" in warnings[0], got.stderr
    got = subprocess.run([sys.executable, "-m", "boxpush", "--version"], env=env, capture_output=True, text=True,
                         cwd=tmp_path)
    assert got.returncode == 0 and got.stdout.startswith("boxpush "), got.stderr
    assert len(got.stderr.strip().splitlines()) == 1


# --------------------------------------------------------------------------- types


@pytest.mark.parametrize("value", ["no", None, 2, 0, 1, np.bool_(True), "false"])
def test_config_bool_fields_take_only_real_bools(value):
    """A Config yes/no field refuses "no", None, 2, 0/1 and numpy bools with one message."""
    assert BOOL_FIELDS == ("tau_reset_each_round",)
    with pytest.raises(ConfigError, match="tau_reset_each_round .* must be true or false"):
        Config(tau_reset_each_round=value)
    assert Config(tau_reset_each_round=False).tau_reset_each_round is False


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
def registry_copy(monkeypatch):
    """The learner registry, restored after the test."""
    monkeypatch.setattr(registry, "_LEARNERS", dict(registry._LEARNERS))
    return registry


def test_registering_an_instance_or_a_function_is_refused(registry_copy):
    """Only a class registers as a learner: an instance (training would fail later) or a function is refused."""
    config = Config()
    instance = SingleQ(config, 1, _streams([0], config)[1])
    with pytest.raises(TypeError, match="instance of SingleQ, not a class"):
        register_learner("inst", instance)
    with pytest.raises(TypeError, match="not a class"):
        register_learner("func", lambda *a, **k: instance)
    assert "inst" not in registry._LEARNERS and "func" not in registry._LEARNERS


@pytest.mark.parametrize("name", ["ok\n", "ok\n\n", "\nok", "ok "])
def test_a_learner_name_must_match_whole(registry_copy, name):
    """A learner name with a trailing newline (which `$` would let through) is refused."""
    with pytest.raises(ValueError, match="invalid"):
        register_learner(name, type("Plug", (SingleQ,), {}))


def test_a_broken_entry_point_is_skipped_with_one_warning(registry_copy, capsys):
    """An installed package's entry point that loads an instance, or fails to load, is skipped with one
    line each; the other learners stay usable."""
    from importlib.metadata import EntryPoint

    eps = [EntryPoint("broken", "no_such_module_xyz:Learner", registry.ENTRY_POINT_GROUP),
           EntryPoint("instance", "boxpush.registry:_NAME", registry.ENTRY_POINT_GROUP),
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
