"""The trained tables behind the verdict, shipped with the companion: `pretrained`, and their
writer, `ship`.

The files are those of the confirmatory study's trainings (`confirmatory.TRAININGS`), in
``data/pretrained`` in the sparse format of `boxpush.io.shipped`; this module, on the study
floor, names them, so that the file format (`io`, a floor below) knows no study. Each file
records the training it holds (its label, learner, config digest and the digest of its
training log, which the results cache keeps under the training's key, `sweep.train_key`);
`pretrained` checks all of it against the training its name asks for (`training_identity`), so
a file under another training's name is refused. `ship` writes one from the table store after
``make reproduce`` (or from given tables), refusing tables that are not that training's.
"""

from __future__ import annotations

from pathlib import Path

from ..io.archives import FileFormatError
from ..io.cache import ResultCache, default_cache
from ..io.logs import log_digest
from ..io.shipped import PRETRAINED_DIR, file_name, load_sparse, save_sparse
from ..io.tablestore import TableStore
from ..training import Tables
from .confirmatory import SINGLE, TRAININGS, training_job
from .sweep import train_key, train_schema


def pretrained(algo: str = "team", decision: str | None = None, folder: str | Path | None = None, *,
               scale: str = "paper", cache: ResultCache | str | None = None) -> Tables:
    """The paper-scale trained tables of a training of the confirmatory study, from
    ``data/pretrained`` (never computed), checked to be that training's.

    Parameters
    ----------
    algo : {"single", "team"}
        The learner.
    decision : str, optional
        The training's label in `boxpush.study.confirmatory.TRAININGS`: for Team Q "R1", "R2"
        (the version-1 baseline, ε = c/n(s)^(1/3)), "R3" and the remedies "R1 remedy" and
        "R3 remedy" are shipped ("R2 remedy" is a training of the study but not shipped:
        `ship` writes it once trained); "baseline" means "R2" for Team Q and "single" for
        single-agent Q. Default: "baseline".
    folder : str or Path, optional
        Where the files are (default `PRETRAINED_DIR`).
    scale : str
        The confirmatory study's scale the tables were trained at (`confirmatory.SCALES`; the
        shipped ones: "paper").
    cache : ResultCache or str, optional
        The results cache holding the training's log (default: the scale's, `default_cache`);
        when it does not hold it, the file's log digest is not checked.

    Raises
    ------
    ValueError
        If there is no such training of `algo`.
    FileFormatError
        If the file is missing, damaged, holds another training's tables (another label,
        learner, seeds, config or log) or values no training makes; the message names it.

    Examples
    --------
    >>> from boxpush import evaluate, fig6_map, pretrained  # doctest: +SKIP
    >>> evaluate(pretrained("team", "R3"), fig6_map(), rounds=5)  # doctest: +SKIP
    """
    label = {"single": SINGLE, "team": "R2"}.get(algo, algo) if decision in (None, "baseline") else decision
    if not isinstance(label, str) or label not in TRAININGS or TRAININGS[label][0] != algo:
        known = sorted(k for k, v in TRAININGS.items() if v[0] == algo)
        raise ValueError(f"no pretrained {algo!r} tables for {decision!r}: choose one of {['baseline', *known]}")
    path = Path(folder or PRETRAINED_DIR) / file_name(label)
    if not path.exists():
        raise FileFormatError(f"{path}: no such file (the pretrained tables of {algo} {label!r} are not shipped here)")
    return load_sparse(path, **training_identity(label, scale, cache))


def training_identity(label: str, scale: str = "paper", cache: ResultCache | str | None = None) -> dict:
    """What the tables of the confirmatory training `label` at `scale` are, as `load_sparse`
    takes it: their decision (the label), learner, seeds, config (with its rounds, as
    `training.Trainer` records it) and the digest of their training log in `cache`
    (`logs.log_digest`; None when the cache does not hold the log)."""
    job = training_job(label, scale)
    cache = cache if isinstance(cache, ResultCache) else ResultCache(cache or default_cache(scale))
    log = (cache.get(train_key(job), train_schema(job)) or {}).get("train")
    return {"decision": label, "algo": job.algo, "seeds": job.seeds, "config": job.config().replace(rounds=job.rounds),
            "log_sha256": None if log is None else log_digest(log)}


def ship(label: str, tables: Tables | None = None, folder: str | Path | None = None, *, scale: str = "paper",
         cache: ResultCache | str | None = None, store: TableStore | None = None) -> Path:
    """Write the shipped tables of the confirmatory training `label` (``folder/<file_name>``,
    default `PRETRAINED_DIR`): `tables`, or those the table store (`store`, default
    ``$BOXPUSH_TABLES``) keeps for it, with their identity (`training_identity`). Refused with
    `ValueError` unless they are that training's and its log is in `cache`."""
    want = training_identity(label, scale, cache)
    if want["log_sha256"] is None:
        raise ValueError(f"the training log of {label!r} is not in the results cache: ship tables with their log")
    job = training_job(label, scale)
    if tables is None:
        tables = (store or TableStore()).get(train_key(job), job)
        if tables is None:
            raise ValueError(f"the table store holds no tables of {label!r}: train them first (make reproduce)")
    if (tables.algo, tuple(tables.seeds), tables.config) != (want["algo"], want["seeds"], want["config"]):
        raise ValueError(f"these {tables.algo} tables (seeds {list(tables.seeds)[:6]}) are not those of "
                         f"the training {label!r}: another learner, seeds or config")
    return save_sparse(Path(folder or PRETRAINED_DIR) / file_name(label), tables, decision=label,
                       log_sha256=want["log_sha256"])
