"""The mechanism study's trainings (`boxpush.study.why`, notebook 10): its scales, test family and
protocol, and the `sweep.Job` of every experiment of docs/decisions.md, "Predictions for the
mechanism" (the GLIE sweep, the reward and noise ablations, the team-size controls) and of "The
second referee round" (the optimism-matched and correlated-noise controls, `SECOND_ROUND`).

Planning their test units, running them and the analyses of their tables are
`boxpush.study.why`'s, which re-exports every name of this module.
"""

from __future__ import annotations

import numpy as np

from ..config import Config
from ..engine.reward import r_obstacle, r_rotation
from .declaration import scale_of
from .mechanism import power_label
from .sweep import Job

__all__ = ["AT_REST_SHIFT", "FAMILY", "FROZEN_TESTED", "PAPER_ROBOTS", "PAPER_SCALE", "POWERS", "PROTOCOL",
           "ROBOTS", "SCALES", "SECOND_ROUND", "SECOND_ROUND_POINTS", "TRACED", "at_rest_reward", "control_jobs",
           "noisy_job", "optimism_jobs", "optimistic_start", "probe_job", "reward_jobs", "shared_job",
           "shifted_job", "sweep_jobs"]

FAMILY = "random11"
"""The test family of every prediction (docs/decisions.md: judged on random11)."""
PROTOCOL = "restart"
"""The headline protocol: τ restarting each round, Team Q's GLIE from the saved visits."""
POWERS = (1.0, 2 / 3, 1 / 2, 1 / 3, 1 / 4)
"""The GLIE powers p of the sweep."""
ROBOTS = (2, 3, 4)
"""The team sizes n of the sweep."""
AT_REST_SHIFT = -(0.05 * (1.0 - 0.9) + 0.25 * 1.0)
"""R' - R: minus a resting box's reward with nothing detected, w2·R_rotation(Δα = 0) +
w3·R_obstacle(no obstacle) = 0.05·0.1 + 0.25·1.0 = 0.255 (eqs. 3-5 with the paper's weights).
A box at rest then earns 0 with nothing detected and less beside an obstacle; every other
step is shifted by the same constant (an episodic task's shaping: a step costs 0.255 more)."""

TRACED = ("n=3 p=1", "n=3 p=1/3", "single", "n=3 p=1 R'", "n=3 p=1/3 R'", "single R'")
"""The trainings whose test rounds are traced for the box at rest (`mechanism.stillness`)."""


SCALES = {
    "paper": {"seeds": tuple(range(8)), "rounds": 2_000, "rounds_per_map": 2, "maps": None},
    "quick": {"seeds": tuple(range(2)), "rounds": 8, "rounds_per_map": 1, "maps": (0, 1)},
}
"""Per scale: training seeds and rounds, test rounds per map and seed, which maps (None: all
24 of random11). "paper" is the study's declared reduced scale (see the module docstring)."""


def _job(algo: str, label: str, scale: str, **overrides) -> Job:
    s = scale_of(SCALES, scale)
    return Job(algo, s["seeds"], s["rounds"], tuple(sorted(overrides.items())), label=label)


def sweep_jobs(scale: str = "paper") -> list[Job]:
    """Team Q (``team_counted``) for every n of `ROBOTS` and p of `POWERS`, n = 3 first."""
    order = sorted(ROBOTS, key=lambda n: (n != 3, n))
    return [_job("team_counted", f"n={n} p={power_label(p)}", scale, n_robots=n, glie_exponent=p)
            for n in order for p in POWERS]


def probe_job(scale: str = "paper") -> Job:
    """Single-agent Q (``single_probed``, its rounds to the bit): the reference of the reward and
    noise ablations, and the measurement of its robots' non-greedy rate."""
    return _job("single_probed", "single", scale)


def control_jobs(scale: str = "paper") -> list[Job]:
    """Single-agent Q with n = 2 and 4 robots: whether a team of that size can learn the task at
    all (added after the sweep's first results showed Team Q failing with two robots at every
    p: team size changes the task, a box pushed by fewer robots moving less, besides the
    joint space)."""
    return [_job("single_probed", f"single n={n}", scale, n_robots=n) for n in ROBOTS if n != 3]


def reward_jobs(scale: str = "paper") -> list[Job]:
    """Single-agent Q and Team Q (p = 1, 1/3) with the shifted reward R' (prediction 3)."""
    return [_job("single_probed", "single R'", scale, reward_offset=AT_REST_SHIFT),
            _job("team_counted", "n=3 p=1 R'", scale, glie_exponent=1.0, reward_offset=AT_REST_SHIFT),
            _job("team_counted", "n=3 p=1/3 R'", scale, glie_exponent=1 / 3, reward_offset=AT_REST_SHIFT)]


def shared_job(scale: str = "paper") -> Job:
    """Single-agent Q whose robots share one random stream (prediction 4a)."""
    return _job("single_shared", "single shared stream", scale)


def noisy_job(noise: float, scale: str = "paper") -> Job:
    """Team Q under p = 1 with per-robot action noise at rate `noise` (prediction 4b)."""
    return _job("team_noisy", "n=3 p=1 + peer noise", scale, glie_exponent=1.0,
                params=(("team_noisy_noise", float(noise)),))


SECOND_ROUND = 2
"""The results version from which the second referee round's controls, frozen-greedy tests
and paper-scale points are planned."""


def at_rest_reward(config: Config | None = None) -> float:
    """R of a step that leaves the box at rest with nothing detected (eqs. 3-5):
    w2·R_rotation(Δα = 0) + w3·R_obstacle(no obstacle), 0.255 with the paper's weights
    (minus `AT_REST_SHIFT`)."""
    c = config or Config()
    return float(c.w2 * r_rotation(0.0, 0.0) + c.w3 * r_obstacle(np.nan))


def optimistic_start(config: Config | None = None) -> float:
    """Q₀ = at-rest reward / (1 - β) (2.55 with the paper's weights and β = 0.9): shifting every
    reward by -c shifts every Q-value by -c/(1 - β), so R from Q₀ and R' from zero tables make
    the same updates and choices up to the goal, whose target has no bootstrap term."""
    c = config or Config()
    return at_rest_reward(c) / (1.0 - c.beta)


def optimism_jobs(scale: str = "paper", base: Config | None = None) -> list[Job]:
    """The optimism-matched control: single-agent Q and Team Q (p = 1) under the paper's R with
    every Q entry starting at `optimistic_start` (`Config.q_init`)."""
    q0 = optimistic_start(base)
    return [_job("single_probed", "single Q0", scale, q_init=q0),
            _job("team_counted", "n=3 p=1 Q0", scale, glie_exponent=1.0, q_init=q0)]


def shifted_job(scale: str = "paper") -> Job:
    """The correlated-noise control: single-agent Q whose robot i draws from (u + i/n) mod 1 of
    one shared uniform u per world and step (``single_shifted``)."""
    return _job("single_shifted", "single shifted stream", scale)


FROZEN_TESTED = ("single", "n=3 p=1", "n=3 p=1/3", "single R'", "n=3 p=1 R'", "n=3 p=1/3 R'",
                 "single shared stream", "n=3 p=1 + peer noise", "single shifted stream", "single Q0", "n=3 p=1 Q0")
"""The trainings also tested under the frozen-greedy protocol (results version 2): the
ablations, the new controls and the references they are compared with."""


PAPER_ROBOTS = (2, 4)
"""The team sizes whose paper-scale point is trained here, each at its predicted boundary
p = 1/n (n = 3's points are version 1's trainings)."""
SECOND_ROUND_POINTS = (("team_counted", 4, 1 / 2), ("team_counted", 4, 2 / 3), ("single_probed", 2, None))
"""The paper-scale points added under results version 2 (the team-size boundary,
unconfounded): Team Q at n = 4 with p = 1/2 and 2/3, single-agent Q at n = 2 (algorithm,
n, GLIE power or None)."""
PAPER_SCALE = {"paper": {"seeds": tuple(range(10)), "rounds": 10_000, "rounds_per_map": 5},
               "quick": {"seeds": tuple(range(2)), "rounds": 8, "rounds_per_map": 1}}
"""Seeds, rounds and test rounds per map of those points (paper: as version 1's)."""
