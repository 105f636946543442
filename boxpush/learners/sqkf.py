"""Sequential Q-learning with Kalman filtering, SQKF (Wang & de Silva, IEEE/ASME Trans.
Mechatronics 15(2):261-268, 2010), for every robot.

Two parts, each a switch, so that "sequential only" and "Kalman only" are ablations:

(a) The sequential decision (`SqkfParams.sequential`, ``sqkf_sequential``). The robots decide one after
another in a predefined order (`sqkf_order`); a later robot sees what the earlier ones chose this
step: its table is conditioned on the action of the robot just before it ("previous", a
table S x 6 x 6), on every earlier action ("all", S x 6^k for the k-th robot) or on nothing
("none", `sqkf_observe`), and with `sqkf_exclusive` it may not take a location an earlier
robot took. Each robot draws from the Boltzmann policy of its row with single-agent Q's τ
schedule (the 2010 paper's: τ from 0.99, ×0.999 per step). Its bootstrap value at s' is the
value of its row at s' under the earlier robots' greedy choices there (ties to the lowest
action), the sequential counterpart of max over the joint action.

(b) The Kalman filter (`SqkfParams.kalman`, ``sqkf_kalman``; Chang, Ho & Kaelbling, NIPS 2003). Robot i models
the shared reward as g_t = r_i(e_t) + b_t: its local reward r_i of the table entry e_t = (row,
action) it played, constant and unknown, plus the others' part b_t, a random walk
b_{t+1} = b_t + μ + w_t, w_t ~ N(0, σ_w²), observed with noise of variance σ_v². A Kalman step
(`kalman_step`) predicts b (b += μ, P_b += σ_w²), then splits the innovation
g - r̂(e) - b̂ between r̂(e) and b̂ by their variances; the Q update then uses r̂(e) after the
step, the filtered local reward (with σ_v = 0 that is exactly g - b̂). Chang et al. carry the
full covariance of (r(1..|S|), b); here every robot has ~10^5 entries, so the filter is
decoupled (diagonal): each entry keeps its own variance and the cross-covariances are
dropped (decision). μ is 0 unless `sqkf_drift_rate` > 0: a running mean of b̂'s steps.

Q update: Q(e) ← (1 - ε)·Q(e) + ε·(r + β·V(s')), r the local (or, without (b), the shared)
reward; no bootstrap at the goal. With both switches off SQKF is single-agent Q exactly
(tested bit for bit). Arrays: q (B, R, 6) with R = S·Σ_k ctx_k rows (robot at position k owns
S·ctx_k of them, row = offset_k + s·ctx_k + context), tau (B,); with (b): rhat and rvar like
q, noise, noise_var and drift (B, n). One uniform per robot per step, as single-agent Q.

Like every learner, its file holds its parameters, its compiled kernels and its class, so a
learner is one file; the filter of (b), pure maths of Chang et al.'s, is `learners.kalman`'s
(`kalman_step`, `kalman_filter`, importable from here too).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import is_int, is_number
from ..engine.fused import Kernels, kernel
from ..engine.jitcache import njit
from ..engine.state import N_STATES
from ..engine.world import N_ACTIONS
from . import equations
from .base import TabularLearner
from .kalman import kalman_filter, kalman_step  # noqa: F401 - kalman_step: importable from here too
from .params import LearnerParams
from .registry import register_learner

OBSERVE = ("none", "previous", "all")
"""What a later robot's table is conditioned on (`SqkfParams.observe`, ``sqkf_observe``), by code 0, 1, 2."""

@dataclass(frozen=True)
class SqkfParams(LearnerParams):
    """SQKF's parameters (``sqkf_sequential``, ``sqkf_kalman``, ...; docs/decisions.md, "SQKF"):
    added after results version 1, so a config lists one only when it is not its default."""

    PREFIX = "sqkf_"

    sequential: bool = True
    """The robots decide one after another in `sqkf_order`, a later robot seeing the earlier
    robots' choices (`sqkf_observe`, `sqkf_exclusive`); False: they decide at once, each from its
    own table over its own actions ("Kalman only", an ablation)."""
    kalman: bool = True
    """Each robot updates Q with its local reward as a Kalman filter extracts it from the
    shared reward (Chang, Ho & Kaelbling 2003); False: with the shared reward ("sequential only")."""
    order: tuple[int, ...] | None = None
    """The predefined order in which the robots decide, a permutation of 0..n_robots-1;
    None = 0, 1, ..., n-1 (decision: the 2010 paper predefines one without saying which)."""
    observe: str = "previous"
    """What a later robot's table is conditioned on. "previous": the action of the robot just
    before it (a table S x 6 x 6); "all": the actions of every earlier robot (S x 6^k for the k-th);
    "none": nothing (decision: the 2010 paper says only that the sequence reduces the Q spaces)."""
    exclusive: bool = False
    """A later robot may not take a pushing location an earlier robot took this step (the 2010
    paper's rule for its lab robots). Off by default: decision 10 allows two robots at one location,
    which the task needs to translate the box along its long axis."""
    process_var: float = 0.05
    """The filter: variance σ_w² of the random walk's step, b_{t+1} = b_t + μ + w_t, b the part of
    the shared reward the other robots cause (decision; Chang et al. estimate it per task)."""
    obs_var: float = 0.0
    """The filter: variance of an observation noise of the shared reward (decision: 0, Chang et
    al.'s model g_t = r(i_t) + b_t has none)."""
    prior_var: float = 1.0
    """The filter: start variance of every local-reward estimate r(s, a) and of b (decision: the
    scale of one step's reward, which lies in about [-0.5, 1])."""
    drift_rate: float = 0.0
    """The filter: rate of the running estimate of the drift μ from the filtered b's steps; 0 keeps
    μ = 0 (decision: the box-pushing reward has no trend; Chang et al. estimate μ online)."""

    def problems(self, config) -> str | None:
        def var(v):
            return is_number(v) and 0 <= v <= 1e6

        for name in ("sequential", "kalman", "exclusive"):
            if not isinstance(getattr(self, name), bool):
                return self.bad(name, "true or false")
        n = config.n_robots if is_int(config.n_robots) else 0
        order = self.order
        if order is not None and not (isinstance(order, tuple) and all(is_int(x) for x in order)
                                      and sorted(int(x) for x in order) == list(range(n))):
            return f"sqkf_order = {order!r} is invalid: must be None or a permutation of 0..{n - 1} (n_robots = {n})"
        if not isinstance(self.observe, str) or self.observe not in OBSERVE:
            return f"sqkf_observe = {self.observe!r} is invalid: must be one of {OBSERVE}"
        for name in ("process_var", "obs_var", "prior_var"):
            if not var(getattr(self, name)):
                return self.bad(name, "a number in [0, 1e6]")
        if not self.prior_var > 0:
            return self.bad("prior_var", "> 0")
        if not (self.process_var > 0 or self.obs_var > 0):
            return (f"sqkf_process_var = {self.process_var!r} is invalid: must be > 0 when sqkf_obs_var is 0 "
                    "(the filter's innovation variance would reach 0)")
        if not (is_number(self.drift_rate) and 0 <= self.drift_rate <= 1):
            return self.bad("drift_rate", "a number in [0, 1]")
        return None



def order_of(config, params: SqkfParams) -> np.ndarray:
    """The robots in the order they decide (`SqkfParams.order`, ``sqkf_order``, default 0..n-1)."""
    order = params.order
    return np.arange(config.n_robots, dtype=np.int64) if order is None else np.asarray(order, dtype=np.int64)


def contexts(config, params: SqkfParams, n_actions: int = N_ACTIONS) -> np.ndarray:
    """Number of contexts (rows per state) of the robot at each position of the order."""
    n = config.n_robots
    if not params.sequential or params.observe == "none":
        return np.ones(n, np.int64)
    if params.observe == "previous":
        return np.array([1] + [n_actions] * (n - 1), np.int64)
    return np.array([n_actions**k for k in range(n)], np.int64)


@njit
def _taken(out, b, order, k, action):
    """Whether one of the robots before position k took `action` this step."""
    for j in range(k):
        if out[b, order[j]] == action:
            return True
    return False


@njit
def _context(c, observe, action, m):
    """The next robot's context after a robot took `action` (observe: 0 none, 1 previous, 2 all)."""
    if observe == 1:
        return action
    if observe == 2:
        return c * m + action
    return 0


@njit
def _act(rows, base, off, ctx, order, s, tau, u, active, observe, exclusive, greedy, out):
    """Each robot in `order` draws from its row's Boltzmann policy (the arithmetic of
    `single_q.single_act`; taken locations get probability 0 when `exclusive`), or in `greedy`
    mode plays its argmax, ties by its uniform; its choice sets the next robot's context."""
    m = rows.shape[1]
    z, p, cdf = np.empty(m), np.empty(m), np.empty(m)
    for b in range(base.shape[0]):
        if not active[b]:
            out[b, :] = 0
            continue
        c = 0
        for k in range(order.shape[0]):
            i = order[k]
            row = base[b] + off[k] + s[b] * ctx[k] + c
            z_max = -math.inf
            for a in range(m):
                z[a] = rows[row, a] / tau[b]
                if not (exclusive and _taken(out, b, order, k, a)):
                    z_max = max(z_max, z[a])
            if greedy:
                best = -math.inf
                for a in range(m):
                    if not (exclusive and _taken(out, b, order, k, a)):
                        best = max(best, rows[row, a])
                count = 0
                for a in range(m):
                    if rows[row, a] == best and not (exclusive and _taken(out, b, order, k, a)):
                        count += 1
                pick = min(int(u[b, i] * count), count - 1)
                for a in range(m):
                    if rows[row, a] == best and not (exclusive and _taken(out, b, order, k, a)):
                        if pick == 0:
                            out[b, i] = a
                            break
                        pick -= 1
            else:
                total = 0.0
                for a in range(m):
                    d = z[a] - z_max
                    p[a] = 1.0 if d == 0.0 else (0.0 if d < -746.0 else math.exp(d))
                    if exclusive and _taken(out, b, order, k, a):
                        p[a] = 0.0
                    total += p[a]
                out[b, i] = equations.draw_from_weights(p, total, cdf, u[b, i])
            c = _context(c, observe, out[b, i], m)


@njit
def _next_values(rows, base, off, ctx, order, s2, b, observe, exclusive, values, chosen):
    """values[k] = max of the row of position k at s2 under the earlier robots' greedy choices
    (ties to the lowest action; taken locations skipped when `exclusive`); chosen is scratch (n,)."""
    m = rows.shape[1]
    c = 0
    for k in range(order.shape[0]):
        row = base[b] + off[k] + s2[b] * ctx[k] + c
        best, pick = -math.inf, 0
        for a in range(m):
            taken = False
            if exclusive:
                for j in range(k):
                    taken = taken or chosen[j] == a
            if not taken and rows[row, a] > best:
                best, pick = rows[row, a], a
        values[k] = best
        chosen[k] = pick
        c = _context(c, observe, pick, m)


@njit
def _learn(rows, base, off, ctx, order, s, a, r, s2, terminal, active, observe, exclusive, epsilon, beta,
           kalman, rhat, rvar, noise, noise_var, drift, process_var, obs_var, drift_rate, values, chosen):
    """For every robot of every active world: the filtered local reward (when `kalman`), then
    the Q update of the entry it played, bootstrapped from `_next_values` (all computed first)."""
    m = rows.shape[1]
    n = order.shape[0]
    for b in range(base.shape[0]):
        if not active[b]:
            continue
        if not terminal[b]:
            _next_values(rows, base, off, ctx, order, s2, b, observe, exclusive, values, chosen)
        c = 0
        for k in range(n):
            i = order[k]
            row = base[b] + off[k] + s[b] * ctx[k] + c
            act = a[b, i]
            reward = r[b]
            if kalman:
                reward = kalman_filter(rhat, rvar, noise, noise_var, drift, b, i, row, act, r[b], process_var,
                                       obs_var, drift_rate)
            target = reward + (0.0 if terminal[b] else beta * values[k])
            rows[row, act] = (1.0 - epsilon) * rows[row, act] + epsilon * target
            c = _context(c, observe, act, m)


@kernel
def fused_act(s, active, u, out, rows, base, off, ctx, order, tau, flags, params, rhat, rvar, noise, noise_var, drift,
              values, chosen):
    """`SQKF.act` in the fused loop (`fused.Kernels`). flags: observe, exclusive, greedy, kalman;
    params: ε, β, τ decay, τ_min, σ_w², σ_v², drift rate (packed: a call of over 30 arguments is one
    numba cannot inline)."""
    _act(rows, base, off, ctx, order, s, tau, u, active, flags[0], flags[1] != 0, flags[2] != 0, out)


@kernel
def fused_learn(s, a, r, s2, terminal, active, u, rows, base, off, ctx, order, tau, flags, params, rhat, rvar, noise,
                noise_var, drift, values, chosen):
    """`SQKF.update` in the fused loop: filter, Q update, then τ decays."""
    _learn(rows, base, off, ctx, order, s, a, r, s2, terminal, active, flags[0], flags[1] != 0, params[0], params[1],
           flags[3] != 0, rhat, rvar, noise, noise_var, drift, params[4], params[5], params[6], values, chosen)
    equations.decay_tau(tau, active, params[2], params[3])


KERNELS = Kernels(fused_act, fused_learn)


@register_learner("sqkf")
class SQKF(TabularLearner):
    """Sequential Q-learning with Kalman filtering (Wang & de Silva 2010): robots decide in a fixed
    order, each learning from the local reward a Kalman filter extracts from the shared one."""

    label = "SQKF"
    Params = SqkfParams

    @classmethod
    def array_specs(cls, config, n_worlds, *, share_tables=True, n_states=N_STATES, n_actions=N_ACTIONS):
        n = config.n_robots
        params = SqkfParams.of(config)
        rows = (n_worlds, n_states * int(contexts(config, params, n_actions).sum()), n_actions)
        specs = {"q": (rows, "float64"), "tau": ((n_worlds,), "float64")}
        if params.kalman:
            specs.update(rhat=(rows, "float64"), rvar=(rows, "float64"), noise=((n_worlds, n), "float64"),
                         noise_var=((n_worlds, n), "float64"), drift=((n_worlds, n), "float64"))
        return specs

    @classmethod
    def table_bytes(cls, n_robots, *, shared=True, n_states=N_STATES, n_actions=N_ACTIONS, itemsize=8):
        """q, r̂ and their variances at the default settings ("previous": S·6·(1 + 6·(n - 1)) each)."""
        return 3 * n_states * n_actions * (1 + n_actions * (n_robots - 1)) * itemsize

    def initial_values(self):
        return {"tau": self.config.tau, "rvar": self.params.prior_var, "noise_var": self.params.prior_var}

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        c, p = self.config, self.params
        m = self.n_actions
        self._rows = self.q.reshape(-1, m)
        self._base = np.arange(self.n_worlds, dtype=np.int64) * self.q.shape[1]
        self._order = order_of(c, p)
        self._ctx = contexts(c, p, m)
        self._off = np.concatenate([[0], np.cumsum(self._ctx)[:-1]]).astype(np.int64) * self.n_states
        self._observe = OBSERVE.index(p.observe) if p.sequential else 0
        self._exclusive = bool(p.sequential and p.exclusive)
        if p.kalman:
            self._filter = (self.rhat.reshape(-1, m), self.rvar.reshape(-1, m), self.noise, self.noise_var, self.drift)
        else:
            empty = np.zeros((0, m))
            self._filter = (empty, empty, np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)))
        n = c.n_robots
        self._values, self._chosen = np.zeros(n), np.zeros(n, np.int64)

    def _arrays(self) -> tuple:
        """The arrays of both kernels, in `fused_act`'s order after `out` (numbers packed in two arrays)."""
        c, p = self.config, self.params
        flags = np.array([self._observe, self._exclusive, self.is_greedy, p.kalman], np.int64)
        params = np.array([c.epsilon, c.beta, c.tau_decay, c.tau_min, p.process_var, p.obs_var, p.drift_rate],
                          np.float64)
        return (self._rows, self._base, self._off, self._ctx, self._order, self.tau, flags, params, *self._filter,
                self._values, self._chosen)

    def act(self, s: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Each robot in the order draws its action from its row's Boltzmann policy, seeing the
        earlier robots' choices; in the greedy modes it plays its argmax, ties at random from
        its stream."""
        u = self.streams.next()
        out = np.zeros((len(s), self.config.n_robots), np.int64)
        _act(self._rows, self._base, self._off, self._ctx, self._order, s, self.tau, u, active, self._observe,
             self._exclusive, self.is_greedy, out)
        return out

    def fused_step(self):
        """The fused form of `act` then `update` (`KERNELS`), unless a subclass changes either."""
        if not self.keeps(SQKF, "act", "update"):
            return None
        return KERNELS, self._arrays()

    def update(self, s, a, r, s2, terminal, active) -> None:
        """Filter the local reward of every robot (when `sqkf_kalman`), update the entries played,
        then τ ← max(0.999·τ, τ_min) as in single-agent Q."""
        c, p = self.config, self.params
        f = self._filter
        _learn(self._rows, self._base, self._off, self._ctx, self._order, s, a, r, s2, terminal, active,
               self._observe, self._exclusive, float(c.epsilon), float(c.beta), bool(p.kalman), *f,
               float(p.process_var), float(p.obs_var), float(p.drift_rate), self._values,
               self._chosen)
        equations.decay_tau(self.tau, active, float(c.tau_decay), float(c.tau_min))

    def new_round(self, worlds: np.ndarray) -> None:
        """As single-agent Q: τ restarts if `tau_reset_each_round` ("floor" mode: τ = τ_min); the
        tables and the filters carry over."""
        if self.exploration == "floor":
            self.tau[worlds] = self.config.tau_min
        elif self.config.tau_reset_each_round:
            self.tau[worlds] = self.config.tau

    def rows_of(self, position: int, state: int, context: int = 0) -> np.ndarray:
        """The flat row index (B,) of the robot at `position` of the order, at `state` and `context`:
        a row of ``q.reshape(-1, n_actions)``."""
        return self._base + self._off[position] + state * self._ctx[position] + context

    def greedy_actions(self, s: np.ndarray) -> np.ndarray:
        """Every robot's greedy action at s, in the order, each under its predecessors' greedy
        choices (ties to the lowest index)."""
        out = np.zeros((len(s), self.config.n_robots), np.int64)
        m = self.n_actions
        for b in range(len(s)):
            c = 0
            for k, i in enumerate(self._order):
                row = self._rows[self._base[b] + self._off[k] + s[b] * self._ctx[k] + c].copy()
                if self._exclusive:
                    row[out[b, self._order[:k]]] = -np.inf
                out[b, i] = int(row.argmax())
                c = {0: 0, 1: out[b, i], 2: c * m + out[b, i]}[self._observe]
        return out

    def q_of_state(self, state: int) -> np.ndarray:
        """The Q values of one state, for traces: (B, n, m), robot i's row at context 0 (for a later
        robot: the row it reads when the robots before it chose a1)."""
        out = np.empty((self.n_worlds, self.config.n_robots, self.n_actions))
        for k, i in enumerate(self._order):
            out[:, i] = self._rows[self.rows_of(k, state)]
        return out
