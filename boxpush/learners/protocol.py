"""The `Learner` protocol: what the engine asks of a learner, the test-time exploration
modes, and the check of the actions a learner returns (`checked_actions`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, ClassVar, Protocol, runtime_checkable

import numpy as np

from ..engine.jitcache import njit
from ..engine.state import N_STATES
from ..engine.world import N_ACTIONS
from ..safeio import short

if TYPE_CHECKING:
    from ..config import Config


EXPLORATION_MODES = ("train", "floor", "greedy", "greedy_random")
"""Test-time exploration: "train" explores as in training; "floor" holds the exploration at
its training floor from the start of a round (Boltzmann: τ = τ_min; GLIE: as "train", its
ε already decays with the visits); "greedy" takes no random action (argmax with the
learner's own tie rule; Boltzmann learners break ties at random from the robot's stream,
Team Q to the lowest joint index); "greedy_random" takes no random action either, and each
robot breaks the ties among its row's maximal actions uniformly at random from its own
stream, the k-th of c maximal entries for k = INT(u·c) (`equations.random_tie_argmax`): the
frozen-greedy protocol's mode (docs/decisions.md, "The second referee round"), under which
zero tables are a team pushing uniformly at random. Team Q's robots then each pick one of
the row's maximal joint actions with their own uniform and play their digit of it;
Distributed Q plays its policy π_i(s), which is always one of its row's maximal actions,
and draws only where its row was never improved (all entries equal, π_i(s) unset)."""

GREEDY_MODES = ("greedy", "greedy_random")
"""The modes that take no random action beyond breaking ties."""


class LearnerError(ValueError):
    """A learner's `act` returned something that is not every robot's action (`checked_actions`)."""


class LearnerTypeError(LearnerError, TypeError):
    """A learner's `act` returned something that is not an integer array (`checked_actions`)."""


@njit
def actions_in_range(actions, n_actions):
    """Whether every entry of actions (B, n) is in 0..n_actions-1 (`checked_actions`'s one compiled call)."""
    for b in range(actions.shape[0]):
        for i in range(actions.shape[1]):
            if not 0 <= actions[b, i] < n_actions:
                return False
    return True


def checked_actions(learner, a, n_worlds: int, n_robots: int, n_actions: int = N_ACTIONS) -> np.ndarray:
    """`a`, what ``learner.act`` returned, as an int64 array (B, n), once it is checked to be every
    robot's action: an integer array (not bool, float or object) of shape (n_worlds, n_robots),
    each entry in 0..n_actions-1. Else `LearnerError` (a `LearnerTypeError` for the wrong type)
    naming the learner and the problem, in one line.

    Why: the kernels index their tables and the action geometry with the actions unchecked
    (numba does not check bounds): 6 for six actions wrote past a Q row, -1 played action 5,
    2**40 or a batch of the wrong length crashed the interpreter, a float array failed in
    numba's typing. The engine calls this on every `act` it makes itself (`run_rounds`' step
    by step loop, `fused.FusedLoop`'s single steps); a fused loop computes its actions in
    the package's own kernels and is used only for the package's own loops
    (`rounds.fused_loop`). The common case costs two comparisons and one compiled call.
    """
    if (type(a) is np.ndarray and a.dtype == np.int64 and a.shape == (n_worlds, n_robots)
            and actions_in_range(a, n_actions)):
        return a
    cls = type(learner)
    who = f"learner {getattr(learner, 'algorithm', '') or cls.__qualname__!r} ({cls.__module__}.{cls.__qualname__})"
    want = f"every robot's action, an integer array of shape ({n_worlds}, {n_robots}) with values 0..{n_actions - 1}"
    try:
        arr = np.asarray(a)
    except Exception:  # noqa: BLE001 - an object numpy cannot read: its own failure, not ours
        arr = np.asarray(None)
    if arr.dtype.kind not in "iu":
        kind = f"{type(a).__name__} {short(a)}" if arr.dtype.kind == "O" or arr.ndim == 0 else f"{arr.dtype} values"
        raise LearnerTypeError(f"{who}: act returned {kind}; it must return {want}")
    if arr.shape != (n_worlds, n_robots):
        raise LearnerError(f"{who}: act returned shape {arr.shape}; it must return {want}")
    bad = arr[(arr < 0) | (arr >= n_actions)]
    if bad.size:
        raise LearnerError(f"{who}: act returned action {int(bad.flat[0])}, outside 0..{n_actions - 1}; "
                           f"it must return {want}")
    return np.ascontiguousarray(arr, dtype=np.int64)


@runtime_checkable
class Learner(Protocol):
    """What the engine asks of a learner (training, evaluation, files, rendering, figures).

    A learner is the robots of B independent worlds, one team per world. Each robot keeps its
    own tables and reads its own random stream; what reaches it is the state code, the
    actions it is allowed to see and the shared reward. All arrays have a leading world axis.

    Construction: ``cls(config, n_worlds, streams, arrays=None, *, share_tables=True,
    exploration="train", n_states=N_STATES, n_actions=N_ACTIONS)``; `arrays` (named as
    `array_specs` says) restores a previous `export`.

    Optional, for speed: ``fused_step() -> (fused.Kernels, arrays) | None``, the compiled
    act and learn kernels that the engine's one fused loop runs step after step inside one
    call (`boxpush.engine.fused`); without it the engine calls `act` and `update` every step, which
    computes the same. Only the package's own kernels are run fused (`rounds.fused_loop`);
    every `act` the engine calls is checked (`checked_actions`).
    """

    algorithm: ClassVar[str]
    config: Config
    exploration: str
    share_tables: bool

    @classmethod
    def array_specs(cls, config: Config, n_worlds: int, *, share_tables: bool = True,
                    n_states: int = N_STATES, n_actions: int = N_ACTIONS) -> dict[str, tuple[tuple[int, ...], str]]:
        """Name -> (shape, dtype) of every array the learner carries; "q" comes first."""

    @classmethod
    def table_bytes(cls, n_robots: int, *, shared: bool = True, n_states: int = N_STATES,
                    n_actions: int = N_ACTIONS, itemsize: int = 8) -> int:
        """Memory of one team's learned tables (the arrays that grow with states x actions)."""

    @classmethod
    def extra_streams(cls, config: Config) -> int:
        """Random streams per world beyond one per robot (e.g. a team stream); usually 0."""

    def act(self, s: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Every robot's action at state codes s (B,): (B, n) int64."""

    def update(self, s, a, r, s2, terminal, active) -> None:
        """Learn from the executed actions a (B, n), the shared reward r (B,) and s2 (B,);
        no bootstrap where `terminal`; nothing where a world rests (not `active`)."""

    def new_round(self, worlds: np.ndarray) -> None:
        """A round starts in the worlds of the boolean mask `worlds` (B,)."""

    def export(self) -> dict[str, np.ndarray]:
        """Copies of the learner's named arrays (as `array_specs` names them)."""

    def restore(self, arrays: Mapping[str, np.ndarray]) -> None:
        """Overwrite the learner's arrays in place with `arrays` (same names and shapes)."""

    def greedy_actions(self, s: np.ndarray) -> np.ndarray:
        """Each robot's greedy action at s (B,), ties to the lowest index: (B, n)."""

    def q_of_state(self, state: int) -> np.ndarray:
        """The Q values of one state, for traces (Fig. 5): leading axes (B, robots or copies)."""
