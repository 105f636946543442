"""`Map`: one fixed scene (box start, goal, obstacles), used for the Fig. 5/6/7 settings, with
the documented limits of its numbers; `box_circle_gap`, the exact box-obstacle distance."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .checks import ConfigError, as_sequence, is_number
from .safeio import short

if TYPE_CHECKING:
    from .config import Config

# Documented ranges of every number of a Map (docs/decisions.md, "Hostile input"): wide (the
# paper's values sit far inside) but keeping every number the kernels and pymunk see finite.
MAX_COORD = 1e6
"""Largest abs(x) of any map coordinate or radius (arena units)."""
MAX_ANGLE = 1e4
"""Largest abs(box_angle) in radians (beyond that a double's angle has lost its meaning)."""
MAX_MAP_OBSTACLES = 256
"""Obstacles of one map (each is a pymunk shape in every world)."""
MAX_NAME = 200
"""Characters of a map name."""


@dataclass(frozen=True)
class Map:
    """A fixed scene: where the box starts, where the goal is, and the obstacles.

    Coordinates are arena units with the origin at the lower-left corner; angles in radians.
    `obstacles` is a tuple of ``(x, y, radius)`` circles.
    """

    box_xy: tuple[float, float]
    box_angle: float
    goal_xy: tuple[float, float]
    obstacles: tuple[tuple[float, float, float], ...] = ()
    name: str = "map"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or len(self.name) > MAX_NAME:
            raise ConfigError(f"map name {short(self.name)} is invalid: must be a string of at most {MAX_NAME} "
                              "characters")
        object.__setattr__(self, "box_xy", _pair(self.box_xy, "box_xy", self.name))
        object.__setattr__(self, "goal_xy", _pair(self.goal_xy, "goal_xy", self.name))
        object.__setattr__(self, "box_angle", _bounded(self.box_angle, f"map {self.name!r}: box_angle", MAX_ANGLE))
        if isinstance(self.obstacles, (str, bytes, dict)) or not hasattr(self.obstacles, "__len__") \
                or len(self.obstacles) > MAX_MAP_OBSTACLES:
            n = len(self.obstacles) if hasattr(self.obstacles, "__len__") else short(self.obstacles)
            raise ConfigError(f"map {self.name!r}: obstacles must be a list of at most {MAX_MAP_OBSTACLES} "
                              f"(x, y, radius) circles, got {n}")
        obs = []
        for i, o in enumerate(self.obstacles):
            if type(o) is tuple and len(o) == 3 and type(o[0]) is type(o[1]) is type(o[2]) is float \
                    and abs(o[0]) <= MAX_COORD and abs(o[1]) <= MAX_COORD and 0 < o[2] <= MAX_COORD:
                obs.append(o)  # the common case (every random scene), without building error messages
                continue
            o = as_sequence(o, 3)
            if o is None:
                raise ConfigError(f"map {self.name!r}: obstacle {i}: expected (x, y, radius), got "
                                  f"{short(self.obstacles[i])}")
            what = f"map {self.name!r}: obstacle {i}"
            x, y = (_bounded(v, f"{what} {k}", MAX_COORD) for k, v in zip("xy", o[:2]))
            r = _bounded(o[2], f"{what} radius", MAX_COORD)
            if r <= 0:
                raise ConfigError(f"{what}: radius must be > 0, got {r:g}")
            obs.append((x, y, r))
        object.__setattr__(self, "obstacles", tuple(obs))

    def check(self, config: Config) -> None:
        """Refuse a map that the world cannot hold: box outside the arena or inside an obstacle."""
        w, h = config.arena_size
        bx, by = self.box_xy
        r_box = config.box_radius
        if not (r_box <= bx <= w - r_box and r_box <= by <= h - r_box):
            raise ConfigError(
                f"map {self.name!r}: box start {self.box_xy} must keep the whole box inside the "
                f"{w:g}x{h:g} arena (centre within [{r_box:.1f}, {w - r_box:.1f}] x "
                f"[{r_box:.1f}, {h - r_box:.1f}])"
            )
        gx, gy = self.goal_xy
        if not (0 <= gx <= w and 0 <= gy <= h):
            raise ConfigError(f"map {self.name!r}: goal {self.goal_xy} is outside the {w:g}x{h:g} arena")
        for i, (x, y, r) in enumerate(self.obstacles):
            if box_circle_gap(self.box_xy, self.box_angle, config.box_size, (x, y, r)) < 0:
                raise ConfigError(f"map {self.name!r}: box start overlaps obstacle {i} at ({x:g}, {y:g}) r={r:g}")
            if not (0 <= x <= w and 0 <= y <= h):
                raise ConfigError(f"map {self.name!r}: obstacle {i} centre ({x:g}, {y:g}) is outside the arena")
            if math.hypot(gx - x, gy - y) < r:
                raise ConfigError(f"map {self.name!r}: goal {self.goal_xy} lies inside obstacle {i} at "
                                  f"({x:g}, {y:g}) r={r:g}; the box could never reach it")
            for j in range(i):
                x2, y2, r2 = self.obstacles[j]
                if math.hypot(x - x2, y - y2) < r + r2:
                    raise ConfigError(f"map {self.name!r}: obstacles {j} and {i} overlap")

    def to_dict(self) -> dict:
        """The map as plain JSON-ready data."""
        return {
            "name": self.name,
            "box_xy": list(self.box_xy),
            "box_angle": self.box_angle,
            "goal_xy": list(self.goal_xy),
            "obstacles": [list(o) for o in self.obstacles],
        }

    @classmethod
    def from_dict(cls, d: dict) -> Map:
        """Build a map from `to_dict` data; unknown or missing keys are refused."""
        keys = {"name", "box_xy", "box_angle", "goal_xy", "obstacles"}
        if not isinstance(d, dict) or not {"box_xy", "box_angle", "goal_xy"} <= set(d) or set(d) - keys:
            got = short(sorted(map(str, d)) if isinstance(d, dict) else d)
            raise ConfigError(f"a map needs the keys {sorted(keys)}; got {got}")
        obstacles = d.get("obstacles", ())
        if not isinstance(obstacles, (list, tuple)):
            raise ConfigError(f"map obstacles must be a list of (x, y, radius), got {short(obstacles)}")
        try:
            return cls(
                box_xy=d["box_xy"],
                box_angle=d["box_angle"],
                goal_xy=d["goal_xy"],
                obstacles=tuple(obstacles),
                name=d.get("name", "map"),
            )
        except (TypeError, ValueError) as e:
            if isinstance(e, ConfigError):
                raise
            raise ConfigError(f"malformed map: {e}") from None


def _bounded(v, what: str, limit: float) -> float:
    """`v` as a float if it is a real number (not a bool) with |v| <= limit; else ConfigError."""
    if not is_number(v) or abs(v) > limit:
        raise ConfigError(f"{what} = {short(v)} is invalid: must be a finite number in [-{limit:g}, {limit:g}]")
    return float(v)


def _pair(v, name: str, map_name: str = "map") -> tuple[float, float]:
    if type(v) is tuple and len(v) == 2 and type(v[0]) is type(v[1]) is float \
            and abs(v[0]) <= MAX_COORD and abs(v[1]) <= MAX_COORD:
        return v  # the common case (every random scene; abs(nan) <= x is False), as for obstacles
    pair = as_sequence(v, 2)
    if pair is None:
        raise ConfigError(f"map {map_name!r}: {name} = {short(v)} is invalid: expected two numbers")
    x, y = (_bounded(c, f"map {map_name!r}: {name}", MAX_COORD) for c in pair)
    return (x, y)


def box_circle_gap(box_xy, angle, size, circle) -> float:
    """Distance between a rotated rectangle and a circle's edge, negative when they overlap
    (exact: from the closest point of the box to the circle centre, less the radius)."""
    c, s = math.cos(angle), math.sin(angle)
    dx, dy = circle[0] - box_xy[0], circle[1] - box_xy[1]
    lx, ly = c * dx + s * dy, -s * dx + c * dy  # circle centre in the box frame
    hx, hy = size[0] / 2, size[1] / 2
    qx, qy = min(max(lx, -hx), hx), min(max(ly, -hy), hy)
    return math.hypot(lx - qx, ly - qy) - circle[2]
