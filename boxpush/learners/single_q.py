"""Single-agent Q-learning for every robot (Wang & de Silva 2006, Sec. II).

Each robot keeps its own table Q(s, a_k) over its own six actions and draws its action
from the Boltzmann policy P(a_k) = exp(Q(s,a_k)/τ) / Σ_l exp(Q(s,a_l)/τ), τ ← 0.999·τ each
step (floor `Config.tau_min`; restart at `Config.tau` each round when
`tau_reset_each_round`). Update with the shared reward:
Q(s, a_k) ← (1 - ε)·Q(s, a_k) + ε·(r + β·max_a Q(s', a)); no bootstrap at the goal.
Arrays: q (B, n, 8192, 6), tau (B,). Compiled: the draw (`single_act`) here; the update
and the τ schedule (`equations.q_learn`, `equations.decay_tau`), which other learners share,
beside their equations.
"""

from __future__ import annotations

import math

import numpy as np

from ..engine.fused import Kernels, kernel
from ..engine.jitcache import njit
from ..engine.state import N_STATES
from ..engine.world import N_ACTIONS
from . import equations
from .base import TabularLearner, per_robot_table_bytes
from .registry import register_learner


@njit
def single_act(rows, base, s, tau, u, active, out):
    """Boltzmann draw of every robot (Sec. II), as `equations.boltzmann_probabilities` then
    `equations.sample_categorical`. rows (R, m) flat table view; base (B, n) row offsets.
    A resting world (not `active`) plays action 0, which nothing executes."""
    m = rows.shape[1]
    z, p, cdf = np.empty(m), np.empty(m), np.empty(m)
    for b in range(base.shape[0]):
        if not active[b]:
            out[b, :] = 0
            continue
        for i in range(base.shape[1]):
            row = base[b, i] + s[b]
            z_max = -math.inf
            for k in range(m):
                z[k] = rows[row, k] / tau[b]
                z_max = max(z_max, z[k])
            total = 0.0
            for k in range(m):
                d = z[k] - z_max
                # exp(0) is 1 and exp(d) rounds to 0 below -745.2: exactly what exp returns, for
                # a greedy entry (every entry of an unvisited row) and at a low τ without the call
                p[k] = 1.0 if d == 0.0 else (0.0 if d < -746.0 else math.exp(d))
                total += p[k]
            out[b, i] = equations.draw_from_weights(p, total, cdf, u[b, i])


@njit
def single_move(rows, base, s, tau, u, active, tied, out):
    """Every robot's Boltzmann draw (`single_act`), or where `tied` ("greedy_random" mode) its
    greedy action with ties at random from its own uniform (`equations.greedy_random_act`)."""
    if tied:
        equations.greedy_random_act(rows, base, s, u, active, out)
    else:
        single_act(rows, base, s, tau, u, active, out)


@kernel
def fused_act(s, active, u, out, rows, base, tau, epsilon, beta, decay, floor, tied):
    """`SingleQ.act` in the fused loop (`fused.Kernels`): every robot's Boltzmann draw
    (`single_move`)."""
    single_move(rows, base, s, tau, u, active, tied, out)


@kernel
def fused_learn(s, a, r, s2, terminal, active, u, rows, base, tau, epsilon, beta, decay, floor, tied):
    """`SingleQ.update` in the fused loop: the Q update (`equations.q_learn`), then τ decays."""
    equations.q_learn(rows, base, s, a, r, s2, terminal, active, epsilon, beta)
    equations.decay_tau(tau, active, decay, floor)


KERNELS = Kernels(fused_act, fused_learn)


@register_learner("single")
class SingleQ(TabularLearner):
    """Single-agent Q-learning for every robot (Sec. II): tables (B, n, 8192, 6)."""

    label = "single-agent Q"
    READS_Q_INIT = True

    @classmethod
    def array_specs(cls, config, n_worlds, *, share_tables=True, n_states=N_STATES, n_actions=N_ACTIONS):
        return {"q": ((n_worlds, config.n_robots, n_states, n_actions), "float64"), "tau": ((n_worlds,), "float64")}

    @classmethod
    def table_bytes(cls, n_robots, *, shared=True, n_states=N_STATES, n_actions=N_ACTIONS, itemsize=8):
        return per_robot_table_bytes(n_robots, n_states=n_states, n_actions=n_actions, itemsize=itemsize)

    def initial_values(self):
        """τ starts at `Config.tau`, every Q entry at `Config.q_init` (0 but for the optimism-matched control)."""
        return {"tau": self.config.tau, "q": self.config.q_init}

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._rows, self._base = self.rows("q")

    def act(self, s: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Each robot draws its action from its Boltzmann policy at state s (B,) -> (B, n);
        in "greedy" and "greedy_random" mode it plays its argmax, ties at random from its stream
        (the same actions in an active world: `equations.random_tie_argmax`)."""
        u = self.streams.next()
        if self.exploration == "greedy":
            q = self._rows[self._base + s[:, None]]
            return equations.random_tie_argmax(q, u[:, : self._base.shape[1]])
        out = np.empty(self._base.shape, np.int64)
        single_move(self._rows, self._base, s, self.tau, u, active, self.random_ties, out)
        return out

    def fused_step(self):
        """The fused form of `act` then `update` (`KERNELS`): not in "greedy" mode (its ties
        are numpy's, step by step; "greedy_random" plays the same actions fused), nor for a
        subclass that changes either (it gives its own)."""
        if self.exploration == "greedy" or not self.keeps(SingleQ, "act", "update", "decay_tau"):
            return None
        return KERNELS, self.fused_arrays()

    def fused_arrays(self) -> dict:
        """The arrays and numbers `KERNELS` take after the step's own, by name (`fused.Kernels`)."""
        c = self.config
        return dict(rows=self._rows, base=self._base, tau=self.tau, epsilon=float(c.epsilon), beta=float(c.beta),
                    decay=float(c.tau_decay), floor=float(c.tau_min), tied=self.random_ties)

    def update(self, s, a, r, s2, terminal, active) -> None:
        """Each robot updates Q(s, a_i) with the shared reward; then τ ← max(0.999·τ, τ_min)."""
        c = self.config
        equations.q_learn(self._rows, self._base, s, a, r, s2, terminal, active, c.epsilon, c.beta)
        self.decay_tau(active)

    def decay_tau(self, active: np.ndarray) -> None:
        """τ ← max(0.999·τ, τ_min) in every active world (Sec. II)."""
        equations.decay_tau(self.tau, active, self.config.tau_decay, self.config.tau_min)

    def new_round(self, worlds: np.ndarray) -> None:
        """Start of a round in the given worlds: τ restarts only if `tau_reset_each_round`;
        in "floor" mode τ is set to τ_min instead."""
        if self.exploration == "floor":
            self.tau[worlds] = self.config.tau_min
        elif self.config.tau_reset_each_round:
            self.tau[worlds] = self.config.tau
