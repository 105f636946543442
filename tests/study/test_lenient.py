"""Tests of boxpush.study.lenient: Lenient Q's unlearning, traced and diagnosed."""

import numpy as np
import pandas as pd
import pytest

from boxpush.study import lenient


def test_the_lenient_trace_records_each_chunk_of_training():
    """One row per chunk: success in [0, 1], mean T at most MaxTemp, share greedy in [0, 1]; a setting applies."""
    out = lenient.lenient_trace(seeds=(0,), rounds=4, chunk=2, label="toy")
    assert list(out["rounds"]) == [2, 4] and set(out["training"]) == {"toy"}
    assert out["success"].between(0, 1).all() and (out["mean T"] <= 50).all()
    assert out["share greedy"].between(0, 1).all()
    greedy = lenient.lenient_trace({"lenient_min_temp": 49.9}, seeds=(0,), rounds=2, chunk=2)
    assert greedy["share greedy"].iloc[0] > out["share greedy"].iloc[0]
    assert set(lenient.LENIENT_PROBES) >= {"defaults"} and lenient.LENIENT_PROBES["defaults"] == {}


def test_the_lenient_diagnosis_is_cached_per_probe(tmp_path):
    """Every probe's trace goes to the results cache; a second call reads it back unchanged."""
    from boxpush.io.cache import ResultCache

    cache = ResultCache(tmp_path / "cache")
    probes = {"defaults": {}, "no leniency": {"lenient_theta": 1e-6}}
    first = lenient.run_lenient_diagnosis("quick", cache=cache, probes=probes)
    assert set(first["training"]) == set(probes) and len(list((tmp_path / "cache").glob("*.npz"))) == 2
    assert lenient.run_lenient_diagnosis("quick", cache=cache, probes=probes).equals(first)


def test_the_fall_compares_the_first_and_last_thousand_rounds():
    """fall = success over the first 1,000 rounds minus the last 1,000; gone when at most FALL_GONE."""
    rounds = np.arange(100, 3100, 100)
    falls = np.where(rounds <= 1000, 0.3, 0.01)
    trace = pd.concat([pd.DataFrame({"training": "falls", "rounds": rounds, "success": falls, "share greedy": 0.1,
                                     "mean T": 20.0}),
                       pd.DataFrame({"training": "flat", "rounds": rounds, "success": 0.3, "share greedy": 0.0,
                                     "mean T": 20.0})])
    out = lenient.lenient_falls(trace).set_index("probe")
    assert out.loc["falls", "fall"] == pytest.approx(0.29) and not out.loc["falls", "fall gone"]
    assert out.loc["flat", "fall gone"] and out.loc["flat", "fall"] == pytest.approx(0.0)
