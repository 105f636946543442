"""Benchmark (not a test): every registered learner's training speed relative to single-agent Q,
measured in one process with the learners interleaved, so a shared machine's load hits all alike.

Usage: ``python benchmarks/learners_speed.py [--batches 10 64] [--repeats 3] [--seconds 1.0]``.
Prints world-steps/s per learner and batch (median of the repeats) and its ratio to
single-agent Q at the same batch. Each learner runs its fused loop (`engine.fused`), whose
act and update are compiled into the step, so their own cost is not timed here:
`benchmarks/physics_share.py` splits a run's samples between Chipmunk, the compiled loop,
libm and Python.
The end-to-end ratio also reflects what the learners do: boxes that move and touch obstacles
cost pymunk more than boxes that stand still.
"""

from __future__ import annotations

import argparse
import statistics
import time


def measure(batch: int, repeats: int, seconds: float) -> list[dict]:
    import boxpush
    from boxpush.config import INT_RANGES

    config = boxpush.Config(max_steps=400, sync_rounds=1)
    trainers = {}
    for algo in boxpush.learner_names():
        t = boxpush.Trainer(algo, list(range(batch)), INT_RANGES["rounds"], config)  # the most allowed: timed by chunks
        for a in t.learner.arrays.values():  # fault the pages in (every array starts constant)
            a.fill(a.flat[0])
        t.run_chunk()  # warm-up: compilation, caches
        trainers[algo] = t
    rates = {a: [] for a in trainers}
    for _ in range(repeats):
        for algo, t in trainers.items():
            steps, t0 = 0, time.perf_counter()
            while time.perf_counter() - t0 < seconds:
                before = len(t.log)
                t.run_chunk()
                steps += int(t.log.iloc[before:].steps.sum())
            rates[algo].append(steps / (time.perf_counter() - t0))
    ref = statistics.median(rates["single"])
    return [{"algo": a, "batch": batch, "world_steps_per_s": statistics.median(r),
             "vs_single": statistics.median(r) / ref}
            for a, r in rates.items()]


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--batches", nargs="+", type=int, default=[10, 64])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--seconds", type=float, default=1.0)
    a = p.parse_args(argv)
    print("| algo | batch | world-steps/s | vs single |")
    print("|---|---|---|---|")
    for batch in a.batches:
        for r in measure(batch, a.repeats, a.seconds):
            print(f"| {r['algo']} | {r['batch']} | {r['world_steps_per_s']:,.0f} | {r['vs_single']:.2f} |")


if __name__ == "__main__":
    main()
