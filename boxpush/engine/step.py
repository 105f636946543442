"""One push of a batch of worlds: the step that training, the PettingZoo env and the renderer share.

`observe(worlds)` gives what the robots see of every world (the state code, Figs. 2-3 and
eq. 1) together with what ψ of the next push needs (which obstacles reach into the
detection circle, and their directions) and the goal distance. `step(worlds, actions,
active, seen, config)` applies one push of every robot for Δt and returns the next
observation, the reward of eq. (5) with its three terms (eqs. 2-4) and ψ, and the goal
flags. ψ is computed once, in `kernels.psi_and_reward`, from the obstacles detected
before the push (the state the robots acted on).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Config
from . import kernels
from .dynamic import Turnover
from .world import Worlds


@dataclass
class Observation:
    """What the robots observe of B worlds, and the geometry ψ of their next push needs.

    state (B,) int64 state codes; hit (B, M) obstacles within the detection circle (the
    contact flags of the state code's sector bits); directions (B, M) their world-frame
    angles from the box centre; distance (B,) box centre to goal.
    """

    state: np.ndarray
    hit: np.ndarray
    directions: np.ndarray
    distance: np.ndarray

    @property
    def detected(self) -> np.ndarray:
        """(B,) whether any obstacle reaches into the detection circle."""
        return self.hit.any(axis=1)


@dataclass
class Outcome:
    """The result of one push: the next observation, R (eq. 5), its terms (eqs. 2-4), ψ, goal.

    reward (B,); terms (B, 3) = R_distance, R_rotation, R_obstacle; psi (B,) radians, NaN
    where no obstacle was detected before the push; goal (B,) box centre within
    `goal_tolerance` after the push.
    """

    next: Observation
    reward: np.ndarray
    terms: np.ndarray
    psi: np.ndarray
    goal: np.ndarray

    @property
    def r_distance(self) -> np.ndarray:
        return self.terms[:, 0]

    @property
    def r_rotation(self) -> np.ndarray:
        return self.terms[:, 1]

    @property
    def r_obstacle(self) -> np.ndarray:
        return self.terms[:, 2]


def observe(worlds: Worlds) -> Observation:
    """The observation of every world of `worlds` now (`kernels.observe_worlds`)."""
    m = worlds.obstacles.shape[1]
    hit, directions = np.zeros((worlds.n, m), bool), np.zeros((worlds.n, m))
    state = kernels.observe_worlds(worlds, hit, directions)
    return Observation(state, hit, directions, worlds.goal_distance())


def step(worlds: Worlds, actions: np.ndarray, active: np.ndarray | None, seen: Observation,
         config: Config, turnover: Turnover | None = None) -> Outcome:
    """Push every active world once with its robots' actions (B, n); worlds that rest stay put.

    `seen` is the observation the robots acted on; its obstacle geometry gives ψ (eq. 4).
    The pymunk worlds advance in place; the returned `Outcome` holds the next observation.
    In the dynamic world (`turnover`, `engine.dynamic`) obstacles turn over after the push,
    before the robots observe: they sense what is there now.
    """
    angle_old = worlds.box_angle
    force = worlds.push(actions, active)
    if turnover is not None:
        turnover.after_push(worlds, active)
    nxt = observe(worlds)
    n = worlds.n
    reward, psi, terms = np.empty(n), np.empty(n), np.empty((n, 3))
    kernels.psi_and_reward(force, seen.directions, seen.hit, seen.distance, nxt.distance, angle_old,
                           worlds.box_angle, config.c_d, config.w1, config.w2, config.w3,
                           float(config.reward_offset), reward, psi, terms)
    return Outcome(nxt, reward, terms, psi, nxt.distance <= config.goal_tolerance)
