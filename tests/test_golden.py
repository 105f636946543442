"""The golden battery: short runs of every built-in learner under every decision the studies
vary, hashed. It pins the results that `cache.RESULTS_VERSION` names (the engine's,
``BOXPUSH_RESULTS_VERSION``: both versions have digests): a change to the code
that alters any of them fails here, and must bump the version (which retires every cached
result) and record the new digests."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from boxpush import Config, fig6_map, train
from boxpush.evaluation import evaluate
from boxpush.io.cache import RESULTS_VERSION

ROOT = Path(__file__).resolve().parents[1]
HANG = 3600  # a hang guard, not a time limit

# sha256 per learner of `battery(algo)`, recorded with the code of commit cafdeb1 (the code
# whose paper-scale results data/cache holds), on conftest.RECORDED_ON (x86_64; numpy 2.4.6,
# pymunk 7.4.0, numba 0.68.1, llvmlite 0.50.0; CPython 3.11): elsewhere the test is skipped.
GOLDEN = {
    1: {"single": "47aaa914bb2775793a2c91e3e39ef0dc9594d1fbcc038648ccccd357647aaa22",
        "team": "607a513b23c0f2ec18216db6f0f9ae142bf79763eedae9d198e846e1990e8b89",
        "distributed": "c297df5a67ad68bbb67d8a55739b74a37cd4f571f177d333e03285731b4303cc",
        "hysteretic": "8bd75dd94bd77f7bf8a40ccc31c16900c58d1c710c0a5373adbaff4056c92554",
        "lenient": "dad89f502a85397b03e7ecbb4819742072295a0bac6fe0c647a34d34e71fdcc5"},
    # results version 2 (BOXPUSH_RESULTS_VERSION=2: one pymunk Space per world, test streams
    # keyed by the training seed), recorded with the code that keyed them so, on the same platform
    2: {"single": "4b3e68b2223c7e6f1c6f3a51a6f72afa287ec58509ddf94c8623fedf5f32e7d2",
        "team": "bf017b95ffaeb8a9115fd842d0bc0fe05ceb14721296832bc367cf684151a607",
        "distributed": "3c8684582e2dea1c731b37e14087a347258777663f2ab9f62537664b0366d9a4",
        "hysteretic": "9648d7b9c8035c918af54358a0f0b7f57deadace80136266d07fca640858768e",
        "lenient": "5d0433b57554908b6a6356c67a5bbe4b3c36ad45ca425d9d4a6cec90c51b9b0a"},
}

VARIANTS = ({}, {"tau_reset_each_round": False}, {"tau_min": 0.1}, {"glie_exponent": 1.0}, {"glie_c": 0.5},
            {"team_tie_break": "random"}, {"l": 30.0}, {"c_f": 0.25})
"""The decisions of the sensitivity study and the multiverse (each a Config override)."""


def battery(algo: str) -> str:
    """Train 2 seeds x 4 rounds of <= 150 steps under every variant; test 2 rounds on fig6 and
    on random 11-obstacle scenes under every exploration mode, learning on and off; hash it all."""
    h = hashlib.sha256()
    for over in VARIANTS:
        config = Config(max_steps=150, sync_rounds=2).replace(**over)
        res = train(algo, [0, 5], rounds=4, config=config)
        h.update(res.log.to_csv(index=False).encode())
        for name in sorted(res.tables.arrays):
            h.update(name.encode())
            h.update(np.ascontiguousarray(res.tables.arrays[name]).tobytes())
        for scene in (fig6_map(), "random"):
            for exploration in ("train", "floor", "greedy"):
                for learn in (True, False):
                    cfg = res.tables.config.replace(n_obstacles_train=(11, 11))
                    ev = evaluate(res.tables, scene, 2, cfg, learn=learn, exploration=exploration)
                    h.update(ev.to_csv(index=False).encode())
    return h.hexdigest()


@pytest.mark.digest
@pytest.mark.parametrize("algo", ["single", "team", "distributed", "hysteretic", "lenient"])
def test_results_are_those_the_results_version_names(algo):
    """Every built-in learner's battery hashes to the digest recorded for RESULTS_VERSION (run it
    with BOXPUSH_RESULTS_VERSION=2 for version 2's)."""
    got = battery(algo)
    assert got == GOLDEN[RESULTS_VERSION].get(algo), (
        f"{algo}: results changed ({got}). If intended, bump cache.RESULTS_VERSION and record the new digests.")


SQKF_GOLDEN = {1: "6edd22205f36f6d20c1c5bc16af32479402cc591da4891be6d0aee25cd1c6f8b",
               2: "1ef510e5185139d171d4f5c3f570528a4a10871b42e9fbe9d7b51e860087b411"}
"""`battery("sqkf")` per results version: version 1's recorded with the commit that added SQKF, on
conftest.RECORDED_ON; a separate entry, so that the digests of `GOLDEN` (results version 1) stay
exactly those of the code whose results data/cache holds."""


@pytest.mark.digest
def test_sqkf_results_are_those_recorded_when_it_was_added():
    """SQKF's battery hashes to the digest recorded when the learner was added."""
    got = battery("sqkf")
    assert got == SQKF_GOLDEN[RESULTS_VERSION], f"sqkf: results changed ({got}); if intended, record the new digest"


# Returns and final distances of 2 seeds x 2 training rounds of 30 steps, recorded on
# conftest.RECORDED_ON. Thirty steps are too few for last-bit differences between platforms
# to grow or to flip a state code, so these must agree anywhere to 1e-6.
SHORT_RUNS = {
    "single": ([4.944723406, 5.928863289, 5.970014327, 8.572092735], [344.245736, 394.71738, 375.641011, 457.423221]),
    "team": ([9.022054948, 9.826311934, 8.549602306, 11.09424676], [334.196624, 388.244795, 368.270801, 450.21706]),
    "distributed": ([5.886852482, 10.742057896, 8.300539836, 10.666564874],
                    [343.271634, 385.4564, 368.982412, 451.439008]),
    "hysteretic": ([5.337483124, 5.915925874, 7.627777261, 8.572092735],
                   [341.21681, 394.757115, 370.904564, 457.423221]),
    "lenient": ([4.177434301, 2.573403796, 7.400396765, 7.475924849], [343.494643, 400.502452, 371.554235, 460.555072]),
    "sqkf": ([3.293509673, 5.952243811, 7.54302301, 7.279017292], [347.333387, 394.999049, 371.146726, 461.117719]),
}


@pytest.mark.parametrize("algo", sorted(SHORT_RUNS))
def test_short_runs_agree_with_the_recorded_numbers_on_any_platform(algo):
    """Every built-in learner's 30-step rounds give the recorded returns and distances to 1e-6, on any platform."""
    log = train(algo, [0, 1], rounds=2, config=Config(max_steps=30)).log
    returns, distances = SHORT_RUNS[algo]
    assert list(log["steps"]) == [30] * 4
    assert list(log["return"]) == pytest.approx(returns, rel=1e-6)
    assert list(log["final_distance"]) == pytest.approx(distances, rel=1e-6)


OTHER_VERSION = """
import json, sys
sys.path.insert(0, "tests")
from test_golden import battery
print(json.dumps({algo: battery(algo) for algo in sys.argv[1:]}))
"""


@pytest.mark.slow
@pytest.mark.digest
def test_the_other_results_version_is_pinned_too():
    """The battery under the results version this process does not run (BOXPUSH_RESULTS_VERSION) hashes
    to that version's digests, for every built-in learner and SQKF."""
    other = 2 if RESULTS_VERSION == 1 else 1
    algos = sorted(GOLDEN[other]) + ["sqkf"]
    out = subprocess.run([sys.executable, "-c", OTHER_VERSION, *algos], capture_output=True, text=True, cwd=ROOT,
                         env=dict(os.environ, BOXPUSH_RESULTS_VERSION=str(other)), timeout=HANG)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got == {**GOLDEN[other], "sqkf": SQKF_GOLDEN[other]}
