"""Tests of boxpush.io.cache: keys, round trips and refusal of bad entries."""

import numpy as np
import pandas as pd

from boxpush.io.cache import DEFAULT_CACHE, ResultCache, default_cache, entry_key, results_fingerprint

RESULT = {"train": pd.DataFrame({"seed": np.array([1, 1]), "steps": np.array([10, 20]),
                                 "success": np.array([True, False]), "return": np.array([0.5, -1.25])})}


def test_key_depends_on_job_config_and_code():
    """Changing the job, the config or the code fingerprint changes the key."""
    k = entry_key({"algo": "single"}, {"tau": 0.9}, "abc")
    assert k == entry_key({"algo": "single"}, {"tau": 0.9}, "abc")
    assert k != entry_key({"algo": "team"}, {"tau": 0.9}, "abc")
    assert k != entry_key({"algo": "single"}, {"tau": 0.8}, "abc")
    assert k != entry_key({"algo": "single"}, {"tau": 0.9}, "abd")
    assert len(results_fingerprint()) == 64


def test_a_later_learner_parameter_at_its_default_keys_as_if_left_out():
    """A config giving a later learner's parameter at its default (SQKF's `sqkf_kalman=True`, as a
    tuning trial may) has the key of the config without it: they make the same learner; another
    value, or a results-version-1 parameter as given, keys apart."""
    from boxpush.config import Config
    plain = Config(algorithm="sqkf")
    at_default = Config(algorithm="sqkf", params={"sqkf_kalman": True, "sqkf_process_var": 0.05})
    assert at_default.to_dict() != plain.to_dict()  # Config keeps what was given ...
    assert entry_key({"j": 1}, at_default.to_dict()) == entry_key({"j": 1}, plain.to_dict())  # ... the key does not
    other = Config(algorithm="sqkf", params={"sqkf_kalman": False})
    assert entry_key({"j": 1}, other.to_dict()) != entry_key({"j": 1}, plain.to_dict())


def test_put_then_get_round_trips_bit_for_bit(tmp_path):
    """A stored result reads back equal, dtypes included."""
    cache = ResultCache(tmp_path)
    cache.put("k1" * 16, RESULT, {"j": 1}, {"c": 2})
    got = cache.get("k1" * 16)
    pd.testing.assert_frame_equal(got["train"], RESULT["train"])


def test_missing_foreign_or_mismatched_entries_are_not_used(tmp_path):
    """No file, a non-archive, or an entry stored under another key all read as absent."""
    cache = ResultCache(tmp_path)
    assert cache.get("a" * 64) is None
    cache.path("b" * 64).write_text("not an archive")
    assert cache.get("b" * 64) is None
    cache.put("c" * 64, RESULT, {}, {})
    cache.path("c" * 64).rename(cache.path("d" * 64))
    assert cache.get("d" * 64) is None


def test_fingerprint_ignores_docstrings_and_comments_but_not_code():
    """Editing prose leaves the code fingerprint alone; editing code changes it."""
    from boxpush.io.cache import code_only

    base = 'def f(x):\n    """Doc."""\n    return x + 1\n'
    assert code_only(base) == code_only('def f(x):\n    """Other doc."""\n    # note\n    return x + 1\n')
    assert code_only(base) != code_only('def f(x):\n    """Doc."""\n    return x + 2\n')


def test_prune_deletes_only_entries_of_other_code_or_unreadable(tmp_path, monkeypatch):
    """Entries of the current results version stay; those of another fingerprint and damaged files go."""
    import boxpush.io.cache as cache_mod

    cache = ResultCache(tmp_path)
    monkeypatch.setattr(cache_mod, "results_fingerprint", lambda algo=None: "old")
    cache.put("a" * 64, RESULT, {}, {})
    monkeypatch.setattr(cache_mod, "results_fingerprint", lambda algo=None: "new")
    cache.put("b" * 64, RESULT, {}, {})
    cache.path("c" * 64).write_text("not an archive")
    gone = cache.prune()
    assert gone == [cache.path("a" * 64), cache.path("c" * 64)]
    assert cache.get("b" * 64) is not None and len(list(tmp_path.glob("*.npz"))) == 1


def test_fingerprint_names_the_results_version(monkeypatch):
    """Bumping RESULTS_VERSION changes every key; a built-in learner adds nothing of its code."""
    import boxpush.io.cache as cache_mod

    before = {a: results_fingerprint(a) for a in (None, "single", "team", "lenient")}
    assert len(set(before.values())) == 1  # built-in learners: the version covers them
    monkeypatch.setattr(cache_mod, "RESULTS_VERSION", cache_mod.RESULTS_VERSION + 1)
    assert results_fingerprint("single") != before["single"]


def test_a_user_learners_code_is_in_its_fingerprint(tmp_path, monkeypatch, learner_registry):
    """Editing a learner registered from outside the package retires its results; prose edits do not."""
    import importlib
    import sys

    monkeypatch.syspath_prepend(str(tmp_path))
    src = ("from boxpush.learners.single_q import SingleQ\n"
           "class Mine(SingleQ):\n    \"\"\"Doc {doc}.\"\"\"\n    algorithm = 'mine_fp'\n    k = {k}\n")
    prints = []
    for i, (doc, k) in enumerate([("a", 1), ("b", 1), ("a", 2)]):
        (tmp_path / f"mine_fp{i}.py").write_text(src.format(doc=doc, k=k))
        mod = importlib.import_module(f"mine_fp{i}")
        learner_registry.register_learner("mine_fp", mod.Mine, replace=True)
        prints.append(results_fingerprint("mine_fp"))
        sys.modules.pop(f"mine_fp{i}")
    assert prints[0] == prints[1] != prints[2]
    assert prints[0] != results_fingerprint("single")


def test_only_paper_scale_results_go_to_the_committed_cache():
    """default_cache: data/cache at paper scale; build/<scale>/cache (outside data/, not committed) otherwise."""
    assert default_cache("paper") == DEFAULT_CACHE
    quick = default_cache("quick")
    assert quick.parts[-3:] == ("build", "quick", "cache") and DEFAULT_CACHE.parent not in quick.parents


def test_the_quick_scale_never_reads_or_writes_the_committed_cache(monkeypatch, tmp_path):
    """experiments.run and the multiverse at quick scale use build/quick/cache, not data/cache."""
    from boxpush.study import experiments, multiverse

    seen = []
    monkeypatch.setattr(experiments, "run_sweep", lambda jobs, base=None, cache=None, **kw: seen.append(cache))
    experiments.run("study", "quick")
    assert seen == [default_cache("quick")]
    monkeypatch.setattr(multiverse, "ResultCache", lambda folder: seen.append(folder) or ResultCache(tmp_path))
    multiverse.cached_decisions("quick")
    assert seen[-1] == default_cache("quick")
