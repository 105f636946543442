"""The two learners of the paper, vectorised over a batch of independent worlds.

Each robot is its own learner: it has its own Q table and its own random stream, and what
reaches it is the state code, its own action (and, for Team Q, its peers' actions, which
Team Q assumes it observes) and the shared reward. Arrays have a leading world axis B.

* `SingleQ` (Sec. II): Boltzmann selection with temperature τ, τ ← 0.999·τ each step
  (floor `Config.tau_min`), and the update
  Q(s, a_k) ← (1 - ε)·Q(s, a_k) + ε·(r + β·max_a Q(s', a)).
* `TeamQ` (Sec. III, Littman's Team Q / friend-Q): Q over state × joint action. Each robot
  plays its part of the greedy joint action; ties go to the lowest joint index, the same
  rule for every robot. GLIE exploration: with probability glie_c / n(s)^p, n(s) the visits
  to s so far, a robot plays a uniformly random action of its own instead. The update uses
  the joint action actually executed:
  Q(s, a*) ← (1 - ε)·Q(s, a*) + ε·(r + β·max_a Q(s', a)).

The per-step loops (the draws, the greedy joint action, the updates) run in the compiled
kernels of `boxpush.kernels`; the array functions below (`boltzmann_probabilities`,
`sample_categorical`, `q_update`, `glie_epsilon`, `joint_index`) are the equations they
compute, and the reference the kernels are tested against.

Decision: a terminal step (the goal reached) does not bootstrap, r + 0; a step cut by the
step limit does, since the task itself had not ended.

Team Q tables are provably identical across the robots of a world (same initial zeros,
same state, same executed joint action, same reward, same deterministic update), so by
default one copy per world is stored and read by every robot (``share_tables=True``). With
``share_tables=False`` each robot keeps and updates its own copy; a test checks the copies
stay equal, which is what licenses the sharing.
"""

from __future__ import annotations

import numpy as np

from . import kernels
from .config import Config
from .state import N_STATES
from .world import N_ACTIONS


def boltzmann_probabilities(q, tau) -> np.ndarray:
    """P(a_k) = exp(Q(s,a_k)/τ) / Σ_l exp(Q(s,a_l)/τ) (Sec. II), computed stably.

    q (..., m), tau broadcastable to q[..., 0]. Subtracting the row maximum before exp keeps
    every term in (0, 1], so no overflow at small τ.
    """
    z = np.asarray(q, dtype=float) / np.asarray(tau, dtype=float)[..., None]
    z = z - z.max(axis=-1, keepdims=True)
    p = np.exp(z)
    return p / p.sum(axis=-1, keepdims=True)


def sample_categorical(p, u) -> np.ndarray:
    """Inverse-CDF draw of one index per row of p (..., m) with uniforms u (...)."""
    cdf = np.cumsum(p, axis=-1)
    k = (u[..., None] * cdf[..., -1:] >= cdf).sum(axis=-1)
    return np.minimum(k, p.shape[-1] - 1)


def q_update(q_sa, r, q_next_max, terminal, epsilon, beta) -> np.ndarray:
    """The Q update of Secs. II-III: (1 - ε)·Q(s,a) + ε·(r + β·max_a' Q(s',a')); no bootstrap
    at a terminal step."""
    target = r + np.where(terminal, 0.0, beta * q_next_max)
    return (1.0 - epsilon) * q_sa + epsilon * target


def glie_epsilon(visits, c, power) -> np.ndarray:
    """GLIE exploration probability c / n(s)^power, n(s) ≥ 1 the visits to s including this one."""
    return c / np.maximum(visits, 1) ** power


def joint_index(actions, n_actions: int = N_ACTIONS) -> np.ndarray:
    """Joint action (B, n) -> index in [0, m^n): robot 0 is the most significant digit."""
    idx = np.zeros(actions.shape[0], dtype=np.int64)
    for i in range(actions.shape[1]):
        idx = idx * n_actions + actions[:, i]
    return idx


def joint_actions(index, n_robots: int, n_actions: int = N_ACTIONS) -> np.ndarray:
    """Inverse of `joint_index`: (...) -> (..., n)."""
    index = np.asarray(index, dtype=np.int64)
    out = np.empty(index.shape + (n_robots,), dtype=np.int64)
    for i in range(n_robots - 1, -1, -1):
        index, out[..., i] = np.divmod(index, n_actions)
    return out


class RobotStreams:
    """One `numpy.random.Generator` per robot per world, read one uniform per robot per step.

    Drawing from B·n generators every step would cost a Python call each; instead each
    generator fills a block of `block` uniforms at a time. A robot's draws depend only on
    its own generator, so they do not depend on which other worlds share the batch.
    """

    def __init__(self, generators: list[list[np.random.Generator]], block: int = 1024):
        self.generators = generators
        self.block = block
        self._buf = np.empty((len(generators), len(generators[0]), block))
        self._pos = block

    def restart_block(self) -> None:
        """Drop the buffered draws; the next `next()` refills from the generators' state."""
        self._pos = self.block

    def next(self) -> np.ndarray:
        """The next uniform in [0, 1) of every robot: (B, n)."""
        if self._pos == self.block:
            for b, gens in enumerate(self.generators):
                for i, g in enumerate(gens):
                    g.random(out=self._buf[b, i])
            self._pos = 0
        u = self._buf[:, :, self._pos]
        self._pos += 1
        return u


class SingleQ:
    """Single-agent Q-learning for every robot (Sec. II): tables (B, n, 8192, 6)."""

    algorithm = "single"

    def __init__(self, config: Config, n_worlds: int, streams: RobotStreams,
                 q: np.ndarray | None = None, tau: np.ndarray | None = None,
                 n_states: int = N_STATES, n_actions: int = N_ACTIONS):
        self.config = config
        n = config.n_robots
        self.q = np.zeros((n_worlds, n, n_states, n_actions)) if q is None else np.array(q, dtype=float)
        self.tau = np.full(n_worlds, config.tau) if tau is None else np.array(tau, dtype=float)
        self.streams = streams
        # Row (b, i, s) of the table is row (b·n + i)·S + s of its (B·n·S, m) view: one flat
        # take is much cheaper than numpy's multi-array fancy indexing.
        self._rows = self.q.reshape(-1, self.q.shape[-1])
        self._base = (np.arange(n_worlds)[:, None] * n + np.arange(n)[None, :]) * self.q.shape[2]

    def act(self, s: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Each robot draws its action from its Boltzmann policy at state s (B,) -> (B, n)."""
        u = self.streams.next()
        out = np.empty(self._base.shape, np.int64)
        kernels.single_act(self._rows, self._base, s, self.tau, u, out)
        return out

    def update(self, s, a, r, s2, terminal, active) -> None:
        """Each robot updates Q(s, a_i) with the shared reward; then τ ← max(0.999·τ, τ_min)."""
        c = self.config
        kernels.q_learn(self._rows, self._base, s, a, r, s2, terminal, active, c.epsilon, c.beta)
        kernels.decay_tau(self.tau, active, c.tau_decay, c.tau_min)

    def new_round(self, worlds: np.ndarray) -> None:
        """Start of a round in the given worlds: τ restarts only if `tau_reset_each_round`."""
        if self.config.tau_reset_each_round:
            self.tau[worlds] = self.config.tau

    def exploration_state(self) -> dict[str, np.ndarray]:
        """What besides Q a learner carries: τ per world."""
        return {"tau": self.tau.copy()}

    def q_of_state(self, state: int) -> np.ndarray:
        """Q values of one state for every robot: (B, n, 6)."""
        return self.q[:, :, state].copy()


class TeamQ:
    """Team Q-learning (Sec. III) with GLIE exploration: tables (B, copies, 8192, 6^n)."""

    algorithm = "team"

    def __init__(self, config: Config, n_worlds: int, streams: RobotStreams,
                 q: np.ndarray | None = None, visits: np.ndarray | None = None,
                 share_tables: bool = True, n_states: int = N_STATES, n_actions: int = N_ACTIONS):
        self.config = config
        n = config.n_robots
        self.n_actions = n_actions
        self.n_joint = n_actions**n
        copies = 1 if share_tables else n
        if q is None:
            self.q = np.zeros((n_worlds, copies, n_states, self.n_joint))
        else:
            q = np.asarray(q, dtype=float)
            self.q = np.array(np.broadcast_to(q, (n_worlds, copies) + q.shape[2:]))
        self.visits = np.zeros((n_worlds, n_states), np.int64) if visits is None else np.array(visits, np.int64)
        self.streams = streams
        self._b = np.arange(n_worlds)
        copies, n_states = self.q.shape[1], self.q.shape[2]
        # flat row views, as in SingleQ: row (b, k, s) is (b·copies + k)·S + s
        self._rows = self.q.reshape(-1, self.n_joint)
        self._base = (self._b[:, None] * copies + np.arange(copies)[None, :]) * n_states  # (B, copies)
        self._vbase = self._b * n_states

    def act(self, s: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Each robot plays its part of argmax_a Q(s, a), or explores with prob. c / n(s)^p."""
        u = self.streams.next()
        out = np.empty((len(s), self.config.n_robots), np.int64)
        kernels.team_act(self._rows, self._base, self.visits.reshape(-1), self._vbase, s, active, u,
                         float(self.config.glie_c), float(self.config.glie_power), self.n_actions, out)
        return out

    def update(self, s, a, r, s2, terminal, active) -> None:
        """Every copy updates Q(s, a*) for the executed joint action a* with the shared reward."""
        c = self.config
        cols = np.empty(self._base.shape, np.int64)
        kernels.joint_columns(a, self.n_actions, self._base.shape[1], cols)
        kernels.q_learn(self._rows, self._base, s, cols, r, s2, terminal, active, c.epsilon, c.beta)

    def new_round(self, worlds: np.ndarray) -> None:
        """Nothing restarts between rounds: the visit counts (and so GLIE's ε) carry over."""

    def exploration_state(self) -> dict[str, np.ndarray]:
        """What besides Q a learner carries: the visit counts n(s) per world."""
        return {"visits": self.visits.copy()}

    def q_of_state(self, state: int) -> np.ndarray:
        """Q values of one state over joint actions: (B, copies, 6^n)."""
        return self.q[:, :, state].copy()


LEARNERS = {"single": SingleQ, "team": TeamQ}


def table_bytes(algo: str, n_robots: int, *, shared: bool = True, n_states: int = N_STATES,
                n_actions: int = N_ACTIONS, itemsize: int = 8) -> int:
    """Memory of one team's Q tables: n·S·m for "single", S·m^n per copy for "team"
    (one copy when shared, n otherwise)."""
    if algo == "single":
        return n_robots * n_states * n_actions * itemsize
    copies = 1 if shared else n_robots
    return copies * n_states * n_actions**n_robots * itemsize
