"""The pinned environment: requirements.lock, environment.yml and the golden battery agree."""

import importlib.util
import re
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("lock_tool", ROOT / "tools" / "lock.py")
lock_tool = importlib.util.module_from_spec(spec)
spec.loader.exec_module(lock_tool)
LOCK = (ROOT / "requirements.lock").read_text()


@pytest.fixture
def engine(recorded_on) -> dict:
    """The packages whose versions decide the numbers, at the versions the digests were recorded with."""
    return {k: v for k, v in recorded_on.items() if k != "machine"}


def locked(name: str) -> str:
    """The version requirements.lock pins `name` to for CPython 3.11."""
    for pin in lock_tool.pins(LOCK):
        req, _, marker = pin.partition(";")
        if req.split("==")[0].lower() == name and ("3.12" not in marker or "<" in marker):
            return req.split("==")[1].strip()
    raise AssertionError(f"{name} is not in requirements.lock")


def test_every_lock_entry_carries_a_hash():
    """Each pinned requirement in requirements.lock is followed by at least one sha256 hash."""
    blocks = re.split(r"\n(?=[A-Za-z0-9])", LOCK.split("\n", 2)[2])
    pinned = [b for b in blocks if "==" in b.split("\n", 1)[0]]
    assert len(pinned) == len(lock_tool.pins(LOCK)) > 50
    assert all("--hash=sha256:" in b for b in pinned)


def test_environment_yml_is_generated_from_the_lock():
    """environment.yml is exactly what tools/lock.py writes from requirements.lock (`make lock`)."""
    assert (ROOT / "environment.yml").read_text() == lock_tool.environment_yml(LOCK)


def test_the_run_lock_is_generated_from_the_lock():
    """requirements-run.lock (what `make demo` installs) is exactly what tools/lock.py derives from
    requirements.lock and pyproject.toml, and each of its entries is requirements.lock's, hashes and all."""
    run = (ROOT / "requirements-run.lock").read_text()
    deps = lock_tool.project_dependencies((ROOT / "pyproject.toml").read_text())
    assert run == lock_tool.runtime_lock(LOCK, deps)
    full = {text for _, text, _ in lock_tool.blocks(LOCK)}
    entries = lock_tool.blocks(run)
    assert entries and all(text in full for _, text, _ in entries)
    names = {name for name, _, _ in entries}
    assert {"numpy", "numba", "llvmlite", "pymunk", "pandas", "matplotlib", "setuptools"} <= names
    assert not names & {"jupyter", "pytest", "sphinx", "dask", "papermill"}


def test_the_run_lock_follows_what_the_dependencies_need_in_turn():
    """runtime_lock keeps a dependency, what it is "via" for, transitively, and nothing else."""
    text = ("# header\na==1 \\\n    --hash=sha256:aa\n    # via boxpush (pyproject.toml)\n"
            "b==2 \\\n    --hash=sha256:bb\n    # via\n    #   a\n    #   z\n"
            "c_d==3 \\\n    --hash=sha256:cc\n    # via b\n"
            "z==4 \\\n    --hash=sha256:zz\n    # via boxpush (pyproject.toml)\n")
    got = lock_tool.runtime_lock(text, ["A>=1"])
    assert [name for name, _, _ in lock_tool.blocks(got)] == ["a", "b", "c-d"]


def test_pins_parse_requirement_lines_with_and_without_markers():
    """lock.pins keeps `name==version` and its marker, and drops hashes and comments."""
    text = ("# header\nnumpy==2.4.6 ; python_full_version < '3.12' \\\n    --hash=sha256:ab \\\n"
            "    # via pandas\npymunk==7.4.0 \\\n    --hash=sha256:cd\n")
    assert lock_tool.pins(text) == ["numpy==2.4.6 ; python_full_version < '3.12'", "pymunk==7.4.0"]


def test_the_lock_pins_the_engine_at_the_digests_versions(engine):
    """requirements.lock pins numpy, pymunk, numba and llvmlite at the versions the digests were recorded with."""
    for name, recorded in engine.items():
        assert locked(name) == recorded, (f"the lock moved {name} to {locked(name)}: run the digest tests with "
                                          "it and record the versions in tests/conftest.py's RECORDED_ON")


def test_the_projects_venv_runs_the_locked_engine(engine):
    """In the project's .venv (`make venv` installs the lock), numpy, pymunk, numba and llvmlite are the locked ones."""
    if Path(sys.prefix).resolve() != (ROOT / ".venv").resolve():
        pytest.skip(f"not the project's .venv ({sys.prefix})")
    assert {name: version(name) for name in engine} == engine


def test_pyproject_bounds_the_engine_around_its_tested_versions(engine):
    """pyproject.toml declares pymunk, numba and llvmlite (boxpush.engine.chipmunk imports it) with an upper bound, each
    range holding the tested version, and pymunk's within one minor release (its private API is used)."""
    tomllib = pytest.importorskip("tomllib")
    from packaging.requirements import Requirement

    deps = [Requirement(d) for d in tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]]
    specs = {r.name: r.specifier for r in deps}
    for name in ("pymunk", "numba", "llvmlite"):
        assert name in specs, f"{name} is not declared in pyproject.toml"
        assert engine[name] in specs[name], f"{name} {specs[name]} excludes the tested {engine[name]}"
        assert any(s.operator == "<" for s in specs[name]), f"{name} {specs[name]} has no upper bound"
    major, minor = map(int, engine["pymunk"].split(".")[:2])
    assert f"{major}.{minor + 1}" not in specs["pymunk"] and f"{major}.{minor}.0" in specs["pymunk"]
