"""The measured times that the README, the book and the help texts quote, from one data file
(``boxpush/data/times.json``: seconds, the load while measured, the date and how).

`stated(what)` gives the text every page uses, e.g. ``18 min 42 s at load 0.5-4.6 (2026-12-24)``,
so that a help text never says one time and the README another; tests/test_docs.py checks
that each page quotes the file's durations and no others.
"""

from __future__ import annotations

import json
from functools import cache
from importlib.resources import files

TIMES_RESOURCE = ("boxpush", "data/times.json")
"""The package and the path of the times file inside it (package data)."""


@cache
def load_times() -> dict:
    """The times file as a dict: ``times`` (name -> seconds, load, date, how) and ``predicted``."""
    package, path = TIMES_RESOURCE
    return json.loads(files(package).joinpath(path).read_text(encoding="utf-8"))


def duration(seconds: float) -> str:
    """`seconds` as the pages write it: ``10.6 s``, ``2 min 19 s``, ``4 h 16 min``."""
    if seconds < 60:
        return f"{seconds:g} s"
    whole = round(seconds)
    if whole < 3600:
        return f"{whole // 60} min {whole % 60} s"
    minutes = round(seconds / 60)
    return f"{minutes // 60} h {minutes % 60} min"


def measured(what: str) -> dict:
    """The record of `what` (a key of the file's ``times``); KeyError names the known ones."""
    times = load_times()["times"]
    if what not in times:
        raise KeyError(f"no measured time {what!r} in {TIMES_RESOURCE[1]} (known: {', '.join(times)})")
    return times[what]


def stated(what: str) -> str:
    """How long `what` took, with its load and date: ``4 h 16 min at load 2 (2 workers) (2026-12-22)``."""
    t = measured(what)
    return f"{duration(t['seconds'])} at load {t['load']} ({t['date']})"


def predicted(workers: int, split: bool = False) -> str:
    """The scale-out model's prediction of the empty-cache rebuild on `workers` Dask workers
    (`split`: its trainings split by seed where a phase has more workers than trainings)."""
    return duration(load_times()["predicted"]["rebuild split by seed" if split else "rebuild"][str(workers)])
