"""Benchmark (not a test): how much of a run's CPU time is pymunk's own physics, by sampling.

`bench.py`'s "raw pymunk" column times the two ``cpSpaceStep`` calls of a push on resting
scenes. In a run, boxes pressed against walls and obstacles make pymunk solve contacts
too, which resting scenes never do (Chipmunk's ``cpArbiterApplyImpulse`` is a fifth of a
Team Q test round's samples), so that column understates the physics of a real step.
This script samples real runs with Linux ``perf`` (``perf record -k CLOCK_MONOTONIC``)
and counts, within the timed part only, the samples in Chipmunk's library
(``_chipmunk.abi3.so``) against all others: the physics' share of the run and its
inverse, the run's cost in multiples of its own physics.

Workloads, each in a fresh subprocess after a warm-up: ``train`` (every learner, batches
10 and 64, paper Config, Space rebuilt every 100 rounds, `--rounds` rounds) and ``test``
(a multiverse test unit's maps 1-2: zero tables on the random11 family, learning on and
off, as `multiverse.run_unit` runs them; for the learners the multiverse tests).

Samples of libm are not counted as physics, though Chipmunk calls pow, exp and atan2 (and
our kernels call them too): the share is a lower bound. Needs ``perf`` (Debian's
linux-perf); where it cannot sample, the script says so and exits 2.

`--symbols` lists, per workload, the libm and CPython functions over 0.5% of the median
run's samples (exp, atan2, sincos, pow: which of them Chipmunk calls is said in
docs/speed.md). `--repeats K` runs each workload K times (each in its own subprocess) and reports the median
run / physics multiple (the shares are those of the median run); `--study-batch` adds the
batch a study job trains (its seeds). `make bench` runs it with ``--tests --study-batch``.

Usage: ``python benchmarks/physics_share.py [--algos single team] [--batches 10 64]
[--rounds 60] [--repeats 1] [--tests] [--study-batch] [--symbols]``; prints a Markdown table.
"""

from __future__ import annotations

import argparse
import collections
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def workload(kind: str, algo: str, batch: int, rounds: int) -> None:
    """Run one workload, printing the monotonic clock at the start and end of its timed part."""
    import boxpush
    from boxpush.config import Config

    if kind == "train":
        config = Config(sync_rounds=100)
        boxpush.train(algo, range(batch), 3, config)  # warm-up: compiled code loaded, pages touched
        print("start", time.monotonic(), flush=True)
        log = boxpush.train(algo, range(batch), rounds, config).log
    else:
        import dataclasses

        from boxpush.evaluation import evaluate
        from boxpush.study import multiverse as mv

        _, units = mv.plan("paper", decisions=["baseline"])
        picked = [u for u in units if u.family == "random11" and not u.after and u.job.algo == algo][:2]
        config = picked[0].job.config(None)
        tables = dataclasses.replace(mv.Tables.zeros(algo, config, len(picked[0].job.seeds)),
                                     seeds=picked[0].job.seeds)
        scene = mv.unit_maps(picked[0])[0][1]
        evaluate(tables, scene, 2, config, exploration=mv.PROTOCOLS[picked[0].protocol])
        print("start", time.monotonic(), flush=True)
        logs = [evaluate(tables, s, u.rounds_per_map, config, learn=u.learn, exploration=mv.PROTOCOLS[u.protocol],
                         batch_size=mv.UNIT_BATCH) for u in picked for _, s in mv.unit_maps(u)[1:3]]
        log = logs[-1]
    print("end", time.monotonic(), int(log["steps"].sum()), flush=True)


def _where(dso: str) -> str:
    """The part of the run a sample's library stands for."""
    if "_chipmunk" in dso:
        return "physics"
    if "perf-" in dso or "_helperlib" in dso or dso == "[unknown]":  # numba's code (perf map) and its helpers
        return "compiled"
    for part in ("libm", "libpython", "kernel", "openblas"):
        if part in dso:
            return part
    return "other"


def sample(kind: str, algo: str, batch: int, rounds: int) -> dict:
    """Run the workload under perf; the samples of its timed part by where they fell."""
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        cmd = ["perf", "record", "-q", "-k", "CLOCK_MONOTONIC", "-F", "999", "-o", str(data), sys.executable,
               __file__, "--one", kind, algo, str(batch), str(rounds)]
        out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=True).stdout
        marks = {line.split()[0]: float(line.split()[1]) for line in out.splitlines() if line.split()[:1] in
                 (["start"], ["end"])}
        script = subprocess.run(["perf", "script", "-i", str(data), "-F", "time,ip,sym,dso"], capture_output=True,
                                text=True, check=True).stdout
    counts, symbols = collections.Counter(), collections.Counter()
    for line in script.splitlines():
        parts = line.split()
        if len(parts) < 3:
            continue
        t = float(parts[0].rstrip(":"))
        if not marks["start"] <= t <= marks["end"]:
            continue
        dso = parts[-1].strip("()")
        where = _where(dso)
        counts[where] += 1
        if where in ("libm", "libpython") and len(parts) >= 4:
            symbols[(where, _function(parts[2]))] += 1
    counts.symbols = symbols  # the libm and Python functions, for --symbols
    return counts


def _function(sym: str) -> str:
    """A libm or CPython symbol as the function it implements: ``__ieee754_atan2_fma`` and
    ``atan2@GLIBC_2.2.5`` are both atan2, ``__sincos_fma`` is sincos."""
    name = sym.split("@")[0].split("+")[0]
    for prefix in ("__ieee754_", "__"):
        name = name.removeprefix(prefix)
    for suffix in ("_fma4", "_fma", "_avx2", "_sse2", "_finite"):
        name = name.removesuffix(suffix)
    return name


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--algos", nargs="+", default=None)
    p.add_argument("--batches", nargs="+", type=int, default=[10, 64])
    p.add_argument("--rounds", type=int, default=60)
    p.add_argument("--repeats", type=int, default=1, help="runs per workload; the median multiple is reported")
    p.add_argument("--tests", action="store_true", help="also the test-unit workload (batch: the unit's)")
    p.add_argument("--study-batch", action="store_true", help="also the batch a study job trains (its seeds)")
    p.add_argument("--symbols", action="store_true",
                   help="after the table, each median run's libm and CPython functions over 0.5%% of its samples")
    p.add_argument("--one", nargs=4, help=argparse.SUPPRESS)
    a = p.parse_args(argv)
    if a.one:
        kind, algo, batch, rounds = a.one
        workload(kind, algo, int(batch), int(rounds))
        return 0
    if shutil.which("perf") is None or subprocess.run(["perf", "record", "-q", "-o", "/dev/null", "true"],
                                                      capture_output=True).returncode:
        print("physics_share: perf cannot sample here (install linux-perf, or allow perf_event_open)",
              file=sys.stderr)
        return 2
    import boxpush

    if a.repeats < 1 or a.rounds < 1 or min(a.batches) < 1:
        print("physics_share: --repeats, --rounds and --batches must be at least 1", file=sys.stderr)
        return 2
    algos = a.algos or boxpush.learner_names()
    batches = list(a.batches)
    if a.study_batch:
        from boxpush.study.experiments import study_jobs

        study = max(len(j.seeds) for j in study_jobs("paper"))
        batches += [study] if study not in batches else []
    runs = [("train", algo, b) for algo in algos for b in batches]
    if a.tests:  # the multiverse tests the learners of the paper's claim
        from boxpush.study import multiverse as mv

        tested = {job.algo for job in mv.plan("paper", decisions=["baseline"])[0]}
        runs += [("test", algo, 50) for algo in algos if algo in tested]
    print("| workload | algo | batch | samples | physics % | compiled % | libm % | python % | kernel % | other % "
          "| run / physics | each run |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    notes = []
    for kind, algo, batch in runs:
        repeats = []
        for _ in range(a.repeats):
            try:
                repeats.append(sample(kind, algo, batch, a.rounds))
            except subprocess.CalledProcessError as e:
                print(f"physics_share: the {kind} run of {algo} at batch {batch} failed (exit {e.returncode}): "
                      f"{(e.stderr or '').strip().splitlines()[-1:]}", file=sys.stderr)
                return 2
        multiples = [sum(c.values()) / max(c["physics"], 1) for c in repeats]
        c = repeats[sorted(range(len(repeats)), key=multiples.__getitem__)[len(repeats) // 2]]  # the median run
        n = sum(c.values())
        share = {k: 100 * v / n for k, v in c.items()}
        cells = " | ".join(f"{share.get(k, 0):.1f}" for k in ("physics", "compiled", "libm", "libpython", "kernel"))
        other = 100 - sum(share.get(k, 0) for k in ("physics", "compiled", "libm", "libpython", "kernel"))
        each = ", ".join(f"{m:.2f}" for m in multiples)
        print(f"| {kind} | {algo} | {batch} | {n:,} | {cells} | {other:.1f} | {n / max(c['physics'], 1):.2f} "
              f"| {each} |", flush=True)
        top = [f"{fn} {100 * k / n:.1f}" for (where, fn), k in c.symbols.most_common() if k / n >= 0.005]
        notes.append(f"- {kind} {algo} {batch}: " + (", ".join(top) or "none over 0.5%"))
    if a.symbols:
        print("\nlibm and CPython functions, % of the median run's samples:\n\n" + "\n".join(notes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
