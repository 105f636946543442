"""A learner's own parameters: a small frozen dataclass beside the learner, not fields of `Config`.

`Config` holds the paper's world and protocol; a learner after the paper (or a user's)
declares its parameters as a subclass of `LearnerParams` and names it as its ``Params``::

    @dataclass(frozen=True)
    class HystereticParams(LearnerParams):
        PREFIX = "hysteretic_"
        increase: float | None = None
        decrease: float = 0.08

        def problems(self):
            ...

    @register_learner("hysteretic")
    class HystereticQ(SingleQ):
        Params = HystereticParams

Each field is known to the rest of the package by its prefixed name (``hysteretic_decrease``):
a config file, ``Config.from_dict``, ``Config.replace``, ``train --set hysteretic_decrease=0.1``
and the sweeps' overrides take it under that name, and ``Config.to_dict`` lists it under that
name (so every cache key is what it was when these were `Config` fields). `Config` keeps the
values as given and imports no learner; the learner reads its own as ``self.params``
(`registry.learner_params`, then `Params.of(config)`), checked when it is made, and a
parameter of another learner is refused then (`registry.check_config` checks the same
before a run starts).

`RESULTS_V1`: the parameters of the learners of results version 1 (distributed, hysteretic,
lenient) were `Config` fields then, so ``Config.to_dict`` lists them always, at their
defaults too, as every cache key of that version does (`config.RESULTS_V1_PARAMS` records
their names and defaults, pinned equal to these classes' by tests/test_config.py); any later
learner's parameters are listed only when given (as `config.LATER_FIELDS`), so adding a
learner changes no existing key.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar

from ..config import ConfigError


@dataclass(frozen=True)
class LearnerParams:
    """Base of a learner's parameters: subclass it with the fields and their defaults."""

    PREFIX: ClassVar[str] = ""
    """Prefix of every field's name outside the class (``Config.to_dict``, ``--set``):
    the learner's name and an underscore, e.g. ``"lenient_"``."""
    RESULTS_V1: ClassVar[bool] = False
    """Whether these were `Config` fields in results version 1 (listed in every
    ``Config.to_dict``); False for every later learner."""

    def problems(self, config) -> str | None:
        """The first invalid value as ``"NAME = VALUE is invalid: must be ..."`` (NAME prefixed),
        or None when every value is valid; override it to check the fields (`config`, the
        config they come with, for a check that depends on it, e.g. on ``n_robots``)."""
        return None

    @classmethod
    def names(cls) -> dict[str, str]:
        """Each field's prefixed name -> its name in the class, in field order."""
        return {cls.PREFIX + f.name: f.name for f in dataclasses.fields(cls)}

    @classmethod
    def defaults(cls) -> dict[str, object]:
        """Each field's prefixed name -> its default."""
        return {cls.PREFIX + f.name: f.default for f in dataclasses.fields(cls)}

    @classmethod
    def of(cls, config) -> LearnerParams:
        """The parameters a config gives (its values under the prefixed names, else the
        defaults), checked: `ConfigError` names the first invalid one."""
        given = dict(config.params)
        params = cls(**{short: given[full] for full, short in cls.names().items() if full in given})
        params.check(config)
        return params

    def check(self, config) -> None:
        """Raise `ConfigError` (``Config.NAME = VALUE is invalid: ...``) for an invalid value."""
        problem = self.problems(config)
        if problem:
            raise ConfigError(f"Config.{problem}")

    def bad(self, name: str, allowed: str) -> str:
        """The message of `problems` for field `name` (unprefixed)."""
        return f"{self.PREFIX}{name} = {getattr(self, name)!r} is invalid: must be {allowed}"
