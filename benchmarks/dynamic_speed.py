"""Benchmark (not a test): CPU per world-step of training in the dynamic world, fused loop against step-by-step.

The dynamic world (`Config.obstacle_turnover` = λ, `boxpush.engine.dynamic`) trains with the
fused loop (`boxpush.engine.fused`, `DYNAMIC_TEMPLATE`), which returns to Python after each
push that ends an obstacle's lifetime; the step-by-step loop of `rounds.run_rounds` is the
other way (`rounds.fused_loop` switched off, the physics the same). Each cell is a fresh
subprocess at the paper's protocol (`Config()`: rounds of up to 5,000 steps, random scenes,
the Space rebuilt every `Config.sync_rounds` rounds) after a short warm-up that compiles the
kernels; cells interleaved, the median of `--repeats`. λ = 0 (the static world) runs fused
beside them, for reference.

Usage: ``python benchmarks/dynamic_speed.py [--algos single team] [--rates 0.002 0.01] [--batch 10]
[--rounds 20] [--repeats 3] [--version 1]``; prints a Markdown table of µs of CPU per world-step.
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
from boxpush import Config, rounds, train
algo, batch, rounds, rate, fused = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
if fused == "0":
    rounds.fused_loop = lambda *a: None  # the step-by-step loop
config = Config(obstacle_turnover=rate)
train(algo, list(range(batch)), rounds=2, config=config.replace(max_steps=200))  # compile, warm up
t0 = time.process_time()
res = train(algo, list(range(batch)), rounds=rounds, config=config)
print((time.process_time() - t0) / res.log.steps.sum() * 1e6)
"""


def one(version: int, algo: str, batch: int, rounds: int, rate: float, fused: bool) -> float:
    """µs of CPU per world-step of one fresh run."""
    env = dict(os.environ, BOXPUSH_RESULTS_VERSION=str(version))
    out = subprocess.run([sys.executable, "-c", RUN, algo, str(batch), str(rounds), repr(rate), "1" if fused else "0"],
                         env=env, cwd=ROOT, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", nargs="+", default=["single", "team"])
    p.add_argument("--rates", nargs="+", type=float, default=[1 / 500, 1 / 100])
    p.add_argument("--batch", type=int, default=10)
    p.add_argument("--rounds", type=int, default=20, help="rounds of the whole batch per run")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--version", type=int, choices=(1, 2), default=1, help="results version")
    a = p.parse_args(argv)
    cells = [(algo, 0.0, True) for algo in a.algos]
    cells += [(algo, rate, fused) for algo in a.algos for rate in a.rates for fused in (True, False)]
    times: dict = {c: [] for c in cells}
    for _ in range(a.repeats):  # interleaved, so a change of machine load hits every cell alike
        for algo, rate, fused in cells:
            times[(algo, rate, fused)].append(one(a.version, algo, a.batch, a.rounds, rate, fused))
    print(f"results version {a.version}, batch {a.batch}, median of {a.repeats}")
    print("| learner | λ | fused µs/world-step | step-by-step | step-by-step / fused |")
    print("|---|---|---|---|---|")
    for algo in a.algos:
        print(f"| {algo} | 0 | {statistics.median(times[(algo, 0.0, True)]):.2f} | | |")
        for rate in a.rates:
            f, s = statistics.median(times[(algo, rate, True)]), statistics.median(times[(algo, rate, False)])
            print(f"| {algo} | 1/{1 / rate:.0f} | {f:.2f} | {s:.2f} | {s / f:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
