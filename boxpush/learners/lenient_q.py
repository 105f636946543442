"""Lenient Q-learning, the tabular LMRL2 of Wei & Luke (JMLR 17, 2016), for every robot.

Each robot keeps Q(s, a), starting at `lenient_initial_q`, and a temperature T(s, a) per
state-action pair, starting at MaxTemp (`lenient_max_temp`).

Action (LMRL2's ChooseAction): with the state's mean temperature T̄(s) = mean_a T(s, a),
greedy (ties at random) when T̄(s) < MinTemp (`lenient_min_temp`), otherwise Boltzmann,
P(a) ∝ exp(Q(s, a) / (ω·T̄(s))), ω the action selection moderation factor.

Update (LMRL2's Update), `lenient_update` and `cooled_temperature` below::

  δ = r + β·max_a' Q(s', a') - Q(s, a)                  (no bootstrap at the goal)
  Q(s, a) ← Q(s, a) + α·δ   if δ ≥ 0, or else with probability 1 - exp(-1/(θ·T(s, a)))
  T(s, a) ← δ_T·((1 - τ)·T(s, a) + τ·T̄(s'))             (T(s, a) ← δ_T·T(s, a) at the goal)

θ the lenience moderation factor (`lenient_theta`): the leniency, the chance of ignoring a
negative δ, is exp(-1/(θ·T)), near 1 while the pair is hot and → 0 as it cools; τ the
temperature diffusion coefficient, δ_T the temperature decay. The test uses T(s, a) before
its cooling.

Sources. The paper's text was not reachable with the tools of this project; the rule above is
what two public implementations of it agree on, read in Dec. 2026:
RaymondKoopmanschap/lenient-similarity-learning (a 2020 MSc thesis extending Wei & Luke),
algorithms/MARL_algorithms.py (`calculate_prob`: update probability 1 - exp(-1/(θ·T)); the
temperature rule with diffusion 0.1; α 0.1, MaxTemp 50, MinTemp 2, ω 1) and
helper_functions/helper_functions.py (θ per game: 10^7 for the deterministic climbing game,
10^3 and 10 for its stochastic forms; Q initialised to the game's minimum reward); and an
untraced `Lenience` class citing Wei & Luke (found by the code index, repository not shown)
with Boltzmann at ω·T̄(s), greedy below MinTemp and defaults α 0.1, δ_T 0.995, MaxTemp 50,
MinTemp 2, ω 1, θ 1. The authors' own repository nosyndicate/Lenience (games/climb.json,
games/penalty.json) holds their game definitions; its Lenience.java is an empty stub.
Each robot draws two uniforms per step from its stream: one to act, one for the lenience test.
Arrays: q (B, n, S, m), temperature (B, n, S, m).
"""

from __future__ import annotations

import math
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
class LenientParams(LearnerParams):
    """Lenient Q's parameters (``lenient_alpha``, ``lenient_max_temp``, ...): Wei & Luke (2016)'s
    defaults, as in the LMRL2 implementations cited above."""

    PREFIX = "lenient_"
    RESULTS_V1 = True

    alpha: float | None = None
    """Learning rate α. None = `Config.epsilon`, the paper's 0.8, so the box-pushing runs differ
    from single-agent Q only in leniency (decision); Wei & Luke (2016) use 0.1."""
    max_temp: float = 50.0
    """Start temperature T(s, a) of every pair (Wei & Luke 2016's MaxTemp = 50)."""
    min_temp: float = 2.0
    """Below this mean temperature T̄(s) the state's action is greedy; above, Boltzmann at
    ω·T̄(s) (Wei & Luke 2016's MinTemp = 2)."""
    temp_decay: float = 0.995
    """Temperature decay δ_T, T(s, a) ← δ_T·(...) at each update of the pair (Wei & Luke 2016's
    δ = 0.995)."""
    theta: float = 1.0
    """Lenience moderation factor θ; a negative update is applied with probability
    1 - exp(-1/(θ·T(s, a))) (Wei & Luke 2016's default θ = 1; they tune it per game, e.g. 10^7
    for the deterministic climbing game)."""
    selection: float = 1.0
    """Action selection moderation factor ω, Boltzmann over Q/(ω·T̄(s)) (Wei & Luke 2016's ω = 1)."""
    diffusion: float = 0.1
    """Temperature diffusion coefficient τ, T(s, a) ← δ_T·((1 - τ)·T(s, a) + τ·T̄(s')) on a
    non-terminal step, so heat flows back from states still being explored (Wei & Luke 2016's
    τ = 0.1)."""
    initial_q: float = 0.0
    """Start value of every Q(s, a). 0 as the paper's single-agent Q (decision); the LMRL2
    implementation cited above starts at the game's minimum reward."""

    def problems(self, config) -> str | None:
        num = is_number
        checks = [("alpha", self.alpha is None or (num(self.alpha) and 0 < self.alpha <= 1),
                   "None or a number in (0, 1]"),
                  ("max_temp", num(self.max_temp) and self.max_temp > 0, "a number > 0"),
                  ("min_temp", num(self.min_temp) and self.min_temp >= 0, "a number >= 0"),
                  ("temp_decay", num(self.temp_decay) and 0 < self.temp_decay <= 1, "a number in (0, 1]"),
                  ("theta", num(self.theta) and self.theta > 0, "a number > 0"),
                  ("selection", num(self.selection) and self.selection > 0, "a number > 0"),
                  ("diffusion", num(self.diffusion) and 0 <= self.diffusion <= 1, "a number in [0, 1]"),
                  ("initial_q", num(self.initial_q), "a finite number")]
        return next((self.bad(name, allowed) for name, ok, allowed in checks if not ok), None)


def update_probability(temperature, theta) -> np.ndarray:
    """LMRL2's chance of applying a negative δ: 1 - exp(-1/(θ·T)); 1 at T = 0 (fully cooled)."""
    t = np.asarray(temperature, dtype=float)
    with np.errstate(divide="ignore"):
        return np.where(t > 0, -np.expm1(-1.0 / (theta * np.where(t > 0, t, 1.0))), 1.0)


def lenient_update(q_sa, target, temperature, u, alpha, theta) -> np.ndarray:
    """LMRL2's Q update: Q + α·δ, δ = target - Q, if δ ≥ 0 or u < 1 - exp(-1/(θ·T(s, a)))."""
    delta = np.asarray(target, dtype=float) - q_sa
    apply = (delta >= 0) | (np.asarray(u) < update_probability(temperature, theta))
    return np.where(apply, q_sa + alpha * delta, q_sa)


def cooled_temperature(temperature, next_mean_temperature, terminal, decay, tau) -> np.ndarray:
    """LMRL2's cooling of the updated pair: δ_T·((1 - τ)·T(s, a) + τ·T̄(s')); δ_T·T(s, a) at the goal."""
    fold = np.where(terminal, 0.0, tau)
    return decay * ((1.0 - fold) * temperature + fold * next_mean_temperature)


@njit
def _act(rows, temps, base, s, u, min_temp, omega, greedy_only, out):
    """Greedy (ties by u) when T(s) < min_temp or `greedy_only`, else a Boltzmann draw with u."""
    m = rows.shape[1]
    p = np.empty(m)
    for b in range(base.shape[0]):
        for i in range(base.shape[1]):
            row = base[b, i] + s[b]
            t_s = 0.0
            best = -math.inf
            for k in range(m):
                t_s += temps[row, k]
                best = max(best, rows[row, k])
            t_s /= m
            if greedy_only or t_s < min_temp:
                count = 0
                for k in range(m):
                    count += rows[row, k] == best
                pick = min(int(u[b, i] * count), count - 1)
                for k in range(m):
                    if rows[row, k] == best:
                        if pick == 0:
                            out[b, i] = k
                            break
                        pick -= 1
                continue
            total = 0.0
            for k in range(m):
                p[k] = math.exp((rows[row, k] - best) / (omega * t_s))
                total += p[k]
            threshold = u[b, i] * total
            acc = 0.0
            out[b, i] = m - 1
            for k in range(m):
                acc += p[k]
                if threshold < acc:
                    out[b, i] = k
                    break


@njit
def _learn(rows, temps, base, s, a, r, s2, terminal, active, u, alpha, beta, theta, decay, tau):
    """`lenient_update` then `cooled_temperature` for every robot of every active world."""
    m = rows.shape[1]
    for b in range(base.shape[0]):
        if not active[b]:
            continue
        for i in range(base.shape[1]):
            row, nxt = base[b, i] + s[b], base[b, i] + s2[b]
            next_temp = 0.0
            for j in range(m):
                next_temp += temps[nxt, j]
            next_temp /= m
            k = a[b, i]
            target = equations.td_target(rows, nxt, r[b], terminal[b], beta)
            delta = target - rows[row, k]
            t = temps[row, k]
            if delta >= 0.0:
                rows[row, k] += alpha * delta
            else:
                apply = 1.0 if t <= 0.0 else -math.expm1(-1.0 / (theta * t))
                if u[b, i] < apply:
                    rows[row, k] += alpha * delta
            fold = 0.0 if terminal[b] else tau
            temps[row, k] = decay * ((1.0 - fold) * t + fold * next_temp)


@kernel
def fused_act(s, active, u, out, rows, temps, base, min_temp, omega, greedy_only, alpha, beta, theta, decay, tau):
    """`LenientQ.act` in the fused loop (`fused.Kernels`)."""
    _act(rows, temps, base, s, u, min_temp, omega, greedy_only, out)


@kernel
def fused_learn(s, a, r, s2, terminal, active, u, rows, temps, base, min_temp, omega, greedy_only, alpha, beta,
                theta, decay, tau):
    """`LenientQ.update` in the fused loop, with its own column of draws for the lenience test."""
    _learn(rows, temps, base, s, a, r, s2, terminal, active, u, alpha, beta, theta, decay, tau)


KERNELS = Kernels(fused_act, fused_learn, learn_draws=1)
"""Each step reads one column of draws to act and, when learning, the next one to learn."""


@register_learner("lenient")
class LenientQ(TabularLearner):
    """Lenient Q-learning (LMRL2, Wei & Luke 2016): Q and a temperature per robot, state and action."""

    label = "Lenient Q"

    @classmethod
    def array_specs(cls, config, n_worlds, *, share_tables=True, n_states=N_STATES, n_actions=N_ACTIONS):
        shape = (n_worlds, config.n_robots, n_states, n_actions)
        return {"q": (shape, "float64"), "temperature": (shape, "float64")}

    @classmethod
    def table_bytes(cls, n_robots, *, shared=True, n_states=N_STATES, n_actions=N_ACTIONS, itemsize=8):
        """Q and T: two (S, m) tables per robot."""
        return 2 * per_robot_table_bytes(n_robots, n_states=n_states, n_actions=n_actions, itemsize=itemsize)

    Params = LenientParams

    @property
    def alpha(self) -> float:
        """The learning rate: `LenientParams.alpha`, or the paper's ε when it is None."""
        return float(self.config.epsilon if self.params.alpha is None else self.params.alpha)

    def initial_values(self):
        return {"q": self.params.initial_q, "temperature": self.params.max_temp}

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._rows, self._base = self.rows("q")
        self._temps = self.temperature.reshape(-1, self.temperature.shape[-1])

    def act(self, s: np.ndarray, active: np.ndarray) -> np.ndarray:
        """Boltzmann at the state's temperature, greedy once it has cooled below MinTemp (always
        greedy in the greedy modes, ties at random from the robot's stream; "floor" plays as
        "train", the temperatures being per pair)."""
        p = self.params
        u = self.streams.next()
        out = np.empty(self._base.shape, np.int64)
        _act(self._rows, self._temps, self._base, s, u, float(p.min_temp), float(p.selection),
             self.is_greedy, out)
        return out

    def fused_step(self):
        """The fused form of `act` then `update` (`KERNELS`), unless a subclass changes either."""
        if not self.keeps(LenientQ, "act", "update"):
            return None
        p = self.params
        return KERNELS, dict(rows=self._rows, temps=self._temps, base=self._base, min_temp=float(p.min_temp),
                             omega=float(p.selection), greedy_only=self.is_greedy, alpha=self.alpha,
                             beta=float(self.config.beta), theta=float(p.theta), decay=float(p.temp_decay),
                             tau=float(p.diffusion))

    def update(self, s, a, r, s2, terminal, active) -> None:
        """The lenient update (δ ≥ 0 always, δ < 0 with prob. 1 - exp(-1/(θ·T))), then T(s, a) cools."""
        p = self.params
        u = self.streams.next()
        _learn(self._rows, self._temps, self._base, s, a, r, s2, terminal, active, u, self.alpha, self.config.beta,
               float(p.theta), float(p.temp_decay), float(p.diffusion))

    def new_round(self, worlds: np.ndarray) -> None:
        """Nothing restarts: Q and the temperatures carry over."""
