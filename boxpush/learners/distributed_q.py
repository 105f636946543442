"""Distributed Q-learning (Lauer & Riedmiller, ICML 2000) for every robot.

Each robot i keeps its own q_i(s, a_i) over its own actions and a policy π_i(s), and sees
only its own action and the shared reward. Update (their eq. for deterministic cooperative
multi-agent MDPs), with no learning rate: q_i(s, a_i) ← max(q_i(s, a_i), r + β·max_a q_i(s', a))
(no bootstrap at the goal), so a value never decreases: a low reward caused by a
teammate's exploration is ignored. The policy changes only where the state's best value
strictly improves: π_i(s) ← a_i if max_a q_i(s, a) after the update > before it. This
keeps the robots on one of several optimal joint actions without communication.

Exploration (decision; the paper leaves it free): ε-greedy around π_i with the GLIE
schedule of Team Q, ε = glie_c / n(s)^p (`Config.glie_c`, `glie_power`), n(s) the visits to
s; each robot counts them from its own observations. π starts at action 0 (a1) and q at
`DistributedParams.q0` (``distributed_q0``). Arrays: q (B, n, S, m), policy (B, n, S),
visits (B, n, S).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import is_number
from ..engine.fused import Kernels, kernel
from ..engine.jitcache import njit
from ..engine.state import N_STATES
from ..engine.world import N_ACTIONS
from . import equations
from .base import TabularLearner, per_robot_table_bytes
from .params import LearnerParams
from .registry import register_learner


@dataclass(frozen=True)
class DistributedParams(LearnerParams):
    """Distributed Q's parameters (``distributed_q0``)."""

    PREFIX = "distributed_"
    RESULTS_V1 = True

    q0: float = 0.0
    """Start value of every q_i(s, a) (Lauer & Riedmiller 2000). Their q_i start at 0, a lower
    bound of the returns for non-negative rewards; values never decrease."""

    def problems(self, config) -> str | None:
        return None if is_number(self.q0) else self.bad("q0", "a finite number")


@njit
def _act(policy, visits, base, s, active, u, glie_c, glie_power, n_actions, out):
    """Each robot counts the visit, then plays π_i(s) or, with prob. c / n(s)^p, a random action.
    policy and visits are flat (B·n·S,) views; base (B, n) row offsets."""
    for b in range(base.shape[0]):
        for i in range(base.shape[1]):
            row = base[b, i] + s[b]
            if active[b]:
                visits[row] += 1
            eps = glie_c / max(visits[row], 1) ** glie_power
            if u[b, i] < eps:
                out[b, i] = min(int(u[b, i] / eps * n_actions), n_actions - 1)
            else:
                out[b, i] = policy[row]


@njit
def _act_random_ties(rows, policy, visits, base, s, active, u, q0, out):
    """"greedy_random" mode: each robot counts the visit, then plays π_i(s), which is always one
    of its row's maximal actions, or, where its row was never improved (its maximum still
    q0: π_i(s) unset, every action tied), a tied action drawn with its uniform
    (`equations.tied_argmax`)."""
    for b in range(base.shape[0]):
        for i in range(base.shape[1]):
            row = base[b, i] + s[b]
            if active[b]:
                visits[row] += 1
            if equations.row_max(rows, row) == q0:
                out[b, i] = equations.tied_argmax(rows, row, u[b, i])
            else:
                out[b, i] = policy[row]


@njit
def _learn(rows, policy, base, s, a, r, s2, terminal, active, beta):
    """The optimistic update and the strict-improvement policy rule, every robot of every active world."""
    for b in range(base.shape[0]):
        if not active[b]:
            continue
        for i in range(base.shape[1]):
            row, nxt = base[b, i] + s[b], base[b, i] + s2[b]
            old_max = equations.row_max(rows, row)
            target = equations.td_target(rows, nxt, r[b], terminal[b], beta)
            k = a[b, i]
            if target > rows[row, k]:
                rows[row, k] = target
                if target > old_max:  # max_a q(s, a) strictly improved: the policy follows
                    policy[row] = k


@njit
def _move(rows, policy, visits, base, s, active, u, glie_c, glie_power, n_actions, tied, q0, out):
    """`_act`, or where `tied` ("greedy_random" mode) `_act_random_ties`."""
    if tied:
        _act_random_ties(rows, policy, visits, base, s, active, u, q0, out)
    else:
        _act(policy, visits, base, s, active, u, glie_c, glie_power, n_actions, out)


@kernel
def fused_act(s, active, u, out, rows, policy, visits, base, glie_c, glie_power, n_actions, beta, tied, q0):
    """`DistributedQ.act` in the fused loop (`fused.Kernels`)."""
    _move(rows, policy, visits, base, s, active, u, glie_c, glie_power, n_actions, tied, q0, out)


@kernel
def fused_learn(s, a, r, s2, terminal, active, u, rows, policy, visits, base, glie_c, glie_power, n_actions, beta,
                tied, q0):
    """`DistributedQ.update` in the fused loop."""
    _learn(rows, policy, base, s, a, r, s2, terminal, active, beta)


KERNELS = Kernels(fused_act, fused_learn)


@register_learner("distributed")
class DistributedQ(TabularLearner):
    """Distributed Q-learning (Lauer & Riedmiller 2000): optimistic q_i and a policy π_i per robot."""

    label = "Distributed Q"
    Params = DistributedParams

    @classmethod
    def array_specs(cls, config, n_worlds, *, share_tables=True, n_states=N_STATES, n_actions=N_ACTIONS):
        n = config.n_robots
        return {"q": ((n_worlds, n, n_states, n_actions), "float64"),
                "policy": ((n_worlds, n, n_states), "int64"), "visits": ((n_worlds, n, n_states), "int64")}

    @classmethod
    def table_bytes(cls, n_robots, *, shared=True, n_states=N_STATES, n_actions=N_ACTIONS, itemsize=8):
        """q, and the policy π (one entry per robot and state)."""
        return per_robot_table_bytes(n_robots, n_states=n_states, n_actions=n_actions + 1, itemsize=itemsize)

    def initial_values(self):
        return {"q": self.params.q0}

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._rows, self._base = self.rows("q")

    def act(self, s: np.ndarray, active: np.ndarray) -> np.ndarray:
        """π_i(s), or a random action with the GLIE probability (never in the greedy modes;
        "greedy_random" draws where π_i(s) is unset: `_act_random_ties`)."""
        c = self.config
        u = self.streams.next()
        out = np.empty(self._base.shape, np.int64)
        glie_c = 0.0 if self.is_greedy else float(c.glie_c)
        _move(self._rows, self.policy.reshape(-1), self.visits.reshape(-1), self._base, s, active, u, glie_c,
              float(c.glie_power), self.n_actions, self.random_ties, float(self.params.q0), out)
        return out

    def fused_step(self):
        """The fused form of `act` then `update` (`KERNELS`), unless a subclass changes either."""
        if not self.keeps(DistributedQ, "act", "update"):
            return None
        c = self.config
        glie_c = 0.0 if self.is_greedy else float(c.glie_c)
        return KERNELS, dict(rows=self._rows, policy=self.policy.reshape(-1), visits=self.visits.reshape(-1),
                             base=self._base, glie_c=glie_c, glie_power=float(c.glie_power), n_actions=self.n_actions,
                             beta=float(c.beta), tied=self.random_ties, q0=float(self.params.q0))

    def update(self, s, a, r, s2, terminal, active) -> None:
        """q_i(s, a_i) ← max(q_i(s, a_i), r + β·max q_i(s', ·)); π_i(s) ← a_i on strict improvement."""
        _learn(self._rows, self.policy.reshape(-1), self._base, s, a, r, s2, terminal, active, self.config.beta)

    def new_round(self, worlds: np.ndarray) -> None:
        """Nothing restarts: q, π and the visit counts carry over."""

    def greedy_actions(self, s: np.ndarray) -> np.ndarray:
        """The policy π_i(s) of every robot (the learner's own greedy rule)."""
        return self.policy[np.arange(len(s))[:, None], self._robots[None, :], s[:, None]].copy()
