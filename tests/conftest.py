"""Shared test data: synthetic study logs (a fixture, so that every figure and verdict test
draws from the same generator), and the platform on which the bit-for-bit digests were
recorded (tests marked ``digest`` are skipped elsewhere, saying why)."""

import os
import platform
import shutil
import tempfile
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

TABLES_ENV = "BOXPUSH_TABLES"
"""boxpush.io.tablestore.TABLES_ENV, spelled out: importing the store here would load numba
before any test sets its environment (tests/io/test_tablestore.py checks the two agree)."""
OWN_TABLES: list[str] = []
"""The temporary table store this session made (removed at its end), if $BOXPUSH_TABLES was unset."""

RECORDED_ON = {"machine": "x86_64", "numpy": "2.4.6", "pymunk": "7.4.0", "numba": "0.68.1", "llvmlite": "0.50.0"}
"""The platform of every digest in the tests (`tests/test_golden.py`, `tests/engine/test_world.py`,
`tests/test_hostile.py`): the processor architecture and the versions of the four packages
that decide the numbers (the physics, the compiled kernels, the random streams), those of
requirements.lock. Elsewhere the same code may differ in the last bits, so a digest cannot
be compared there; tests/test_golden.py's tolerance test still checks the numbers."""


ONE_WORKER = {"tests/study/test_answer.py": "tests/study/conftest.py::results",
              "tests/study/test_findings.py": "tests/study/conftest.py::results"}
"""Test files that `make test`'s pytest-xdist (``--dist loadfile``) sends to one worker as one
unit, so that their session fixture, named here, is made once: reading the answer's results
(`tests/study/conftest.py`) costs about a CPU-minute."""


def pytest_xdist_make_scheduler(config, log):
    """Under ``--dist loadfile``: a file per worker at a time, except that the files of
    `ONE_WORKER` sharing a fixture go together."""
    if config.getoption("dist") != "loadfile":
        return None
    from xdist.scheduler import LoadFileScheduling

    class SharedFixtureScheduling(LoadFileScheduling):
        def _split_scope(self, nodeid: str) -> str:
            path = super()._split_scope(nodeid)
            return ONE_WORKER.get(path, path)

    return SharedFixtureScheduling(config, log)


def this_platform() -> dict:
    """This machine's architecture and installed versions of the `RECORDED_ON` packages."""
    def installed(name):
        try:
            return version(name)
        except PackageNotFoundError:
            return None

    return {"machine": platform.machine(), **{name: installed(name) for name in RECORDED_ON if name != "machine"}}


HOME_CACHES = {"MPLCONFIGDIR": "matplotlib", "IPYTHONDIR": "ipython", "JUPYTER_RUNTIME_DIR": "jupyter-runtime"}
"""The caches that matplotlib (its font list), IPython (a notebook kernel's history and profile) and
Jupyter (a kernel's connection files) keep in $HOME unless told otherwise, and their folder under
build/home-caches; the Makefile's `test` sets the same (tests/io/test_tablestore.py checks that a run
with them set writes nothing into HOME)."""


def pytest_configure(config):
    # The tests leave the user's home alone: trained tables go to $BOXPUSH_TABLES, which
    # `make test` points under build/; run without it, to a folder of this session's own.
    # (Numba's compiled kernels go beside the package, in the clone: boxpush.engine.jitcache.)
    if not os.environ.get(TABLES_ENV):
        os.environ[TABLES_ENV] = tempfile.mkdtemp(prefix="boxpush-test-tables-")
        OWN_TABLES.append(os.environ[TABLES_ENV])
    build = Path(__file__).resolve().parent.parent / "build" / "home-caches"
    for name, folder in HOME_CACHES.items():
        os.environ.setdefault(name, str(build / folder))
    config.addinivalue_line("markers", "digest: a bit-for-bit digest recorded on RECORDED_ON; skipped elsewhere")
    config.addinivalue_line("markers", "slow: computes quick-scale results, starts a cluster or runs the README's "
                            "examples; `make check` leaves it to `make test`")


def pytest_unconfigure(config):
    for folder in OWN_TABLES:
        shutil.rmtree(folder, ignore_errors=True)


def pytest_runtest_setup(item):
    if item.get_closest_marker("digest"):
        here = this_platform()
        other = {k: here[k] for k in RECORDED_ON if here[k] != RECORDED_ON[k]}
        if other:
            pytest.skip(f"digest recorded on {RECORDED_ON}; this platform differs in {other}")


@pytest.fixture
def both_loops(monkeypatch):
    """both_loops(run): run() with the fused loop, then with the step-by-step one (the fused loop
    switched off for the second call), as (fused, plain)."""
    from boxpush import rounds

    def both(run):
        fused = run()
        with monkeypatch.context() as m:
            m.setattr(rounds, "fused_loop", lambda *a: None)
            plain = run()
        return fused, plain
    return both


@pytest.fixture
def recorded_on() -> dict:
    """The platform the digests were recorded on (`RECORDED_ON`)."""
    return dict(RECORDED_ON)


def _fake_study(single_before=5000.0, single_after=1000.0, team_before=5000.0, team_after=4900.0,
               seeds=6, rounds=8, spread=150.0, seed=0):
    """A study's test and training logs with chosen mean steps per condition."""
    rng = np.random.default_rng(seed)
    test, train_rows = [], []
    means = {("single", False): single_before, ("single", True): single_after,
             ("team", False): team_before, ("team", True): team_after}
    for (algo, after), m in means.items():
        for s in range(seeds):
            centre = m + rng.normal(0, spread)
            for r in range(rounds):
                steps = int(np.clip(centre + rng.normal(0, spread), 1, 5000))
                test.append({"algo": algo, "label": "", "after": after, "team": s, "seed": s, "round": r,
                             "steps": steps, "success": steps < 5000, "return": 0.0, "final_distance": 0.0})
    for algo, (start, end) in {"single": (single_before, single_after), "team": (team_before, team_after)}.items():
        for s in range(seeds):
            for r in range(40):
                steps = int(np.clip(start + (end - start) * r / 39 + rng.normal(0, spread), 1, 5000))
                train_rows.append({"algo": algo, "label": "", "seed": s, "round": r, "steps": steps,
                                   "success": steps < 5000, "return": 0.0, "final_distance": 0.0})
    return {"train": pd.DataFrame(train_rows), "test": pd.DataFrame(test)}


@pytest.fixture
def fake_study():
    """A function making a study's test and training logs with chosen mean steps per condition."""
    return _fake_study


@pytest.fixture
def learner_registry():
    """The learner registry (`boxpush.learners.registry`), left after the test as it was before."""
    from boxpush.learners import registry

    with registry.temporary_registrations():
        yield registry
