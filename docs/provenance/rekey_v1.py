"""Re-key cached results under results version 1 (a one-off, kept as the record of it).

Results version 1 (`boxpush.io.cache.RESULTS_VERSION`) is the code of commit cafdeb1. Before
it, cache keys hashed the source of the result-producing modules, so entries carry the
source fingerprint of the code that computed them:

* ``c6c1955e…``: the code of cafdeb1 itself (the golden battery was recorded from it);
* ``faaffec3…``: the a71b900 engine. Its paper-scale training logs are bit-identical to
  those of the cafdeb1 engine (checked for single-agent Q and Team Q, 10 seeds x 10,000
  rounds: `check_identical` below, and docs/decisions.md "Results versions"), as its short
  runs are (tests/test_training.py, test_world.py, test_hostile.py pin them).

Usage: ``python docs/provenance/rekey_v1.py OLD_CACHE_DIR [OLD_CACHE_DIR ...]`` re-keys
every entry of those fingerprints found there into ``data/cache`` (an entry already present
under its new key is left alone). Sweep jobs are re-keyed from the job they record;
multiverse test units from the quick-scale plan. Nothing is recomputed and no number changes:
only the key and the ``code`` field (the old one is kept as ``rekeyed_from``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import boxpush.io.cache as cache_mod
from boxpush.io.archives import read_npz, write_npz
from boxpush.io.cache import RESULT_FORMAT, ResultCache, entry_key
from boxpush.study import multiverse
from boxpush.study.sweep import Job

OLD = {"c6c1955ebb86", "faaffec3"}


def job_of(d: dict) -> Job:
    return Job(d["algo"], tuple(d["seeds"]), d["rounds"], tuple(tuple(kv) for kv in d["overrides"]),
               d.get("test_rounds", 0), d.get("test_before", False), d.get("test_learn", True),
               d.get("test_obstacles"))


def unit_keys(old_fp: str) -> dict[str, str]:
    """Old key -> new key of every multiverse test unit of the quick plan."""
    _, units = multiverse.plan("quick")
    new = {u: u.key() for u in units}
    real = cache_mod.results_fingerprint
    cache_mod.results_fingerprint = lambda algo=None: old_fp
    try:
        return {u.key(): new[u] for u in units}
    finally:
        cache_mod.results_fingerprint = real


def check_identical(a: Path, b: Path) -> bool:
    """Whether two entries hold the same training log, bit for bit."""
    _, x = read_npz(a, RESULT_FORMAT, "cached result", finite=False)
    _, y = read_npz(b, RESULT_FORMAT, "cached result", finite=False)
    names = sorted(k for k in x if k.startswith("train."))
    return names == sorted(k for k in y if k.startswith("train.")) and all(
        x[k].dtype == y[k].dtype and np.array_equal(x[k], y[k]) for k in names)


def main(folders: list[str]) -> int:
    target = ResultCache()
    by_fp: dict[str, dict[str, str]] = {}
    moved = 0
    for folder in folders:
        for path in sorted(Path(folder).glob("*.npz")):
            meta, arrays = read_npz(path, RESULT_FORMAT, "cached result", finite=False)
            old = meta.get("code", "")
            if not any(old.startswith(p) for p in OLD):
                continue
            job = meta["job"]
            if "unit" in job:
                if old not in by_fp:
                    by_fp[old] = unit_keys(old)
                key = by_fp[old].get(meta["key"])
                if key is None:
                    print(f"skip {path.name}: a multiverse unit of no current plan")
                    continue
                config = meta["config"]
            else:
                j = job_of(job)
                config = j.config().to_dict()
                differ = {k for k in meta["config"] if meta["config"][k] != config.get(k)}
                if differ:
                    print(f"skip {path.name}: its config differs from today's in {sorted(differ)}")
                    continue
                key = entry_key(j.to_dict(), config)
            if target.path(key).exists():
                continue
            new_meta = dict(meta, key=key, code=cache_mod.results_fingerprint(config.get("algorithm")),
                            config=config, rekeyed_from=old)
            target.folder.mkdir(parents=True, exist_ok=True)
            write_npz(target.path(key), arrays, new_meta)
            moved += 1
    print(f"{moved} entries re-keyed into {target.folder}")
    print(f"{split_training_logs(target)} training logs moved to their own entries")
    return 0


def split_training_logs(cache: ResultCache) -> int:
    """Entries of the companion's jobs that hold their training log (the layout before
    `sweep.train_key`): the log goes to the entry of its training, the job keeps its tests."""
    from boxpush.study import experiments
    from boxpush.study.sweep import record_training

    n = 0
    for scale in ("quick", "paper"):
        for jobs in (fn(scale) for fn in experiments.EXPERIMENTS.values()):
            for j in jobs:
                key = entry_key(j.to_dict(), j.config().to_dict())
                got = cache.get(key)
                if got is None or "train" not in got:
                    continue
                record_training(cache, j, None, got["train"])  # refuses two different logs for one training
                cache.put(key, {k: v for k, v in got.items() if k != "train"}, j.to_dict(), j.config().to_dict())
                n += 1
    return n


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
