"""The trained tables behind the verdict, shipped with the companion: `pretrained`.

The files are those of the confirmatory study's trainings (`confirmatory.TRAININGS`), in
``data/pretrained`` in the sparse format of `boxpush.io.shipped`; this module, on the study
floor, names them, so that the file format (`io`, a floor below) knows no study.
"""

from __future__ import annotations

from pathlib import Path

from ..io.archives import FileFormatError
from ..io.shipped import PRETRAINED_DIR, file_name, load_sparse
from ..training import Tables
from .confirmatory import SINGLE, TRAININGS


def pretrained(algo: str = "team", decision: str | None = None, folder: str | Path | None = None) -> Tables:
    """The paper-scale trained tables of a training of the confirmatory study, from
    ``data/pretrained`` (never computed).

    Parameters
    ----------
    algo : {"single", "team"}
        The learner.
    decision : str, optional
        The training's label in `boxpush.study.confirmatory.TRAININGS`: for Team Q "R1", "R2"
        (the version-1 baseline, ε = c/n(s)^(1/3)), "R3", their remedies ("R1 remedy", ...)
        or "R2 3x"; "baseline" means "R2" for Team Q and "single" for single-agent Q.
        Default: "baseline".
    folder : str or Path, optional
        Where the files are (default `PRETRAINED_DIR`).

    Examples
    --------
    >>> from boxpush import evaluate, fig6_map, pretrained  # doctest: +SKIP
    >>> evaluate(pretrained("team", "R3"), fig6_map(), rounds=5)  # doctest: +SKIP
    """
    label = {"single": SINGLE, "team": "R2"}.get(algo, algo) if decision in (None, "baseline") else decision
    if label not in TRAININGS or TRAININGS[label][0] != algo:
        known = sorted(k for k, v in TRAININGS.items() if v[0] == algo)
        raise ValueError(f"no pretrained {algo!r} tables for {decision!r}: choose one of {['baseline', *known]}")
    path = Path(folder or PRETRAINED_DIR) / file_name(label)
    if not path.exists():
        raise FileFormatError(f"{path}: no such file (the pretrained tables of {algo} {label!r} are not shipped here)")
    return load_sparse(path)
