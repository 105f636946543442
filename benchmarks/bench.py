"""Benchmarks (not tests): training speed against the raw cost of the physics.

For each algorithm and batch size, in a fresh subprocess (so peak memory is its own):

* world-steps/s while training (median of `--repeats` timed repeats, after the tables'
  pages are touched and a warm-up chunk),
* the raw pymunk cost of the same scenes in the same process: the two ``Space.step`` calls
  one push needs, for all worlds, with nothing else around them,
* the ratio of the two (what the code around the physics costs): the median over repeats of
  each repeat's ratio, raw physics timed right after that repeat's training;
* rounds/s, peak RSS.

Times are CPU times of the process (`time.process_time`), so that other work on a shared
machine slows the rates less; the ratio is still the column to compare across runs.

Usage: ``python benchmarks/bench.py [--batches 10 64] [--algos ...] [--robots 3]
[--sync-rounds 1]`` (``make bench``). By default every registered learner, with its speed
relative to single-agent Q at the same batch (on the cost normalised by the raw physics
cost), at batch 10, 64 and the batch a study job trains (its seeds per job).
``--robots 2 3 4 5 --batches 16`` measures the n-robot
scaling. Prints a Markdown table. The rounds/s column is for the benchmark's 400-step
round limit, not the paper's 5,000. ``--sync-rounds 1`` (the default) rebuilds the Space
every round, as a 400-step benchmark round of the old protocol did; the study's own runs
rebuild it every `Config.sync_rounds` (100) rounds.

``--step-by-step`` times the step-by-step loop of `rounds.run_rounds` instead of the fused
one (what a learner without a fused form, a trace or a greedy evaluation runs), and
``--unchecked`` takes the check of every action a learner returns out of it
(`learners.checked_actions`): the two together measure what that check costs.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CLOCK = time.process_time
"""CPU time of this process: on a shared machine, what the code costs, not how busy the others are."""


def study_batch() -> int:
    """How many worlds a paper-scale study job trains at once (its seeds)."""
    from boxpush.study.experiments import study_jobs

    return max(len(j.seeds) for j in study_jobs("paper"))


def run_chunk(trainer) -> tuple[int, int]:
    """Run one chunk; return its rounds and world-steps, from the chunk's own log
    (`Trainer.chunk_logs`), not `Trainer.log`, which joins and sorts every chunk's log so far:
    timed, that would grow with the run."""
    trainer.run_chunk()
    steps = trainer.chunk_logs[-1]["steps"]
    return len(steps), int(steps.sum())


def measure(algo: str, batch: int, repeats: int, n_robots: int, seconds: float, sync_rounds: int = 1, *,
            step_by_step: bool = False, unchecked: bool = False) -> dict:
    """Time training chunks of `batch` worlds; return medians and the raw physics cost."""
    import numpy as np

    import boxpush
    import boxpush.learners
    import boxpush.rounds
    from boxpush.config import INT_RANGES

    if step_by_step:
        boxpush.rounds.fused_loop = lambda *args: None
    if unchecked:
        boxpush.rounds.checked_actions = lambda learner, a, *shape: a

    config = boxpush.Config(max_steps=400, sync_rounds=sync_rounds, n_robots=n_robots)
    trainer = boxpush.Trainer(algo, list(range(batch)), INT_RANGES["rounds"], config)  # the most allowed
    # Steady state of a long run: a table's pages are faulted in on first write, which in a
    # 10,000-round run happens once early on, but would dominate a few-second measurement.
    for a in trainer.learner.arrays.values():  # every array starts constant: this changes no value
        a.fill(a.flat[0])
    trainer.run_chunk()  # warm-up: imports, caches
    # raw physics: the same kind of scenes, the two Space.step calls of one push, forces on
    rng = np.random.default_rng(0)
    worlds = boxpush.Worlds(config, batch)
    for k in range(batch):
        worlds.place(k, boxpush.random_map(rng, config))
    worlds.push(np.zeros((batch, n_robots), np.int64))

    def raw_cost() -> float:
        n = max(50, int(20000 / batch))
        t0 = CLOCK()
        spaces = worlds.spaces  # one, or one per world (results version 2)
        for _ in range(n):
            for space in spaces:
                space.step(config.dt)
                space.step(config.dt)
        return (CLOCK() - t0) / (n * batch)

    # Each repeat times training, then the raw physics right after, and takes their ratio:
    # on a shared machine the speed drifts between repeats, much less within one.
    rates, round_rates, raw, ratios = [], [], [], []
    for _ in range(repeats):
        steps = rounds = 0
        t0 = CLOCK()
        while CLOCK() - t0 < seconds:
            chunk_rounds, chunk_steps = run_chunk(trainer)
            steps += chunk_steps
            rounds += chunk_rounds
        dt = CLOCK() - t0
        rates.append(steps / dt)
        round_rates.append(rounds / dt)
        raw.append(raw_cost())
        ratios.append(1.0 / rates[-1] / raw[-1])
    step_cost = 1.0 / statistics.median(rates)
    return {
        "algo": algo,
        "batch": batch,
        "n_robots": n_robots,
        "world_steps_per_s": statistics.median(rates),
        "us_per_world_step": step_cost * 1e6,
        "raw_pymunk_us": statistics.median(raw) * 1e6,
        "ratio": statistics.median(ratios),
        "rounds_per_s": statistics.median(round_rates),
        "sync_rounds": sync_rounds,
        "loop": ("step-by-step" if step_by_step else "fused") + (", unchecked" if unchecked else ""),
        "table_mb": boxpush.learners.table_bytes(algo, n_robots) / 2**20,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", nargs="+", default=None, help="learners (default: every learner listed)")
    p.add_argument("--batches", nargs="+", type=int, default=None,
                   help="batch sizes (default: 10, 64 and the study's batch)")
    p.add_argument("--sync-rounds", type=int, default=1, help="rounds per chunk (Space rebuilt per chunk)")
    p.add_argument("--robots", type=int, nargs="+", default=[3], help="numbers of robots n (default 3)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--seconds", type=float, default=1.5, help="length of one timed repeat")
    p.add_argument("--one", nargs=2, metavar=("ALGO", "BATCH"), help=argparse.SUPPRESS)
    p.add_argument("--json", action="store_true", help="print JSON rows instead of a table")
    p.add_argument("--step-by-step", action="store_true", help="time the step-by-step loop, not the fused one")
    p.add_argument("--unchecked", action="store_true", help="without the check of the learner's actions")
    a = p.parse_args(argv)
    if a.algos is None:
        import boxpush

        a.algos = list(boxpush.learner_names())
    if a.one:
        print(json.dumps(measure(a.one[0], int(a.one[1]), a.repeats, a.robots[0], a.seconds, a.sync_rounds,
                                 step_by_step=a.step_by_step, unchecked=a.unchecked)))
        return
    a.batches = a.batches or sorted({10, 64, study_batch()})
    rows = []
    for n in a.robots:
        for algo in a.algos:
            for batch in a.batches:
                cmd = [sys.executable, __file__, "--one", algo, str(batch), "--repeats", str(a.repeats),
                       "--robots", str(n), "--seconds", str(a.seconds), "--sync-rounds", str(a.sync_rounds)]
                cmd += ["--step-by-step"] * a.step_by_step + ["--unchecked"] * a.unchecked
                out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout
                rows.append(json.loads(out.strip().splitlines()[-1]))
                print(f"  measured {algo} n={n} batch {batch}", file=sys.stderr, flush=True)
    if a.json:
        for r in rows:
            print(json.dumps(r))
        return
    import numpy
    import pymunk

    print(f"machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}, "
          f"numpy {numpy.__version__}, pymunk {pymunk.version}; one process, CPU time; medians of "
          f"{a.repeats} repeats; Space rebuilt every {a.sync_rounds} round(s); study batch {study_batch()}\n")
    # relative to single-agent Q on the load-normalised cost (µs per world-step over the raw pymunk
    # µs measured in the same process): on a shared machine the raw rates of two processes differ
    single = {(r["n_robots"], r["batch"]): r["ratio"] for r in rows if r["algo"] == "single"}
    print("| algo | n | batch | world-steps/s | vs single | µs/world-step | raw pymunk µs | ratio | rounds/s | "
          "table MB/team | peak MB |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ref = single.get((r["n_robots"], r["batch"]))
        vs = f"{ref / r['ratio']:.2f}" if ref else "-"
        print(f"| {r['algo']} | {r['n_robots']} | {r['batch']} | {r['world_steps_per_s']:,.0f} | {vs} | "
              f"{r['us_per_world_step']:.2f} | {r['raw_pymunk_us']:.2f} | {r['ratio']:.1f} | "
              f"{r['rounds_per_s']:.1f} | {r['table_mb']:,.1f} | {r['peak_rss_mb']:,.0f} |")


if __name__ == "__main__":
    main()
