"""Tests of boxpush.study.schedule: job costs, longest-first order, progress with ETA, and the tail."""

import concurrent.futures as cf
import io

from boxpush import Config
from boxpush.io.cache import ResultCache
from boxpush.study.schedule import Progress, StepsPerRound, job_cost, longest_first, tail
from boxpush.study.sweep import Job, make_jobs, run_sweep

BASE = Config(max_steps=60)


class RecordingExecutor(cf.Executor):
    """Runs each job at once in this thread and records the order of submission."""

    def __init__(self):
        self.order = []

    def submit(self, fn, *args, **kwargs):
        self.order.append(next(a for a in args if isinstance(a, Job)))  # the job among the worker's arguments
        fut = cf.Future()
        fut.set_result(fn(*args, **kwargs))
        return fut


def test_cost_grows_with_seeds_rounds_test_rounds_and_team_width():
    """The estimate grows with seeds x rounds, with test rounds, and for Team Q with n robots."""
    short = Job("single", (0, 1), 10)
    assert job_cost(Job("single", (0, 1), 20), BASE) > job_cost(short, BASE)
    assert job_cost(Job("single", (0, 1, 2, 3), 10), BASE) > job_cost(short, BASE)
    assert job_cost(Job("single", (0, 1), 10, test_rounds=5), BASE) > job_cost(short, BASE)
    def growth(algo):  # cost of 5 robots over 3
        return (job_cost(Job(algo, (0,), 10, (("n_robots", 5),)), BASE)
                / job_cost(Job(algo, (0,), 10, (("n_robots", 3),)), BASE))

    assert growth("team") > growth("single") > 1.0


def test_sweep_submits_every_job_at_once_longest_first(tmp_path):
    """run_sweep submits all jobs to run before any result is awaited, in decreasing estimated cost."""
    jobs = [Job("single", (0,), 1), Job("team", (0, 1), 3), Job("single", (0, 1, 2), 2), Job("team", (0,), 2)]
    ex = RecordingExecutor()
    run_sweep(jobs, base=BASE, cache=ResultCache(tmp_path), executor=ex)
    costs = {j: job_cost(j, BASE) for j in jobs}
    assert ex.order == longest_first(jobs, costs)
    assert [costs[j] for j in ex.order] == sorted(costs.values(), reverse=True)
    assert ex.order[0] == Job("team", (0, 1), 3) and ex.order[-1] == Job("single", (0,), 1)


def test_cached_logs_calibrate_the_steps_per_round(tmp_path):
    """A cached result of the same condition sets the expected steps per round to its log's mean."""
    job = Job("single", (0, 1), 3, test_rounds=1)
    res = run_sweep([job], base=BASE, cache=ResultCache(tmp_path), executor=RecordingExecutor())
    steps = StepsPerRound.from_cache(tmp_path)
    ((cond, (mean, n)),) = steps.train.items()
    assert cond == ("single", (), 3, 60) and n == 6
    assert mean == res["train"]["steps"].mean()
    other = Job("single", (5, 6), 3, test_rounds=1)  # same condition, other seeds: same estimate
    assert job_cost(other, BASE, steps) == job_cost(job, BASE, steps)
    uncalibrated = Job("single", (0, 1), 4)  # another condition falls back to the default
    assert job_cost(uncalibrated, BASE, steps) == job_cost(uncalibrated, BASE)


def test_tail_runs_from_the_first_worker_idle_for_good_to_the_last_end():
    """Tail = last end minus the earliest final end of a worker; an unused worker is idle from the start."""
    timings = [{"worker": "a", "start": 0, "end": 5}, {"worker": "b", "start": 0, "end": 3},
               {"worker": "b", "start": 3, "end": 9}, {"worker": "a", "start": 5, "end": 6}]
    assert tail(timings, 2, 0.0) == 9 - 6
    assert tail(timings, 3, 0.0) == 9 - 0
    assert tail([], 2, 0.0) == 0.0


def test_progress_prints_the_plan_one_line_per_job_an_eta_and_the_tail(tmp_path):
    """A sweep with Progress prints a plan line, one line per job with an ETA while jobs are left, and a tail line."""
    jobs = make_jobs(["single", "team"], [0, 1], 2, seeds_per_job=1)
    out = io.StringIO()
    with cf.ThreadPoolExecutor(2) as ex:
        run_sweep(jobs, base=BASE, cache=ResultCache(tmp_path), executor=ex, progress=Progress(out))
    lines = out.getvalue().splitlines()
    assert len(lines) == 1 + len(jobs) + 1
    assert lines[0].startswith("4 jobs: 0 cached, 4 to run on 2 worker(s), longest first")
    assert all(" ran " in line for line in lines[1:-1])
    assert all("ETA" in line for line in lines[1:-2]) and "ETA" not in lines[-2]
    assert lines[-1].startswith("done in") and "tail" in lines[-1]
    out2 = io.StringIO()
    run_sweep(jobs, base=BASE, cache=ResultCache(tmp_path), progress=Progress(out2))  # all cached now
    assert [line.split()[2] for line in out2.getvalue().splitlines()[1:]] == ["cached"] * 4


def test_eta_scales_the_remaining_estimates_by_measured_over_estimated():
    """After a job took twice its estimate, the rest should take twice theirs, less the time spent on them."""
    now = [0.0]
    p = Progress(io.StringIO(), clock=lambda: now[0])
    a, b = Job("single", (0,), 1), Job("single", (1,), 1)
    p.plan([a, b], [a, b], {a: 10.0, b: 30.0}, 1)
    assert p.eta() == 40.0
    now[0] = 20.0
    p.done(a, "ran", {"worker": "w", "start": 0.0, "end": 20.0})
    assert p.eta() == 60.0
    now[0] = 30.0  # b has run for 10 s
    assert p.eta() == 50.0
    p.done(b, "ran", {"worker": "w", "start": 20.0, "end": 80.0})
    assert p.eta() == 0.0


def test_a_progress_reused_for_a_second_plan_reports_that_plan_alone():
    """A second plan on one Progress counts, estimates and sums busy time over its own jobs; `timings` keeps all."""
    now = [0.0]
    out = io.StringIO()
    p = Progress(out, clock=lambda: now[0])
    a, b, c = Job("single", (0,), 1), Job("single", (1,), 1), Job("single", (2,), 1)
    p.plan([a, b], [a, b], {a: 10.0, b: 10.0}, 1)
    p.done(a, "ran", {"worker": "w", "start": 0.0, "end": 100.0})
    now[0] = 200.0
    p.done(b, "ran", {"worker": "w", "start": 100.0, "end": 200.0})
    p.finish()
    p.plan([c], [c], {c: 10.0}, 1)
    assert p.eta() == 10.0  # not scaled by the first plan's 10x overrun, nor less its busy time
    now[0] = 210.0
    p.done(c, "ran", {"worker": "w", "start": 200.0, "end": 210.0})
    assert p.finish() == 0.0
    lines = out.getvalue().splitlines()
    assert lines[-2].startswith("[1/1]")
    assert "workers busy 100% of the run" in lines[-1] and "done in 10 s" in lines[-1]
    assert [t["job"] for t in p.timings] == [a, b, c]
