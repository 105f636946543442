"""The dynamic world (Sec. IV: "obstacles may occur and disappear randomly in the path"),
the process registered in docs/decisions.md, "The dynamic world".

Each obstacle of a world has a lifetime with a per-step hazard λ (`Config.obstacle_turnover`):
after each push it disappears with probability λ, and in its place a new one appears at
once where `world.random_map` would draw one (uniform in the arena, its radius uniform in
`Config.obstacle_radius_train`), never overlapping the box, a robot, the goal's disc or
another obstacle. A map so keeps its obstacle count, and an obstacle's mean lifetime is 1/λ
pushes. The hazard is drawn ahead: each obstacle gets a geometric lifetime (pushes until it
goes, P(L = t) = (1 - λ)^(t-1) λ) when it appears, which is the same process as a Bernoulli
draw after every push, with one draw per obstacle instead of one per push.

Streams: a world's round draws from a stream of its own, spawned from its round's scene
stream (child number `round` of that stream's `SeedSequence`, so no scene draw changes and a
resumed run spawns the same child), so a world's rounds never depend on its batch-mates
under results version 2. The robots sense what is there now: the physics and the kernels'
``Worlds.obstacles`` are changed in place (`Worlds.move_obstacle`); the state code is unchanged.

A push ages the obstacles (`age`, compiled: the fused loop of `fused` calls it after each
push) and the ones whose lifetime ended are replaced (`Turnover.replace`, in Python, for
the step-by-step loop and the fused one alike: the one code that draws from the turnover
streams and moves the physics' circles).
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Config, box_circle_gap
from .jitcache import njit

MAX_TURNOVER_TRIES = 1000
"""Draws of a new obstacle before a turnover gives up: the old obstacle then stays where it
is, as if it had not gone, with a new lifetime (the arena of the defaults, 11 obstacles of
radius at most 45 beside a 120×80 box, leaves most of its area free, so this is rare;
`Turnover.kept` counts them)."""

BOX_CLEARANCE = 5.0
"""A new obstacle keeps this far from the box, as `world.random_map` keeps its obstacles (and
at least a robot's radius, so that it never overlaps a robot at a contact point)."""


def turnover_stream(scene_rng: np.random.Generator, round_index: int) -> np.random.Generator:
    """The turnover stream of a world's round: child `round_index` of its scene stream's
    `SeedSequence` (what its ``spawn`` would give as that child), made without drawing from or
    changing the scene stream."""
    ss = scene_rng.bit_generator.seed_seq
    child = np.random.SeedSequence(ss.entropy, spawn_key=tuple(ss.spawn_key) + (int(round_index),),
                                   pool_size=ss.pool_size)
    return np.random.default_rng(child)


def draw_obstacle(rng: np.random.Generator, config: Config, box_xy, box_angle: float, goal_xy,
                  others) -> tuple[float, float, float] | None:
    """A new obstacle (x, y, r) drawn as `world.random_map` draws one, clear of the box (and
    its robots), the goal's disc and the `others` (rows x, y, r); None after
    `MAX_TURNOVER_TRIES` draws that do not fit."""
    w, h = config.arena_size
    rlo, rhi = config.obstacle_radius_train
    half_w = config.box_size[1] / 2
    clearance = max(BOX_CLEARANCE, config.robot_radius)
    box, goal = (float(box_xy[0]), float(box_xy[1])), (float(goal_xy[0]), float(goal_xy[1]))
    for _try in range(MAX_TURNOVER_TRIES):
        r = rng.uniform(rlo, rhi)
        x, y = rng.uniform(r, w - r), rng.uniform(r, h - r)
        if box_circle_gap(box, float(box_angle), config.box_size, (x, y, r)) < clearance:
            continue
        if math.dist((x, y), goal) < r + half_w + config.goal_tolerance:
            continue
        if any(math.dist((x, y), (o[0], o[1])) < r + o[2] for o in others):
            continue
        return (x, y, r)
    return None


@njit
def age(life, active, expired) -> int:
    """One push in the `active` worlds (B,): each obstacle's pushes left (`Turnover.life`,
    (B, M), 0 where there is none) less one. The (world, slot) of each obstacle whose
    lifetime ended now go into the first rows of expired (B·M, 2), world by world and in
    slot order; returns how many."""
    n = 0
    for k in range(life.shape[0]):
        for j in range(life.shape[1]):
            if active[k] and life[k, j] > 0:
                life[k, j] -= 1
                if life[k, j] == 0:
                    expired[n, 0] = k
                    expired[n, 1] = j
                    n += 1
    return n


class Turnover:
    """The turnover of B worlds' obstacles at hazard λ: `start_round` when a world is placed in
    a scene, `after_push` after every push (before the robots observe); the fused loop ages
    `life` into `expired` itself (`age`) and calls `replace` with their number."""

    def __init__(self, config: Config, n_worlds: int, max_obstacles: int):
        self.config = config
        self.hazard = float(config.obstacle_turnover)
        self.life = np.zeros((n_worlds, max_obstacles), np.int64)  # pushes left; 0: no obstacle
        self.rngs: list[np.random.Generator | None] = [None] * n_worlds
        self.turnovers = np.zeros(n_worlds, np.int64)
        """Obstacles replaced so far, per world."""
        self.kept = np.zeros(n_worlds, np.int64)
        """Turnovers given up after `MAX_TURNOVER_TRIES` draws, per world."""
        self.expired = np.zeros((n_worlds * max_obstacles, 2), np.int64)
        """(world, slot) of the obstacles whose lifetime ended at the last push, in its first rows (`age`)."""
        self._all = np.ones(n_worlds, bool)

    def start_round(self, worlds, k: int, rng: np.random.Generator) -> None:
        """World k has been placed in a new scene: its obstacles' lifetimes, from its round's stream."""
        self.rngs[k] = rng
        present = ~np.isnan(worlds.obstacles[k, :, 0])
        self.life[k] = 0
        self.life[k, present] = rng.geometric(self.hazard, int(present.sum()))

    def after_push(self, worlds, active: np.ndarray | None = None) -> None:
        """One push has happened in the `active` worlds (all where None): each obstacle whose
        lifetime ends goes, and a new one appears in its place (`replace`)."""
        n = age(self.life, self._all if active is None else active, self.expired)
        if n:
            self.replace(worlds, n)

    def replace(self, worlds, n: int) -> None:
        """Replace the first n `expired` obstacles, world by world and in slot order: each by one
        drawn from its world's stream (`draw_obstacle`), then a new lifetime. (Python lists, not
        numpy rows: this runs at every turnover, and the values are the same doubles.)"""
        for k, j in self.expired[:n].tolist():
            rng = self.rngs[k]
            others = [o for i, o in enumerate(worlds.obstacles[k].tolist()) if i != j and not math.isnan(o[0])]
            new = draw_obstacle(rng, self.config, worlds.box_xy[k], worlds.box_angle[k], worlds.goal_xy[k], others)
            if new is None:
                self.kept[k] += 1
            else:
                worlds.move_obstacle(k, j, new)
                self.turnovers[k] += 1
            self.life[k, j] = rng.geometric(self.hazard)
