"""The learners: the `Learner` protocol, the shared equations with their compiled kernels
(`equations`), the registry and one module per learner (its own rules and kernels).

`registry` names the learners; `load_builtins` imports every other module of this package,
each of which registers its learner, so adding a learner is adding one file. This package
loads nothing at import: its public names (below) are loaded on first use (PEP 562), so
`boxpush.learners.registry` can be imported by `boxpush.config` without loading the learners
(which import the engine, which imports `config`): the registry <-> learners loop is the one
declared import cycle of the package (tests/test_architecture.py).
"""

from __future__ import annotations

import importlib
import pkgutil

_EXPORTS = {
    "protocol": ("EXPLORATION_MODES", "GREEDY_MODES", "Learner", "LearnerError", "LearnerTypeError", "checked_actions"),
    "equations": ("boltzmann_probabilities", "glie_epsilon", "joint_actions", "joint_index", "q_update",
                  "random_tie_argmax", "tied_argmax", "sample_categorical"),
    "streams": ("RobotStreams",),
    "base": ("TabularLearner", "table_bytes"),
    "registry": ("get_learner", "learner_names", "register_learner"),
    "single_q": ("SingleQ",),
    "team_q": ("TeamQ",),
}
_HOME = {name: module for module, names in _EXPORTS.items() for name in names}
FIRST = ("single_q", "team_q")
"""The paper's learners, registered first (`registry.learner_names` lists them first)."""
SUPPORT = frozenset({"base", "equations", "kalman", "params", "protocol", "registry", "streams"})
"""Modules of this package that hold no learner."""


def load_builtins() -> list[str]:
    """Import every learner module of this package (each registers its learner); their names,
    in the order the registry lists their learners: the paper's two first, then the others
    by name."""
    rest = sorted(m.name for m in pkgutil.iter_modules(__path__) if m.name not in SUPPORT and m.name not in FIRST)
    modules = [f"{__name__}.{name}" for name in (*FIRST, *rest)]
    for module in modules:
        importlib.import_module(module)
    return modules


def __getattr__(name: str):
    """Load a public name's module the first time the name is used."""
    module = _HOME.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))


__all__ = sorted(_HOME)
