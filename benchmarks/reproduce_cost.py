"""What `make reproduce` costs from an empty cache, by experiment (issue 11, item 5).

Running it end to end takes hours on two cores, so this reads what the results cache
holds: the world-steps each experiment's trainings and test rounds actually took (from
their cached logs; a training shared by two experiments is counted once, where it comes
first), and prices them twice: with the scheduler's cost model
(`schedule.world_step_seconds`, µs per world-step by learner and batch), and with rates
measured whole: `--train-us` (default 2.0 single-agent Q, 2.7 Team Q: the paper-scale jobs
of the empty-cache `make reproduce` of 2026-12-16, fused loop, tests included) and
`--test-us` (default 2.5 both: that run's multiverse test units, 71.8 CPU-min for 1.71e9
world-steps; the other learners are priced as single-agent Q). Before the fused loop these
were 7.2 / 8.3 and 6.3 / 9.5. Two multiverse-only trainings ("3x
training", "more exploration") keep no log in `data/cache`; their world-steps are
estimated from their baseline's mean steps per round.

    python benchmarks/reproduce_cost.py [--scale paper] [--train-us 2.0 2.7] [--test-us 2.5 2.5]
"""

from __future__ import annotations

import argparse

from boxpush.io.cache import ResultCache, default_cache, entry_key
from boxpush.study import experiments, multiverse
from boxpush.study.schedule import world_step_seconds
from boxpush.study.sweep import train_key


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scale", default="paper", choices=["paper", "quick"])
    p.add_argument("--train-us", nargs=2, type=float, default=[2.0, 2.7], metavar=("SINGLE", "TEAM"))
    p.add_argument("--test-us", nargs=2, type=float, default=[2.5, 2.5], metavar=("SINGLE", "TEAM"))
    a = p.parse_args(argv)

    def measured(algo: str, part: str, steps: float) -> float:
        single, team = a.test_us if part == "test units" or part == "tests" else a.train_us
        return steps * (team if algo == "team" else single) * 1e-6

    cache = ResultCache(default_cache(a.scale))
    rows, trained, missing = [], {}, []

    def training(label, job):
        key = train_key(job)
        if key in trained:
            return
        log = (cache.get(key) or {}).get("train")
        if log is None:
            missing.append(job)
            trained[key] = None
            return
        trained[key] = float(log["steps"].sum()) / (len(job.seeds) * job.rounds)  # mean steps per round
        rows.append((label, "training", job.algo, log["steps"].sum(), world_step_seconds(
            job.algo, job.config().n_robots, log["steps"].sum(), len(job.seeds))))

    for name, make in experiments.EXPERIMENTS.items():
        for job in make(a.scale):
            training(name, job)
            own = cache.get(entry_key(job.to_dict(), job.config().to_dict()))
            test = None if own is None else own.get("test")
            if test is not None and len(test):
                batch = len(job.seeds) * (2 if job.test_before else 1)
                rows.append((name, "tests", job.algo, test["steps"].sum(),
                             world_step_seconds(job.algo, job.config().n_robots, test["steps"].sum(), batch)))
    jobs, units = multiverse.plan(a.scale)
    for job in jobs:
        training("multiverse", job)
    for job in [j for j in missing if j in jobs]:  # no log kept: its baseline's steps per round
        base = multiverse.training_job(job.algo, "baseline", a.scale)
        per_round = trained.get(train_key(base))
        if per_round:
            steps = per_round * len(job.seeds) * job.rounds
            rows.append(("multiverse", "training (estimated)", job.algo, steps,
                         world_step_seconds(job.algo, job.config().n_robots, steps, len(job.seeds))))
    seen = set()
    for u in units:
        key = u.key()
        if key in seen:
            continue
        seen.add(key)
        test = (cache.get(key) or {}).get("test")
        if test is None:
            continue
        worlds = len(u.job.seeds) * test["map"].nunique() * u.rounds_per_map
        rows.append(("multiverse", "test units", u.job.algo, test["steps"].sum(), world_step_seconds(
            u.job.algo, u.test_config().n_robots, test["steps"].sum(), min(multiverse.UNIT_BATCH, worlds))))

    by: dict = {}
    for name, part, algo, steps, seconds in rows:
        acc = by.setdefault((name, part), [0.0, 0.0, 0.0])
        acc[0] += steps
        acc[1] += seconds
        acc[2] += measured(algo, part, steps)
    print("| experiment | part | world-steps | CPU-min, cost model | CPU-min, measured rates |\n|---|---|---|---|---|")
    for (name, part), (steps, model, rate) in by.items():
        print(f"| {name} | {part} | {steps:,.0f} | {model / 60:,.0f} | {rate / 60:,.0f} |")
    steps, model, rate = (sum(v[i] for v in by.values()) for i in range(3))
    print(f"| all | | {steps:,.0f} | {model / 60:,.0f} | {rate / 60:,.0f} |")
    print(f"\non 2 cores, perfectly balanced: {model / 120:,.0f} min wall by the cost model, "
          f"{rate / 120:,.0f} min by the measured rates; "
          f"{len([j for j in missing if j not in jobs])} training(s) without a cached log not counted")


if __name__ == "__main__":
    main()
