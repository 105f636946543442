"""The learners: one module per learner, the `Learner` protocol and the shared array functions.

Every module of this package is imported here, and each registers its learner with
`boxpush.registry`, so adding a learner is adding one file.
"""

from __future__ import annotations

import importlib
import pkgutil

from ..registry import get_learner, learner_names, register_learner
from .base import (
    EXPLORATION_MODES,
    Learner,
    LearnerError,
    LearnerTypeError,
    RobotStreams,
    TabularLearner,
    boltzmann_probabilities,
    checked_actions,
    glie_epsilon,
    joint_actions,
    joint_index,
    q_update,
    random_tie_argmax,
    sample_categorical,
    table_bytes,
)
from .single_q import SingleQ
from .team_q import TeamQ

for _m in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
    if _m.name != "base":
        importlib.import_module(f"{__name__}.{_m.name}")

__all__ = [
    "EXPLORATION_MODES", "Learner", "LearnerError", "LearnerTypeError", "RobotStreams", "SingleQ", "TabularLearner",
    "TeamQ",
    "boltzmann_probabilities", "checked_actions", "get_learner", "glie_epsilon", "joint_actions", "joint_index",
    "learner_names", "q_update", "random_tie_argmax", "register_learner", "sample_categorical", "table_bytes",
]
