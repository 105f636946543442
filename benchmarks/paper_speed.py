"""Benchmark (not a test): CPU per world-step of training at the paper's protocol, both results versions.

`bench.py` times 400-step rounds with the Space rebuilt every round, which makes a batch of
one pay a round's fixed cost over few steps. This script times what a study's training does:
rounds of up to 5,000 steps (`Config()`), the Space rebuilt every `Config.sync_rounds` rounds,
random scenes, after a short warm-up that compiles the kernels, for each results version
(`BOXPUSH_RESULTS_VERSION`, read at import: each run is a fresh subprocess) and batch size,
runs interleaved, the median of `--repeats`.

Usage: ``python benchmarks/paper_speed.py [--algos single team] [--batches 1 10] [--rounds 60]
[--repeats 3]``; prints a Markdown table of µs of CPU per world-step.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

RUN = """
import sys, time
from boxpush import Config, train
algo, batch, rounds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
config = Config()
train(algo, list(range(batch)), rounds=2, config=config.replace(max_steps=200))  # compile, warm up
t0 = time.process_time()
res = train(algo, list(range(batch)), rounds=rounds, config=config)
print((time.process_time() - t0) / res.log.steps.sum() * 1e6)
"""


def one(version: int, algo: str, batch: int, rounds: int) -> float:
    """µs of CPU per world-step of one fresh run."""
    env = dict(os.environ, BOXPUSH_RESULTS_VERSION=str(version))
    out = subprocess.run([sys.executable, "-c", RUN, algo, str(batch), str(rounds)], env=env, cwd=ROOT,
                         capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", nargs="+", default=["single", "team"])
    p.add_argument("--batches", nargs="+", type=int, default=[1, 10])
    p.add_argument("--rounds", type=int, default=60, help="rounds per run at batch 10 (more at smaller batches)")
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args(argv)
    cells = [(v, algo, b) for algo in a.algos for b in a.batches for v in (1, 2)]
    times: dict = {c: [] for c in cells}
    for _ in range(a.repeats):  # interleaved, so a change of machine load hits every cell alike
        for v, algo, b in cells:
            times[(v, algo, b)].append(one(v, algo, b, max(1, a.rounds * 10 // b)))
    print("| learner | batch | version 1 µs/world-step | version 2 | version 2 / version 1 at batch 10 |")
    print("|---|---|---|---|---|")
    for algo in a.algos:
        ref = statistics.median(times[(1, algo, 10)]) if (1, algo, 10) in times else None
        for b in a.batches:
            v1, v2 = statistics.median(times[(1, algo, b)]), statistics.median(times[(2, algo, b)])
            ratio = f"{v2 / ref:.2f}" if ref else ""
            print(f"| {algo} | {b} | {v1:.2f} | {v2:.2f} | {ratio} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
