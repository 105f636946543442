"""Tests of boxpush.study.declaration and the registry of studies: a study added as a contributor adds one."""

import io

import pytest

from boxpush import Config
from boxpush.io.cache import ResultCache
from boxpush.study import companion, scaleout
from boxpush.study.declaration import Study, scale_of
from boxpush.study.multiverse import TestUnit, describe_piece, run_plan, unit_schema
from boxpush.study.sweep import Job

TINY = Config(max_steps=20)

# --- the toy study, as CONTRIBUTING.md's "Adding a study" writes one in its own module ---------------

SCALES = {"quick": {"seeds": (0,), "rounds": 2, "rounds_per_map": 1, "maps": (0,)}}


def plan(scale: str = "quick") -> tuple[list[Job], list[TestUnit]]:
    s = scale_of(SCALES, scale)
    job = Job("single", s["seeds"], s["rounds"], label="toy")
    return [job], [TestUnit(job, after, "fig6", "restart", True, s["rounds_per_map"], s["maps"])
                   for after in (False, True)]


def run(scale: str = "quick", *, cache=None, workers=None, scheduler=None, progress=None):
    return run_plan(*plan(scale), base=TINY, cache=ResultCache(cache), workers=workers, scheduler=scheduler,
                    progress=progress)


def missing(scale: str, cache: ResultCache) -> list[str]:
    return [f"the toy study's {describe_piece(('test', u))} unit" for u in plan(scale)[1]
            if not cache.is_valid(u.key(TINY), unit_schema(u, TINY))]


TOY = Study("toy", SCALES, run, missing, lambda scale, base=None, cache=None: {"toy": plan(scale)}, run, what="toy")

# -------------------------------------------------------------------------------------------------------


@pytest.fixture
def registered(monkeypatch, tmp_path):
    """The toy study added to the registry (the contributor's one line), its tables in a temporary store."""
    monkeypatch.setenv("BOXPUSH_TABLES", str(tmp_path / "tables"))
    monkeypatch.setitem(companion.STUDIES, "toy", TOY)
    return tmp_path / "cache"


def test_a_registered_study_is_planned_run_read_back_and_no_longer_missing(registered):
    """A new study in STUDIES is listed by missing(), priced by the scale-out model, run by run_all at a
    tiny scale into a temporary cache, read back from it without computing, and then missing nothing."""
    gaps = companion.missing("quick", cache=registered)
    assert [g for g in gaps if g.startswith("the toy study's")] == missing("quick", ResultCache(registered))
    assert len(missing("quick", ResultCache(registered))) == 2
    assert scaleout.study_plans("quick", base=TINY, cache=ResultCache(registered))["toy"] == plan("quick")
    stream = io.StringIO()
    companion.run_all("quick", phases=["toy"], cache=registered, workers=0, stream=stream)
    assert "toy train single toy" in stream.getvalue()
    assert missing("quick", ResultCache(registered)) == []
    log = TOY.read("quick", cache=registered, workers=0)
    assert len(log) == 2 and set(log["after"]) == {False, True} and set(log["decision"]) == {"toy"}


def test_a_study_with_an_unknown_rule_or_scale_is_one_clear_error():
    """Study refuses a rule it does not know, and scale_of names the scales a study has."""
    with pytest.raises(ValueError, match="rule 'fastest'"):
        Study("bad", SCALES, run, missing, lambda scale, base=None, cache=None: {}, run, rule="fastest")
    with pytest.raises(ValueError, match=r"scale 'paper' is unknown: choose one of \['quick'\]"):
        scale_of(SCALES, "paper")


def test_the_registry_lists_every_study_once_in_run_order():
    """companion.STUDIES holds the sweeps first and each study under its own name."""
    names = list(companion.STUDIES)
    assert names[0] == "sweeps" and companion.STUDIES["sweeps"].core
    assert all(study.name == name for name, study in companion.STUDIES.items())
    assert [s.name for s in companion.chosen(multiverse=False)] == ["sweeps"]
