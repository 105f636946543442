"""Tests of boxpush.study.scaleout: the rebuild's phases replayed on W workers."""

import pytest

from boxpush import Config
from boxpush.io.cache import ResultCache
from boxpush.study import scaleout


def test_longest_first_on_two_workers_gives_the_list_schedule_and_its_tail():
    """Costs 5, 4, 3 on two workers: 5 | 4 then 3 ends at 7; the first worker idles for good at 5."""
    phase = scaleout.Phase("toy", "longest first", [3.0, 5.0, 4.0], [None] * 3, ["a", "b", "c"])
    assert scaleout.simulate(phase, 2) == (7.0, 2.0)
    assert scaleout.simulate(phase, 3) == (5.0, 2.0)
    assert scaleout.simulate(phase, 1) == (12.0, 0.0)


def test_plan_order_makes_a_test_wait_for_its_training():
    """A training (10) and its two tests (1 each) take 11 on any number of workers; a free test runs at once."""
    phase = scaleout.Phase("toy", "plan order")
    train = phase.add("train", 10.0)
    phase.add("test 1", 1.0, train)
    phase.add("test 2", 1.0, train)
    assert scaleout.simulate(phase, 4)[0] == 11.0
    phase.add("zero tables", 3.0)  # needs nothing: runs beside the training
    assert scaleout.simulate(phase, 2)[0] == 11.0 and scaleout.simulate(phase, 1)[0] == 15.0


def test_in_process_phases_run_one_piece_at_a_time():
    """Lenient Q's diagnosis runs in the calling process: its wall time is its compute on any worker count."""
    phase = scaleout.Phase("serial", "in process", [2.0, 3.0], [None, None], ["a", "b"])
    assert scaleout.simulate(phase, 64) == (5.0, 0.0)


def test_a_plan_phase_trains_only_what_the_store_lacks(tmp_path):
    """A job whose tables an earlier phase made adds no training piece; its tests then wait for nothing."""
    from boxpush.io.tablestore import tables_key
    from boxpush.study import confirmatory, schedule

    jobs, units = confirmatory.plan("quick")
    base, cache = Config(), ResultCache(tmp_path / "empty")
    fresh = scaleout.plan_phase("c", jobs, units, set(), base, cache, schedule.StepsPerRound())
    assert sum(label.startswith("train") for label in fresh.labels) == len(jobs)
    assert len(fresh.costs) == len(jobs) + len({u.key(base) for u in units}) and min(fresh.costs) > 0
    known = {tables_key(j, base) for j in jobs}
    reused = scaleout.plan_phase("c", jobs, units, known, base, cache, schedule.StepsPerRound())
    assert not any(label.startswith("train") for label in reused.labels) and set(reused.needs) == {None}


def test_the_prediction_sums_its_phases_and_more_workers_never_take_longer():
    """The rebuild row is the sum of the phases; wall time falls (weakly) with workers, never below the compute/W."""
    phases = [scaleout.Phase("a", "longest first", [5.0, 4.0, 3.0], [None] * 3, list("xyz")),
              scaleout.Phase("b", "in process", [2.0], [None], ["w"])]
    t = scaleout.predict(phases, workers=(1, 2, 4))
    rebuild = t[t["phase"] == "rebuild"].set_index("workers")
    assert rebuild.loc[1, "wall min"] == pytest.approx(14 / 60) and rebuild.loc[2, "wall min"] == pytest.approx(9 / 60)
    assert list(rebuild["wall min"]) == sorted(rebuild["wall min"], reverse=True)
    s = scaleout.speedup(t).set_index("workers")
    assert s.loc[1, "speed-up"] == 1.0 and s.loc[2, "speed-up"] == pytest.approx(14 / 9)
    assert scaleout.predict(phases, workers=(2,), factor=2.0)["wall min"].iloc[-1] == pytest.approx(18 / 60)


@pytest.mark.parametrize("scale", ["quick", "paper"])
def test_a_partial_rebuild_restores_exactly_the_trainings_earlier_phases_keep(scale):
    """restored_trainings: nothing for the whole rebuild or any run of phases from the first;
    for later phases alone, each training a selected phase tests after training and an
    earlier, unselected phase trains (the sweeps' for the multiverse, theirs and the
    multiverse's for the confirmatory study), once each."""
    from boxpush.io.tablestore import tables_key
    from boxpush.study import companion, experiments

    names = list(companion.STUDIES)
    base = Config()
    for k in range(1, len(names) + 1):
        assert scaleout.restored_trainings(names[:k], scale) == []
    plans = scaleout.study_plans(scale)
    sweep_keys = {tables_key(j, base) for j in experiments.all_jobs(scale)}
    tested = {tables_key(u.job, base) for u in plans["multiverse"][1] if u.after}
    got = scaleout.restored_trainings(["multiverse"], scale)
    assert {tables_key(j, base) for _, j, _ in got} == tested & sweep_keys
    assert {p for p, _, _ in got} == {"sweeps"} and all(units == [] for _, _, units in got)
    conf = scaleout.restored_trainings(["confirmatory"], scale)
    keys = [tables_key(j, base) for _, j, _ in conf]
    assert len(keys) == len(set(keys)) and {p for p, _, _ in conf} == {"sweeps", "multiverse"}
    for phase, job, units in conf:
        assert phase == "sweeps" or (units and all(u.job == job and u.after for u in units))
    assert set(keys) <= {tables_key(u.job, base) for u in plans["confirmatory"][1] if u.after}


def test_a_split_training_runs_its_seeds_side_by_side_and_its_tests_wait_for_all():
    """A training of 3 seeds (3 + 3 + 4 split, 6 whole) and its test (1): whole it takes 7 on any
    number of workers; split on 3 workers 5 (the test waits for the slowest seed)."""
    phase = scaleout.Phase("toy", "plan order")
    t = phase.add("train", 6.0, by_seed=[3.0, 3.0, 4.0])
    phase.add("test", 1.0, t)
    split = phase.split()
    assert phase.trainings == 1 and split.trainings == 0 and split.needs[-1] == (0, 1, 2)
    assert scaleout.simulate(phase, 3)[0] == 7.0 and scaleout.simulate(split, 3)[0] == 5.0
    wall = scaleout.predict([phase], [1, 3], split=True).query("phase == 'toy'")["wall min"].to_numpy() * 60
    assert list(wall) == [7.0, 5.0]  # one worker: not more workers than trainings, so whole


@pytest.mark.slow
def test_the_times_file_states_what_the_model_predicts():
    """boxpush/data/times.json's predicted rebuilds, whole and split by seed, are the scale-out model's
    to the minute, on 4, 16 and 64 workers (and 2, split)."""
    from boxpush.cli.times import load_times

    stated = load_times()["predicted"]
    phases = scaleout.rebuild_phases("paper")
    for kind, split in (("rebuild", False), ("rebuild split by seed", True)):
        workers = [int(w) for w in stated[kind]]
        got = scaleout.speedup(scaleout.predict(phases, workers, split=split)).set_index("workers")["wall min"]
        for w in workers:
            assert abs(got[w] - stated[kind][str(w)] / 60) <= 1.0, (kind, w, got[w])
