"""The learners of the mechanism study (notebook 10, `boxpush.study.why`): the paper's two
learners with one part changed or one measurement added, to test its explanation of why
single-agent Q learns where Team Q does not (Sec. V: peers' exploration acts as "random
noise" that "can help the robot team to escape from a local maximum").

* ``team_counted``: Team Q (Sec. III) that also counts how often each (state, joint action)
  was executed, ``tries`` (B, 8192, 6^n). Its rounds are Team Q's to the bit.
* ``team_noisy``: ``team_counted`` whose robots each replace their chosen action, with
  probability `NoisyTeamParams.noise` per step, by a uniform random action of their own drawn
  from a stream of their own: the per-robot noise that single-agent Q's peers produce,
  added to Team Q. Learning uses the executed joint action.
* ``single_probed``: single-agent Q (Sec. II) that also counts, per world, the actions
  its robots took and how many of them were not greedy (Q(s, a) below the row's maximum),
  ``probe`` (B, 2). Its rounds are single-agent Q's to the bit.
* ``single_shared``: ``single_probed`` whose robots draw their Boltzmann actions from one
  shared uniform per world and step (robot 0's stream): their random choices are correlated,
  so the peers' exploration is no longer independent noise.
* ``single_shifted``: ``single_shared`` whose robot i uses (u + i/n) mod 1 of the shared
  uniform u: draws as dependent, pushes not aligned (the correlated-noise control).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import is_number
from ..engine.fused import Kernels, kernel
from ..engine.jitcache import njit
from ..engine.state import N_STATES
from ..engine.world import N_ACTIONS
from . import equations, single_q, team_q
from .params import LearnerParams
from .registry import register_learner
from .single_q import SingleQ
from .team_q import TeamQ


@njit
def count_tries(tries, vbase, s, cols, active):
    """tries[vbase[b] + s[b], cols[b, 0]] += 1 in every active world (the executed joint action)."""
    for b in range(vbase.shape[0]):
        if active[b]:
            tries[vbase[b] + s[b], cols[b, 0]] += 1


@njit
def add_noise(u, first, noise, n_actions, active, out):
    """With probability `noise` each robot of an active world plays a uniform action instead:
    robot i's uniform u[b, first + i] < noise picks action INT(6·u / noise)."""
    for b in range(out.shape[0]):
        if not active[b]:
            continue
        for i in range(out.shape[1]):
            x = u[b, first + i]
            if x < noise:
                out[b, i] = min(int(x / noise * n_actions), n_actions - 1)


@njit
def probe_greedy(rows, base, s, actions, active, probe):
    """probe[b] += (actions taken, actions below their row's maximum) in every active world."""
    for b in range(base.shape[0]):
        if not active[b]:
            continue
        for i in range(base.shape[1]):
            row = base[b, i] + s[b]
            best = rows[row, 0]
            for k in range(1, rows.shape[1]):
                best = max(best, rows[row, k])
            probe[b, 0] += 1
            probe[b, 1] += rows[row, actions[b, i]] < best


@kernel
def team_fused_act(s, active, u, out, rows, base, visits, vbase, glie_c, glie_power, n_actions, random_ties, no_tie,
                   team_draw, cols, epsilon, beta, tied, tries, noise, first):
    """Team Q's act (`team_q.fused_act`), then the per-robot noise when `noise` > 0."""
    team_q.fused_act(s, active, u, out, rows, base, visits, vbase, glie_c, glie_power, n_actions, random_ties, no_tie,
                     team_draw, cols, epsilon, beta, tied)
    if noise > 0.0:
        add_noise(u, first, noise, n_actions, active, out)


@kernel
def team_fused_learn(s, a, r, s2, terminal, active, u, rows, base, visits, vbase, glie_c, glie_power, n_actions,
                     random_ties, no_tie, team_draw, cols, epsilon, beta, tied, tries, noise, first):
    """Team Q's update (`team_q.fused_learn`, which leaves the executed joint action in `cols`), and its count."""
    team_q.fused_learn(s, a, r, s2, terminal, active, u, rows, base, visits, vbase, glie_c, glie_power, n_actions,
                       random_ties, no_tie, team_draw, cols, epsilon, beta, tied)
    count_tries(tries, vbase, s, cols, active)


TEAM_KERNELS = Kernels(team_fused_act, team_fused_learn)


@register_learner("team_counted")
class CountedTeamQ(TeamQ):
    """Team Q that counts every (state, joint action) it executes: tries (B, 8192, 6^n)."""

    label = "Team Q (counted)"

    @classmethod
    def array_specs(cls, config, n_worlds, *, share_tables=True, n_states=N_STATES, n_actions=N_ACTIONS):
        specs = TeamQ.array_specs(config, n_worlds, share_tables=share_tables, n_states=n_states,
                                  n_actions=n_actions)
        return {**specs, "tries": ((n_worlds, n_states, n_actions**config.n_robots), "int32")}

    @classmethod
    def table_bytes(cls, n_robots, *, shared=True, n_states=N_STATES, n_actions=N_ACTIONS, itemsize=8):
        return TeamQ.table_bytes(n_robots, shared=shared, n_states=n_states, n_actions=n_actions,
                                 itemsize=itemsize) + n_states * n_actions**n_robots * 4

    noise = 0.0

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._tries = self.arrays["tries"].reshape(-1, self.n_joint)
        self._first_noise = self.config.n_robots + TeamQ.extra_streams(self.config)

    def fused_step(self):
        """Team Q's fused step (`TeamQ.fused_arrays`) with the count and the noise (none in the
        greedy modes, as `act`)."""
        noise = 0.0 if self.is_greedy else float(self.noise)
        return TEAM_KERNELS, {**self.fused_arrays(), "tries": self._tries, "noise": noise,
                              "first": self._first_noise}

    def act(self, s, active):
        """Team Q's move (`TeamQ.move`), then each robot's noise (none in the greedy modes)."""
        u = self.streams.next()
        out = self.move(u, s, active)
        if self.noise > 0.0 and not self.is_greedy:
            add_noise(u, self._first_noise, float(self.noise), self.n_actions, active, out)
        return out

    def update(self, s, a, r, s2, terminal, active) -> None:
        cols = np.empty(self._base.shape, np.int64)
        equations.joint_columns(a, self.n_actions, self._base.shape[1], cols)
        count_tries(self._tries, self._vbase, s, cols, active)
        TeamQ.update(self, s, a, r, s2, terminal, active)


@dataclass(frozen=True)
class NoisyTeamParams(LearnerParams):
    """``team_noisy``'s noise (``team_noisy_noise``)."""

    PREFIX = "team_noisy_"

    noise: float = 0.0
    """Probability per robot and step of replacing its chosen action by a uniform random one
    (the mechanism study sets it to single-agent Q's measured non-greedy share)."""

    def problems(self, config) -> str | None:
        ok = is_number(self.noise) and 0 <= self.noise <= 1
        return None if ok else self.bad("noise", "a number in [0, 1]")


@register_learner("team_noisy")
class NoisyTeamQ(CountedTeamQ):
    """Team Q plus single-agent Q's per-robot action noise (`NoisyTeamParams.noise`)."""

    label = "Team Q + peer noise"
    Params = NoisyTeamParams

    @classmethod
    def extra_streams(cls, config) -> int:
        return TeamQ.extra_streams(config) + config.n_robots  # one noise uniform per robot, after Team Q's

    @property
    def noise(self) -> float:
        return float(self.params.noise)


@njit
def shared_uniforms(u, offsets, out):
    """out[b, i] = (u[b, 0] + offsets[i]) mod 1: robot 0's uniform of the step for every robot
    of the world, robot i's shifted by offsets[i] (0 for ``single_shared``, where this is
    u[b, 0] to the bit; i/n for ``single_shifted``)."""
    for b in range(u.shape[0]):
        for i in range(out.shape[1]):
            out[b, i] = (u[b, 0] + offsets[i]) % 1.0


@kernel
def single_fused_act(s, active, u, out, rows, base, tau, epsilon, beta, decay, floor, tied, probe, shared, offsets,
                     u_one):
    """Single-agent Q's Boltzmann draws (from one uniform per world when `shared`, robot i's
    shifted by offsets[i]: `shared_uniforms`), probed; where `tied` ("greedy_random") each
    robot's greedy action, ties from its own uniform."""
    if shared and not tied:
        shared_uniforms(u, offsets, u_one)
        single_q.single_act(rows, base, s, tau, u_one, active, out)
    else:
        single_q.fused_act(s, active, u, out, rows, base, tau, epsilon, beta, decay, floor, tied)
    probe_greedy(rows, base, s, out, active, probe)


@kernel
def single_fused_learn(s, a, r, s2, terminal, active, u, rows, base, tau, epsilon, beta, decay, floor, tied, probe,
                       shared, offsets, u_one):
    """Single-agent Q's update, then τ decays (`single_q.fused_learn`)."""
    single_q.fused_learn(s, a, r, s2, terminal, active, u, rows, base, tau, epsilon, beta, decay, floor, tied)


SINGLE_KERNELS = Kernels(single_fused_act, single_fused_learn)


@register_learner("single_probed")
class ProbedSingleQ(SingleQ):
    """Single-agent Q that counts its robots' non-greedy actions: probe (B, 2)."""

    label = "single-agent Q (probed)"
    shared = False
    shifted = False
    """Whether robot i's shared uniform is shifted by i/n (``single_shifted``)."""

    @classmethod
    def array_specs(cls, config, n_worlds, *, share_tables=True, n_states=N_STATES, n_actions=N_ACTIONS):
        specs = SingleQ.array_specs(config, n_worlds, share_tables=share_tables, n_states=n_states,
                                    n_actions=n_actions)
        return {**specs, "probe": ((n_worlds, 2), "int64")}

    def fused_step(self):
        """Single-agent Q's fused step (`SingleQ.fused_arrays`) with the probe: not in "greedy" mode."""
        if self.exploration == "greedy":
            return None
        return SINGLE_KERNELS, {**self.fused_arrays(), "probe": self.arrays["probe"], "shared": self.shared,
                                "offsets": self.offsets(), "u_one": np.empty(self._base.shape)}

    def offsets(self) -> np.ndarray:
        """Robot i's shift of the shared uniform: i/n when `shifted`, else 0."""
        n = self.config.n_robots
        return np.arange(n) / n if self.shifted else np.zeros(n)

    def act(self, s, active):
        """Single-agent Q's draws (`SingleQ.act`; one uniform per world when `shared`), probed;
        in the greedy modes each robot's own stream breaks its ties, as `SingleQ.act`."""
        if self.is_greedy or not self.shared:
            out = SingleQ.act(self, s, active)
        else:
            u = self.streams.next()
            out = np.empty(self._base.shape, np.int64)
            u_one = np.empty(out.shape)
            shared_uniforms(u, self.offsets(), u_one)
            single_q.single_act(self._rows, self._base, s, self.tau, u_one, active, out)
        probe_greedy(self._rows, self._base, s, out, active, self.arrays["probe"])
        return out


@register_learner("single_shared")
class SharedSingleQ(ProbedSingleQ):
    """Single-agent Q whose robots draw from one shared uniform per world and step."""

    label = "single-agent Q (shared stream)"
    shared = True


@register_learner("single_shifted")
class ShiftedSingleQ(SharedSingleQ):
    """Single-agent Q whose robots draw from one uniform u per world and step, robot i using
    (u + i/n) mod 1 (docs/decisions.md, "The second referee round": the correlated-noise
    control). Its draws are as dependent as ``single_shared``'s, but where the robots' rows
    are equal they pick different actions, so their pushes are not aligned."""

    label = "single-agent Q (shifted shared stream)"
    shifted = True
