"""The random training scene (Sec. V): box, obstacles and goal drawn anew each round.

`world` re-exports `random_map`, where it was first defined.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import Config, ConfigError, Map, box_circle_gap

MAX_START_GOAL_TRIES = 10_000
"""Draws of a box start and goal before `random_map` gives up (the defaults need ~1.3)."""


def random_map(rng: np.random.Generator, config: Config) -> Map:
    """Draw a training scene (Sec. V: box, obstacles and goal chosen at random each round).

    The box pose is uniform over the arena (whole box inside) and all angles; the goal is
    uniform, at least `min_start_goal_distance` from the box; the obstacle count is uniform
    in `n_obstacles_train`, each radius uniform in `obstacle_radius_train`. Obstacles do not
    overlap each other, keep 5 units clear of the box, and leave the goal reachable (the
    box centre can get within the goal tolerance). Rejection sampling, at most 100 tries
    per obstacle; an obstacle that does not fit is dropped. A start and goal far enough
    apart get at most `MAX_START_GOAL_TRIES` draws, then `ConfigError` (never a hang).
    """
    w, h = config.arena_size
    rb = config.box_radius
    margin = config.goal_tolerance
    for _try in range(MAX_START_GOAL_TRIES):
        box = (rng.uniform(rb, w - rb), rng.uniform(rb, h - rb))
        goal = (rng.uniform(margin, w - margin), rng.uniform(margin, h - margin))
        if math.dist(box, goal) >= config.min_start_goal_distance:
            break
    else:
        raise ConfigError(
            f"Config.min_start_goal_distance = {config.min_start_goal_distance:g}: no box start and goal that far "
            f"apart in {MAX_START_GOAL_TRIES:,} draws (the arena allows at most {config.farthest_start_goal:.1f}, "
            "but so far is rare); lower it")
    angle = rng.uniform(0.0, 2 * math.pi)
    lo, hi = config.n_obstacles_train
    count = int(rng.integers(lo, hi + 1))
    rlo, rhi = config.obstacle_radius_train
    half_w = config.box_size[1] / 2
    obstacles: list[tuple[float, float, float]] = []
    for _ in range(count):
        for _try in range(100):
            r = rng.uniform(rlo, rhi)
            x, y = rng.uniform(r, w - r), rng.uniform(r, h - r)
            if box_circle_gap(box, angle, config.box_size, (x, y, r)) < 5.0:
                continue
            if math.dist((x, y), goal) < r + half_w + config.goal_tolerance:
                continue
            if any(math.dist((x, y), o[:2]) < r + o[2] for o in obstacles):
                continue
            obstacles.append((x, y, r))
            break
    return Map(box_xy=box, box_angle=angle, goal_xy=goal, obstacles=tuple(obstacles), name="random")
