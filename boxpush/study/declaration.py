"""What a study of the companion declares: its name, scales, plan, how to run it, what of it
the results cache lacks, and how to read its results.

Each experiment declares one `Study` (or several, for a file holding more than one phase) in
its own module; `boxpush.study.companion.STUDIES` lists them in the order
`companion.run_all` runs them, and every consumer reads that one list: `run_all`,
`companion.missing`, the scale-out model (`scaleout.study_plans`, `scaleout.rebuild_phases`),
``benchmarks/rebuild.py`` and the ``study`` command. Nothing here computes a result.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from .runner import describe_piece
from .schedule import Progress

RULES = ("longest first", "plan order", "in process")
"""How a study hands its pieces to the workers (`runner.run_pieces`; `scaleout.simulate`
replays them): every piece at once, longest first (a sweep); a piece per free worker slot,
in plan order (a plan of trainings and test units); one at a time in this process."""


def scale_of(scales: Mapping[str, dict], scale: str) -> dict:
    """`scales[scale]`, or one clear error naming the scales there are."""
    if scale not in scales:
        raise ValueError(f"scale {scale!r} is unknown: choose one of {sorted(scales)}")
    return scales[scale]


def named_progress(stream, what: str) -> Progress:
    """A `Progress` printing to `stream` whose piece lines start with `what`."""
    return Progress(stream, describe=lambda piece: f"{what} {describe_piece(piece)}")


@dataclass(frozen=True)
class Study:
    """One experiment of the companion, declared.

    ``compute(scale, *, cache, progress, workers, scheduler)`` computes what the results cache
    lacks (its logs returned, or None); ``missing(scale, cache)`` names each result not
    (validly) in the cache, one line each; ``plans(scale, base, cache)`` gives its pieces by
    phase name, each (training jobs, test units), for the scale-out model; ``read`` is the
    function the notebooks call for its results (it computes only what is missing)."""

    name: str
    """The phase name (`run_all(phases=...)`, ``benchmarks/rebuild.py --phases``)."""
    scales: Mapping[str, dict]
    """The study's parameters per scale name ("paper", "quick")."""
    compute: Callable
    missing: Callable
    plans: Callable
    read: Callable
    rule: str = "plan order"
    """One of `RULES`."""
    what: str | None = None
    """How its progress lines name a piece (None: the sweep's own lines, or no progress)."""
    core: bool = False
    """Run by ``run_all(multiverse=False)`` too (the sweeps); the others are the multiverse's."""

    def __post_init__(self):
        if self.rule not in RULES:
            raise ValueError(f"study {self.name!r}: rule {self.rule!r} is not one of {RULES}")

    def run(self, scale: str, *, cache, stream=None, workers: int | None = None,
            scheduler: str | None = None) -> Progress | None:
        """Compute what the cache lacks at `scale`, its progress to `stream`; returns the
        `Progress` (None for a study run in process)."""
        progress = None if self.rule == "in process" else (
            Progress(stream) if self.what is None else named_progress(stream, self.what))
        kw = {} if progress is None else {"progress": progress, "workers": workers, "scheduler": scheduler}
        self.compute(scale, cache=cache, **kw)
        return progress
