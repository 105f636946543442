"""Team Q-learning (Wang & de Silva 2006, Sec. III; Littman's Team Q / friend-Q).

Q over state × joint action. Each robot plays its part of the greedy joint action; ties go
to the lowest joint index (`Config.team_tie_break` = "lowest"), or to one drawn from a
team stream that every robot of the world reads (= "random"), so the robots agree
without communication. GLIE exploration: with probability glie_c / n(s)^p, n(s) the visits
to s so far, a robot plays a uniformly random action of its own instead. The update uses
the joint action actually executed: Q(s, a*) ← (1 - ε)·Q(s, a*) + ε·(r + β·max_a Q(s', a)).

Team Q tables are provably identical across the robots of a world (same initial zeros,
same state, same executed joint action, same reward, same deterministic update), so by
default one copy per world is stored and read by every robot (``share_tables=True``). With
``share_tables=False`` each robot keeps and updates its own copy; a test checks the copies
stay equal, which is what licenses the sharing. Arrays: q (B, copies, 8192, 6^n), visits (B, 8192).
Compiled: the move (`team_act`) here; the update (`equations.q_learn` of the executed joint
action's column, `equations.joint_columns`), single-agent Q's too, beside its equation.
"""

from __future__ import annotations

import numpy as np

from ..engine.fused import Kernels, kernel
from ..engine.jitcache import njit
from ..engine.state import N_STATES
from ..engine.world import N_ACTIONS
from . import equations
from .base import TabularLearner
from .registry import register_learner


@njit
def team_act(rows, base, visits, vbase, s, active, u, glie_c, glie_power, n_actions, tie_u, team_u, out):
    """Team Q's move (Sec. III): count the visit, then each robot plays its digit of the
    greedy joint action or, with prob. c / n(s)^p, explores.

    rows (R, 6^n) flat table view; base (B, copies); with one copy every robot reads it,
    otherwise robot i reads copy i. visits flat (B·S,), vbase (B,) offsets. Ties go to the
    lowest index where tie_u[b] < 0, else to the k-th maximal entry, k = INT(tie_u[b]·count).
    Where team_u[b] < 0 each robot draws its own exploration (u[b, i] < ε, reading R1/R2 of
    docs/decisions.md); else the team explores together when team_u[b] < ε, every robot then
    playing the uniform action INT(6·u[b, i]) (reading R3: ε-greedy over joint actions).
    """
    n = out.shape[1]
    m_joint = rows.shape[1]
    shared = base.shape[1] == 1
    for b in range(base.shape[0]):
        if not active[b]:  # a resting world: nothing executes its move, and it counts no visit
            out[b, :] = 0
            continue
        v = vbase[b] + s[b]
        visits[v] += 1
        eps = glie_c / max(visits[v], 1) ** glie_power
        greedy = -1
        for i in range(n):
            if greedy < 0 or not shared:
                row = base[b, 0 if shared else i] + s[b]
                greedy, best = 0, rows[row, 0]
                for j in range(1, m_joint):
                    if rows[row, j] > best:
                        greedy, best = j, rows[row, j]
                if tie_u[b] >= 0.0:
                    count = 0
                    for j in range(m_joint):
                        count += rows[row, j] == best
                    pick = min(int(tie_u[b] * count), count - 1)
                    for j in range(m_joint):
                        if rows[row, j] == best:
                            if pick == 0:
                                greedy = j
                                break
                            pick -= 1
            digit = greedy
            for _ in range(n - 1 - i):
                digit //= n_actions
            digit %= n_actions
            if team_u[b] >= 0.0:  # one draw for the team
                if team_u[b] < eps:
                    out[b, i] = min(int(u[b, i] * n_actions), n_actions - 1)
                else:
                    out[b, i] = digit
            elif u[b, i] < eps:
                out[b, i] = min(int(u[b, i] / eps * n_actions), n_actions - 1)
            else:
                out[b, i] = digit


@njit
def team_greedy_random(rows, base, visits, vbase, s, active, u, n_actions, out):
    """Team Q's move in "greedy_random" mode: count the visit (as `team_act`), then each robot
    picks one of its row's maximal joint actions with its own uniform u[b, i]
    (`equations.tied_argmax`) and plays its digit of it. The robots do not agree on a joint
    action where the row ties (with zero tables each plays a uniform action of its own)."""
    n = out.shape[1]
    shared = base.shape[1] == 1
    for b in range(base.shape[0]):
        if not active[b]:
            out[b, :] = 0
            continue
        visits[vbase[b] + s[b]] += 1
        for i in range(n):
            digit = equations.tied_argmax(rows, base[b, 0 if shared else i] + s[b], u[b, i])
            for _ in range(n - 1 - i):
                digit //= n_actions
            out[b, i] = digit % n_actions


@njit
def team_move(rows, base, visits, vbase, s, active, u, glie_c, glie_power, n_actions, tie_u, team_u, tied, out):
    """`team_act`, or where `tied` ("greedy_random" mode) `team_greedy_random`."""
    if tied:
        team_greedy_random(rows, base, visits, vbase, s, active, u, n_actions, out)
    else:
        team_act(rows, base, visits, vbase, s, active, u, glie_c, glie_power, n_actions, tie_u, team_u, out)


@kernel
def fused_act(s, active, u, out, rows, base, visits, vbase, glie_c, glie_power, n_actions, random_ties, no_tie,
              team_draw, cols, epsilon, beta, tied):
    """`TeamQ.act` in the fused loop (`fused.Kernels`): the greedy joint action or GLIE's random one
    (`team_move`)."""
    tie_u = u[:, out.shape[1]] if random_ties else no_tie
    team_u = u[:, out.shape[1] + int(random_ties)] if team_draw else no_tie
    team_move(rows, base, visits, vbase, s, active, u, glie_c, glie_power, n_actions, tie_u, team_u, tied, out)


@kernel
def fused_learn(s, a, r, s2, terminal, active, u, rows, base, visits, vbase, glie_c, glie_power, n_actions,
                random_ties, no_tie, team_draw, cols, epsilon, beta, tied):
    """`TeamQ.update` in the fused loop: the update of the executed joint action."""
    equations.joint_columns(a, n_actions, base.shape[1], cols)
    equations.q_learn(rows, base, s, cols, r, s2, terminal, active, epsilon, beta)


KERNELS = Kernels(fused_act, fused_learn)


@register_learner("team")
class TeamQ(TabularLearner):
    """Team Q-learning (Sec. III) with GLIE exploration: tables (B, copies, 8192, 6^n)."""

    label = "Team Q"
    READS_Q_INIT = True

    def initial_values(self):
        """Every Q entry starts at `Config.q_init` (0 but for the optimism-matched control)."""
        return {"q": self.config.q_init}

    @classmethod
    def array_specs(cls, config, n_worlds, *, share_tables=True, n_states=N_STATES, n_actions=N_ACTIONS):
        copies = 1 if share_tables else config.n_robots
        return {"q": ((n_worlds, copies, n_states, n_actions**config.n_robots), "float64"),
                "visits": ((n_worlds, n_states), "int64")}

    @classmethod
    def table_bytes(cls, n_robots, *, shared=True, n_states=N_STATES, n_actions=N_ACTIONS, itemsize=8):
        copies = 1 if shared else n_robots
        return copies * n_states * n_actions**n_robots * itemsize

    @classmethod
    def extra_streams(cls, config) -> int:
        """A team stream per world when ties are broken at random, and one (after it) when
        the team explores together."""
        return int(config.team_tie_break == "random") + int(config.team_exploration == "team")

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.n_joint = self.n_actions**self.config.n_robots
        self._rows, self._base = self.rows("q")
        self._vbase = np.arange(self.n_worlds) * self.n_states
        self._no_tie = np.full(self.n_worlds, -1.0)

    def act(self, s: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Each robot plays its part of argmax_a Q(s, a), or explores with prob. c / n(s)^p,
        alone or with the team (`Config.team_exploration`; never in the greedy modes, and in
        "greedy_random" each robot breaks the row's ties with its own uniform)."""
        return self.move(self.streams.next(), s, active)

    def move(self, u: np.ndarray, s: np.ndarray, active: np.ndarray) -> np.ndarray:
        """`act` with this step's uniforms `u` (B, n + `extra_streams`) given: a subclass that
        reads more of them (`learners.ablations`) moves the same way first."""
        c = self.config
        n = c.n_robots
        ties = c.team_tie_break == "random"
        tie_u = u[:, n] if ties else self._no_tie
        team_u = u[:, n + ties] if c.team_exploration == "team" else self._no_tie
        glie_c = 0.0 if self.is_greedy else float(c.glie_c)
        out = np.empty((len(s), n), np.int64)
        team_move(self._rows, self._base, self.visits.reshape(-1), self._vbase, s, active, u,
                  glie_c, float(c.glie_power), self.n_actions, tie_u, team_u, self.random_ties, out)
        return out

    def fused_arrays(self) -> dict:
        """The arrays and numbers `KERNELS` take after the step's own, by name (`fused.Kernels`)."""
        c = self.config
        glie_c = 0.0 if self.is_greedy else float(c.glie_c)
        return dict(rows=self._rows, base=self._base, visits=self.visits.reshape(-1), vbase=self._vbase,
                    glie_c=glie_c, glie_power=float(c.glie_power), n_actions=self.n_actions,
                    random_ties=c.team_tie_break == "random", no_tie=self._no_tie,
                    team_draw=c.team_exploration == "team", cols=np.empty(self._base.shape, np.int64),
                    epsilon=float(c.epsilon), beta=float(c.beta), tied=self.random_ties)

    def fused_step(self):
        """The fused form of `act` then `update` (`KERNELS`), unless a subclass changes either."""
        if not self.keeps(TeamQ, "act", "update"):
            return None
        return KERNELS, self.fused_arrays()

    def update(self, s, a, r, s2, terminal, active) -> None:
        """Every copy updates Q(s, a*) for the executed joint action a* with the shared reward."""
        c = self.config
        cols = np.empty(self._base.shape, np.int64)
        equations.joint_columns(a, self.n_actions, self._base.shape[1], cols)
        equations.q_learn(self._rows, self._base, s, cols, r, s2, terminal, active, c.epsilon, c.beta)

    def new_round(self, worlds: np.ndarray) -> None:
        """Nothing restarts between rounds: the visit counts (and so GLIE's ε) carry over."""

    def greedy_actions(self, s: np.ndarray) -> np.ndarray:
        """Every robot's digit of the greedy joint action of copy 0, ties to the lowest index."""
        best = self.q[np.arange(len(s)), 0, s].argmax(axis=-1)
        return equations.joint_actions(best, self.config.n_robots, self.n_actions)
