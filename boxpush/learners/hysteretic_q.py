"""Hysteretic Q-learning (Matignon, Laurent & Le Fort-Piat, IROS 2007) for every robot.

Single-agent Q-learning with two learning rates: with the TD error
δ = r + β·max_a Q(s', a) - Q(s, a) (no bootstrap at the goal), Q(s, a) ← Q(s, a) + α·δ if
δ ≥ 0, else Q(s, a) + β_h·δ with β_h < α. A low reward caused by a teammate's exploration
lowers a value only slowly, so the robots stay optimistic about the coordinated action;
β_h = α is plain independent Q-learning. α = `HystereticParams.increase` (None: the
paper's ε), β_h = `HystereticParams.decrease`. Action selection and the τ schedule are
single-agent Q's (Boltzmann, Sec. II), so the update is the only difference (decision).
Arrays: q (B, n, 8192, 6), tau (B,).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..config import is_number
from ..engine.fused import Kernels, kernel
from ..engine.jitcache import njit
from . import equations, single_q
from .params import LearnerParams
from .registry import register_learner
from .single_q import SingleQ


@dataclass(frozen=True)
class HystereticParams(LearnerParams):
    """Hysteretic Q's two rates (``hysteretic_increase``, ``hysteretic_decrease``)."""

    PREFIX = "hysteretic_"
    RESULTS_V1 = True

    increase: float | None = None
    """Learning rate α for a TD error δ ≥ 0. None = `Config.epsilon`, the paper's 0.8 (decision:
    hysteretic Q then differs from single-agent Q only for δ < 0); Matignon et al. (2007) use
    α = 0.1."""
    decrease: float = 0.08
    """The smaller rate β for δ < 0. Matignon et al. (2007) use β = α/10 (α = 0.1, β = 0.01);
    here a tenth of the paper's ε = 0.8 (decision)."""

    def problems(self, config) -> str | None:
        def rate(v):
            return is_number(v) and 0 <= v <= 1

        if not (self.increase is None or rate(self.increase)):
            return self.bad("increase", "None or a number in [0, 1]")
        if not rate(self.decrease):
            return self.bad("decrease", "a number in [0, 1]")
        return None


@njit
def _learn(rows, base, s, a, r, s2, terminal, active, alpha, decrease, beta):
    """The hysteretic update of Q(s, a_i) for every robot of every active world."""
    for b in range(base.shape[0]):
        if not active[b]:
            continue
        for i in range(base.shape[1]):
            row, nxt = base[b, i] + s[b], base[b, i] + s2[b]
            k = a[b, i]
            delta = equations.td_target(rows, nxt, r[b], terminal[b], beta) - rows[row, k]
            rows[row, k] += (alpha if delta >= 0.0 else decrease) * delta


@kernel
def fused_act(s, active, u, out, rows, base, tau, alpha, decrease, beta, decay, floor, tied):
    """`HystereticQ.act` in the fused loop (`fused.Kernels`): single-agent Q's Boltzmann draw
    (`single_q.single_move`)."""
    single_q.single_move(rows, base, s, tau, u, active, tied, out)


@kernel
def fused_learn(s, a, r, s2, terminal, active, u, rows, base, tau, alpha, decrease, beta, decay, floor, tied):
    """`HystereticQ.update` in the fused loop (`fused.Kernels`): the hysteretic update, then τ decays."""
    _learn(rows, base, s, a, r, s2, terminal, active, alpha, decrease, beta)
    equations.decay_tau(tau, active, decay, floor)


KERNELS = Kernels(fused_act, fused_learn)


@register_learner("hysteretic")
class HystereticQ(SingleQ):
    """Hysteretic Q-learning: single-agent Q with a smaller rate for negative TD errors."""

    label = "Hysteretic Q"
    Params = HystereticParams

    @property
    def alpha(self) -> float:
        """The rate for δ ≥ 0: `HystereticParams.increase`, or the paper's ε when it is None."""
        return float(self.config.epsilon if self.params.increase is None else self.params.increase)

    def fused_step(self):
        """The fused form of `act` then `update` (`KERNELS`): not in "greedy" mode."""
        if self.exploration == "greedy" or not self.keeps(HystereticQ, "act", "update", "decay_tau"):
            return None
        c = self.config
        return KERNELS, dict(rows=self._rows, base=self._base, tau=self.tau, alpha=self.alpha,
                             decrease=float(self.params.decrease), beta=float(c.beta), decay=float(c.tau_decay),
                             floor=float(c.tau_min), tied=self.random_ties)

    def update(self, s, a, r, s2, terminal, active) -> None:
        """Q ← Q + α·δ (δ ≥ 0) or Q + β_h·δ (δ < 0) with the shared reward; then τ decays as in Sec. II."""
        _learn(self._rows, self._base, s, a, r, s2, terminal, active, self.alpha, float(self.params.decrease),
               self.config.beta)
        self.decay_tau(active)
