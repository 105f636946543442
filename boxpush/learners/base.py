"""A base class for tabular learners (`TabularLearner`) and the size of a team's tables.

The paper's two learners (`single_q`, `team_q`) and the later cooperative learners each live
in their own module of this package, vectorised over a batch of independent worlds. What
they share is split by concern: the `Learner` protocol (`protocol`), the paper's shared
equations and their compiled kernels (`equations`), the robots' random streams (`streams`),
their own parameters (`params`) and the memory their tables live in
(`boxpush.engine.memory`).

Each robot is its own learner: it has its own Q table and its own random stream, and what
reaches it is the state code, its own action (and, for Team Q, its peers' actions, which
Team Q assumes it observes) and the shared reward. Arrays have a leading world axis B.

The learner of a run is chosen by name (`Config.algorithm`) from `boxpush.learners.registry`.

Decision: a terminal step (the goal reached) does not bootstrap, r + 0; a step cut by the
step limit does, since the task itself had not ended.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..checks import ConfigError
from ..engine.memory import cow_take, lazy_zeros
from ..engine.state import N_STATES
from ..engine.world import N_ACTIONS
from .protocol import EXPLORATION_MODES, GREEDY_MODES
from .registry import get_learner, learner_params
from .streams import RobotStreams

if TYPE_CHECKING:
    from ..config import Config


class TabularLearner:
    """Base class of the tabular learners: keeps the config, the streams and the named arrays.

    A subclass sets `array_specs` and `table_bytes` and writes `act`, `update`, `new_round`;
    its arrays are `self.arrays[name]` (also reachable as attributes, e.g. ``self.q``), made
    zero (or `initial_values()[name]`) or copied from the given `arrays` (with `teams`, world
    b's from row ``teams[b]`` of each given array, copy-on-write: `cow_take`).
    """

    algorithm: ClassVar[str] = ""
    label: ClassVar[str] = ""
    """A name for titles and legends (default: the algorithm name)."""
    READS_Q_INIT: ClassVar[bool] = False
    """Whether the learner starts its "q" table at `Config.q_init` (single-agent Q, Team Q and
    the learners built on them); one that does not refuses a `q_init` other than 0."""
    Params: ClassVar[type | None] = None
    """The learner's own parameters (a `learners.params.LearnerParams` subclass), or None;
    ``self.params`` holds the config's values, checked when the learner is made."""

    def __init__(self, config: Config, n_worlds: int, streams: RobotStreams,
                 arrays: Mapping[str, np.ndarray] | None = None, *, share_tables: bool = True,
                 exploration: str = "train", n_states: int = N_STATES, n_actions: int = N_ACTIONS,
                 teams: np.ndarray | None = None):
        if exploration not in EXPLORATION_MODES:
            raise ValueError(f"exploration = {exploration!r} is invalid: must be one of {EXPLORATION_MODES}")
        if config.q_init != 0.0 and not self.READS_Q_INIT:
            raise ConfigError(f"Config.q_init = {config.q_init!r} is invalid for learner {self.algorithm!r}: "
                              "it starts no table at q_init (single-agent Q and Team Q do); leave it 0")
        self.config = config
        self.params = learner_params(type(self), config)  # its own, checked; another learner's refused
        self.n_worlds = n_worlds
        self.streams = streams
        self.exploration = exploration
        self.n_states, self.n_actions = n_states, n_actions
        specs = self.array_specs(config, n_worlds, share_tables=share_tables, n_states=n_states,
                                 n_actions=n_actions)
        self.share_tables = share_tables
        init = self.initial_values()
        self.arrays: dict[str, np.ndarray] = {}
        for name, (shape, dtype) in specs.items():
            if arrays is not None and name in arrays and teams is not None:
                given = np.asarray(arrays[name], dtype=dtype)
                self.arrays[name] = cow_take(given, teams)  # copied page by page, as written
                if self.arrays[name].shape != shape:
                    raise ValueError(f"array {name!r} of teams {list(teams)[:4]}...: shape "
                                     f"{self.arrays[name].shape}, expected {shape}")
            elif arrays is not None and name in arrays:
                given = np.asarray(arrays[name], dtype=dtype)
                self.arrays[name] = np.array(np.broadcast_to(given, shape), dtype=dtype)
            elif init.get(name, 0) == 0:
                self.arrays[name] = lazy_zeros(shape, dtype)
            else:
                self.arrays[name] = np.full(shape, init[name], dtype=dtype)
        n = config.n_robots
        self._robots = np.arange(n)

    def __getattr__(self, name: str):
        arrays = self.__dict__.get("arrays")
        if arrays is not None and name in arrays:
            return arrays[name]
        raise AttributeError(f"{type(self).__name__!r} has no attribute {name!r}")

    @property
    def is_greedy(self) -> bool:
        """Whether the test-time mode takes no random action beyond ties ("greedy", "greedy_random")."""
        return self.exploration in GREEDY_MODES

    @property
    def random_ties(self) -> bool:
        """Whether each robot breaks its ties at random from its own stream ("greedy_random")."""
        return self.exploration == "greedy_random"

    def keeps(self, owner: type, *methods: str) -> bool:
        """Whether this learner's class uses `owner`'s own `methods` (a subclass that changes one
        of them must not inherit `owner`'s fused form of them: `fused`)."""
        return all(getattr(type(self), m) is getattr(owner, m) for m in methods)

    def initial_values(self) -> dict[str, float]:
        """Start value of each array (default 0)."""
        return {}

    @classmethod
    def extra_streams(cls, config: Config) -> int:
        return 0

    def export(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self.arrays.items()}

    def restore(self, arrays: Mapping[str, np.ndarray]) -> None:
        for k, v in self.arrays.items():
            v[...] = arrays[k]

    def rows(self, name: str = "q") -> tuple[np.ndarray, np.ndarray]:
        """Flat row view of a (B, k, S, m) table and its row offsets (B, k): row (b, i, s) is
        row base[b, i] + s. One flat take is much cheaper than numpy's multi-array indexing."""
        t = self.arrays[name]
        b, k, n_states = t.shape[:3]
        base = (np.arange(b)[:, None] * k + np.arange(k)[None, :]) * n_states
        return t.reshape(-1, t.shape[-1]), base

    def greedy_actions(self, s: np.ndarray) -> np.ndarray:
        """Argmax of each robot's own table row (B, n, S, m tables), ties to the lowest index."""
        return self.arrays["q"][np.arange(len(s))[:, None], self._robots[None, :], s[:, None]].argmax(axis=-1)

    def q_of_state(self, state: int) -> np.ndarray:
        return self.arrays["q"][:, :, state].copy()


def per_robot_table_bytes(n_robots: int, *, n_states: int = N_STATES, n_actions: int = N_ACTIONS,
                          itemsize: int = 8) -> int:
    """n·S·m: one (S, m) table per robot."""
    return n_robots * n_states * n_actions * itemsize


def table_bytes(algo: str, n_robots: int, *, shared: bool = True, n_states: int = N_STATES,
                n_actions: int = N_ACTIONS, itemsize: int = 8) -> int:
    """Memory of one team's tables under learner `algo` (e.g. n·S·m for "single", S·m^n per
    copy for "team", one copy when shared, n otherwise)."""
    return get_learner(algo).table_bytes(n_robots, shared=shared, n_states=n_states, n_actions=n_actions,
                                         itemsize=itemsize)
