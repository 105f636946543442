"""The learner registry: it defines the algorithm names (`Config.algorithm`, the CLI's --algo).

A learner is a class that follows `boxpush.learners.Learner`. The built-in ones register
themselves when `boxpush.learners.load_builtins` imports every module of that package (on
the first look-up here), so a new learner is one new file; user code calls `register_learner(name, cls)`; an
installed package can offer learners through the entry point group ``boxpush.learners``
(each entry point loads a class; its name is the algorithm name).

It also checks what a config gives a learner (`learner_params`, `check_config`): `Config`,
a floor below, imports no learner and keeps the learners' parameters as given; the learner
made from it reads its own (its ``Params``) through here, and a parameter it does not read is
refused. This module imports nothing of boxpush at load time but the lowest floor (`checks`,
`safeio`, `config`): the learner modules are loaded on the first look-up.
"""

from __future__ import annotations

import contextlib
import importlib
import sys
from collections.abc import Iterator

from ..checks import ConfigError
from ..config import FIELD_NAMES, NAME
from ..safeio import clip, short

ENTRY_POINT_GROUP = "boxpush.learners"
_LEARNERS: dict[str, type] = {}
_loaded = False


def register_learner(name: str, cls: type | None = None, *, replace: bool = False):
    """Register `cls` as the learner of algorithm `name`; usable as a decorator without `cls`.

    `name` is lower-case letters, digits and underscores (it names files and CLI choices).
    Registering a taken name raises ValueError unless ``replace=True``; anything but a class
    (an instance of one, a function) raises TypeError: the engine calls the class's
    classmethods and makes one learner per run.
    """
    if not isinstance(name, str) or not NAME.fullmatch(name):
        raise ValueError(f"learner name {name!r} is invalid: lower-case letters, digits, '_', at most 32")

    def add(c: type) -> type:
        if not isinstance(c, type):
            what = f"an instance of {type(c).__qualname__}" if hasattr(type(c), "act") else f"a {type(c).__qualname__}"
            raise TypeError(f"learner {name!r}: {short(c)} is {what}, not a class: register the class itself")
        missing = [m for m in ("act", "update", "new_round", "export", "restore", "array_specs", "table_bytes")
                   if not callable(getattr(c, m, None))]
        if missing:
            raise TypeError(f"learner {name!r}: {c!r} lacks {missing} of the Learner protocol")
        if name in _LEARNERS and _LEARNERS[name] is not c and not replace:
            raise ValueError(f"learner name {name!r} is taken by {_LEARNERS[name].__qualname__}")
        known = getattr(c, "algorithm", "")
        if known and known != name and _LEARNERS.get(known) is c:  # a second name: keep the first intact
            c = type(c.__name__, (c,), {"__module__": c.__module__})
        c.algorithm = name
        _LEARNERS[name] = c
        return c

    return add if cls is None else add(cls)


def _load() -> None:
    """Import the built-in learners and the entry points, once."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    modules = importlib.import_module("boxpush.learners").load_builtins()
    rank = {m: i for i, m in enumerate(modules)}  # built-in ones first, in their order, whatever was imported first
    ordered = sorted(_LEARNERS.items(), key=lambda item: rank.get(item[1].__module__, len(rank)))
    _LEARNERS.clear()
    _LEARNERS.update(ordered)
    from importlib.metadata import entry_points

    register_entry_points(entry_points(group=ENTRY_POINT_GROUP))


@contextlib.contextmanager
def temporary_registrations() -> Iterator[None]:
    """Register learners for a while: on leaving, the registry holds exactly what it held on
    entering (the built-in ones loaded first). For tests and notebooks that try a learner of
    their own without leaving it behind."""
    _load()
    before = dict(_LEARNERS)
    try:
        yield
    finally:
        _LEARNERS.clear()
        _LEARNERS.update(before)


def register_entry_points(eps) -> None:
    """Register the learner class each entry point loads, under the entry point's name
    (names already registered keep their learner). An entry point that fails to load or is
    not a learner class is skipped with one warning line on stderr: an installed package's
    fault must not stop every command."""
    for ep in eps:
        if ep.name not in _LEARNERS:
            try:
                register_learner(ep.name, ep.load())
            except Exception as e:  # noqa: BLE001 - any failure of foreign code: reported, skipped
                print(f"boxpush: warning: learner entry point {ep.name!r} ({ep.value}) skipped: "
                      f"{type(e).__name__}: {clip(e, 200)}", file=sys.stderr)


def learner_names() -> tuple[str, ...]:
    """The registered algorithm names, built-in ones first, in registration order."""
    _load()
    return tuple(_LEARNERS)


def is_learner(name) -> bool:
    """Whether `name` is a registered algorithm (loads the registry only when needed)."""
    return name in _LEARNERS or (isinstance(name, str) and name in learner_names())


def learner_parameters() -> dict[str, type]:
    """Every registered learner's parameters (its ``Params``, a `learners.params.LearnerParams`):
    each prefixed name (``lenient_alpha``) -> its class, in registration order."""
    _load()
    out: dict[str, type] = {}
    for cls in _LEARNERS.values():
        params = getattr(cls, "Params", None)
        for name in params.names() if params is not None else ():
            out.setdefault(name, params)
    return out


def later_defaults() -> dict[str, object]:
    """Each registered learner parameter that was not a `Config` field in results version 1 ->
    its default. A config that gives one at its default makes the same learner as one that
    leaves it out, so the cache keys it the same (`io.cache.entry_key`); results version 1's
    parameters are listed always and keep their key as given (`config.RESULTS_V1_PARAMS`)."""
    return {name: params.defaults()[name] for name, params in learner_parameters().items() if not params.RESULTS_V1}


def get_learner(name: str) -> type:
    """The learner class of algorithm `name`; KeyError naming the known ones otherwise."""
    if not is_learner(name):
        raise KeyError(f"no learner {name!r}: known are {learner_names()}")
    return _LEARNERS[name]


def field_names() -> frozenset[str]:
    """Every name a config takes: its own fields and every registered learner's parameters."""
    return FIELD_NAMES | frozenset(learner_parameters())


def learner_params(cls: type, config):
    """The parameters `config` gives the learner class `cls`: its ``Params`` read from the
    config and checked (`learners.params.LearnerParams.of`), or None for a learner without any.

    A parameter of `config` that `cls` does not read is refused (`ConfigError`) naming the
    learner whose parameter it is: ``train --algo single --set lenient_theta=2`` would
    otherwise run single-agent Q and record a setting that changed nothing."""
    own = getattr(cls, "Params", None)
    names = own.names() if own is not None else {}
    for name, _ in config.params:
        if name not in names:
            whose = [a for a, c in learner_parameters_by_learner().items() if name in c]
            raise ConfigError(f"Config.{name}: " + (
                f"a parameter of learner {' and '.join(map(repr, whose))}, not of {cls.algorithm!r}" if whose else
                f"Config has no field {name!r} and no learner a parameter of that name"))
    return None if own is None else own.of(config)


def learner_parameters_by_learner() -> dict[str, tuple[str, ...]]:
    """Each registered learner's name -> the prefixed names of its parameters (none: ())."""
    _load()
    return {a: tuple(c.Params.names()) if getattr(c, "Params", None) is not None else () for a, c in _LEARNERS.items()}


def check_config(config) -> None:
    """Refuse (`ConfigError`, one line) a config whose algorithm is not registered, or whose
    learner parameters its learner does not read or finds invalid: what making its learner
    would refuse, checked before a run starts (the command line, a config file)."""
    if not is_learner(config.algorithm):
        raise ConfigError(f"Config.algorithm = {short(config.algorithm)} is invalid: must be one of {learner_names()}")
    learner_params(get_learner(config.algorithm), config)
