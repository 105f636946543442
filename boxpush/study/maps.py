"""Pre-registered families of test maps (issue 9): the evidence the verdict is judged on.

One invented map (``fig6``) cannot carry the verdict: it is one point in a space of maps.
The families below are drawn by `generate_families`, a pure function of `FAMILY_SEED` and a
`Config` (arena, box, goal tolerance, training radii), and written to
``data/maps/families/<family>.json``. They were committed before any result was computed
on them, so the git history is the pre-registration; `tests/study/test_maps.py` regenerates them
and checks the committed files are byte-identical, so they cannot drift.

Families (`test_maps()` returns them by name, each a list of `Map`):

* ``fig6``: the 11-obstacle stand-in for the paper's "tricky environment" (Fig. 6a).
* ``ladder``: fig6 with its on-line obstacles (a disc that crosses the straight start–goal
  segment: obstacles 0 and 5) moved off the line by 0/20/40/60 units, crossed with every
  obstacle radius scaled by 1/0.8/0.6 (12 maps, from fig6 itself to an easy version).
* ``random11``: 24 random maps with 11 obstacles and start–goal distance in [680, 700]
  (fig6's is 690); 12 ``blocked`` (an obstacle disc crosses the start–goal segment) and
  12 ``open`` (a corridor of half-width box width / 2 + 5 around the segment is clear).
* ``obstacles``: 10 random maps for each obstacle count 0, 3, 6, 11, 15, start–goal in
  [680, 700], obstacles placed as in training (how success falls with clutter).
* ``heldout``: the verdict's confirmatory family, 20 blocked and 20 open random 11-obstacle
  maps from `HELDOUT_SEED`.
* ``validation``: the contest's tuning family, 10 blocked and 10 open from
  `VALIDATION_SEED` (docs/decisions.md, "The contest and the SQKF verdict").
* ``dynamic``: the dynamic world's test family, 10 blocked and 10 open random 11-obstacle
  maps from `DYNAMIC_SEED`, drawn like the held-out family (docs/decisions.md, "The dynamic
  world"): the maps a round starts from, before its obstacles turn over.

Random maps follow `world.random_map`'s rules (obstacles apart, 5 units clear of the box,
the goal reachable, radii uniform in `Config.obstacle_radius_train`, box angle uniform),
with every coordinate rounded to 0.1 before it is checked, so the JSON holds exactly the
maps that were checked.
"""

from __future__ import annotations

import functools
import json
import math
import os
from pathlib import Path

import numpy as np

from ..config import Config, ConfigError, Map, box_circle_gap, fig6_map
from ..safeio import InputError, load_json_file

FAMILY_SEED = 20260914
"""The seed of every random family (fixed once, before any result; never change it)."""
GENERATOR_VERSION = 1
FAMILIES_DIR = Path(__file__).resolve().parent.parent / "data" / "maps" / "families"
FAMILY_NAMES = ("fig6", "ladder", "random11", "obstacles")
"""The exploratory families: version 1's multiverse, and the exploratory worlds of version 2."""
HELDOUT = "heldout"
"""The confirmatory family of the verdict's version 2 (docs/decisions.md, "Verdict rules,
version 2"): drawn from `HELDOUT_SEED`, committed with those rules before any test round ran
on it, and not in `FAMILY_NAMES`, so version 1's multiverse never touches it."""
HELDOUT_SEED = 20261217
"""The seed of the held-out family (fixed with the version-2 rules; never change it)."""
HELDOUT_PER_KIND = 20
VALIDATION = "validation"
"""The contest's validation family (docs/decisions.md, "The contest and the SQKF verdict
(pre-registered)"): where tuning trials are scored, apart from every test family."""
VALIDATION_SEED = 20261218
VALIDATION_PER_KIND = 10
DYNAMIC = "dynamic"
"""The dynamic world's test family (`boxpush.study.dynamic`): held-out-like maps from a seed of
its own, committed before any round of the dynamic world ran on them."""
DYNAMIC_SEED = 20261224
"""The seed of the dynamic family (fixed with the family; never change it)."""
DYNAMIC_PER_KIND = 10

LADDER_SHIFTS = (0.0, 20.0, 40.0, 60.0)
LADDER_RADIUS_SCALES = (1.0, 0.8, 0.6)
RANDOM11_PER_KIND = 12
START_GOAL = (680.0, 700.0)
OBSTACLE_COUNTS = (0, 3, 6, 11, 15)
MAPS_PER_COUNT = 10
CORRIDOR_CLEARANCE = 5.0


def _segment_distance(p, a, b) -> float:
    """Distance from point p to the segment a–b."""
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    t = ((p[0] - ax) * dx + (p[1] - ay) * dy) / (dx * dx + dy * dy)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy)


def on_line(scene: Map) -> list[int]:
    """Indices of the obstacles whose disc crosses the straight start–goal segment."""
    return [i for i, (x, y, r) in enumerate(scene.obstacles)
            if _segment_distance((x, y), scene.box_xy, scene.goal_xy) < r]


def corridor_open(scene: Map, config: Config) -> bool:
    """Whether every obstacle keeps box width / 2 + 5 units from the start–goal segment."""
    half = config.box_size[1] / 2 + CORRIDOR_CLEARANCE
    return all(_segment_distance((x, y), scene.box_xy, scene.goal_xy) >= r + half for x, y, r in scene.obstacles)


def ladder(base: Map, config: Config) -> list[Map]:
    """The difficulty ladder around `base`: on-line obstacles moved perpendicular to the
    start–goal line by each of `LADDER_SHIFTS`, crossed with radii scaled by each of
    `LADDER_RADIUS_SCALES`. An obstacle moves to the side of the line its centre is on
    (a centre on the line moves to the right of the start→goal direction)."""
    (sx, sy), (gx, gy) = base.box_xy, base.goal_xy
    length = math.hypot(gx - sx, gy - sy)
    nx, ny = -(gy - sy) / length, (gx - sx) / length  # left normal of start→goal
    moving = on_line(base)
    out = []
    for scale in LADDER_RADIUS_SCALES:
        for shift in LADDER_SHIFTS:
            obs = []
            for i, (x, y, r) in enumerate(base.obstacles):
                if i in moving:
                    side = (x - sx) * nx + (y - sy) * ny
                    sign = 1.0 if side > 0 else -1.0
                    x, y = round(x + sign * shift * nx, 1), round(y + sign * shift * ny, 1)
                obs.append((x, y, round(r * scale, 1)))
            name = f"{base.name}-shift{shift:g}-r{scale:g}"
            m = Map(base.box_xy, base.box_angle, base.goal_xy, tuple(obs), name=name)
            m.check(config)
            out.append(m)
    return out


def _r(v: float) -> float:
    return round(float(v), 1)


def _start_goal(rng: np.random.Generator, config: Config) -> tuple[tuple, float, tuple]:
    w, h = config.arena_size
    rb, margin = config.box_radius, config.goal_tolerance
    while True:
        box = (_r(rng.uniform(rb, w - rb)), _r(rng.uniform(rb, h - rb)))
        d, heading = rng.uniform(*START_GOAL), rng.uniform(0.0, 2 * math.pi)
        goal = (_r(box[0] + d * math.cos(heading)), _r(box[1] + d * math.sin(heading)))
        if margin <= goal[0] <= w - margin and margin <= goal[1] <= h - margin:
            return box, round(float(rng.uniform(0.0, 2 * math.pi)), 4), goal


def _fits(o, box, angle, goal, obstacles, config: Config) -> bool:
    x, y, r = o
    w, h = config.arena_size
    return (r <= x <= w - r and r <= y <= h - r
            and box_circle_gap(box, angle, config.box_size, o) >= 5.0
            and math.dist((x, y), goal) >= r + config.box_size[1] / 2 + config.goal_tolerance
            and all(math.dist((x, y), p[:2]) >= p[2] + r for p in obstacles))


def random_scene(rng: np.random.Generator, config: Config, n_obstacles: int, kind: str = "any",
                 name: str = "random") -> Map:
    """One random test map with exactly `n_obstacles`; `kind` "blocked" puts the first
    obstacle across the start–goal segment, "open" keeps the corridor clear, "any" neither.
    Whole maps are redrawn until every obstacle fits (at most 200 tries per obstacle)."""
    w, h = config.arena_size
    rlo, rhi = config.obstacle_radius_train
    while True:
        box, angle, goal = _start_goal(rng, config)
        obstacles: list[tuple[float, float, float]] = []
        for i in range(n_obstacles):
            for _try in range(200):
                r = _r(rng.uniform(rlo, rhi))
                if kind == "blocked" and i == 0:  # a centre near the middle of the line, disc across it
                    t, off = rng.uniform(0.3, 0.7), rng.uniform(-0.5, 0.5) * r
                    length = math.dist(box, goal)
                    ux, uy = (goal[0] - box[0]) / length, (goal[1] - box[1]) / length
                    o = (_r(box[0] + t * length * ux - off * uy), _r(box[1] + t * length * uy + off * ux), r)
                else:
                    o = (_r(rng.uniform(r, w - r)), _r(rng.uniform(r, h - r)), r)
                if not _fits(o, box, angle, goal, obstacles, config):
                    continue
                corridor = r + config.box_size[1] / 2 + CORRIDOR_CLEARANCE
                if kind == "open" and _segment_distance(o[:2], box, goal) < corridor:
                    continue
                obstacles.append(o)
                break
            else:
                break
        if len(obstacles) < n_obstacles:
            continue
        m = Map(box, angle, goal, tuple(obstacles), name=name)
        if kind == "blocked" and not on_line(m):
            continue
        m.check(config)
        return m


def generate_families(config: Config | None = None, seed: int = FAMILY_SEED) -> dict[str, list[Map]]:
    """Every family, drawn from `seed` (each family its own child stream of it)."""
    config = config or Config()
    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2)]
    fig6 = fig6_map()
    r11 = []
    for k in range(RANDOM11_PER_KIND):
        for kind in ("blocked", "open"):
            r11.append(random_scene(streams[0], config, 11, kind, name=f"random11-{kind}-{k:02d}"))
    clutter = [random_scene(streams[1], config, n, name=f"obstacles{n:02d}-{k:02d}")
               for n in OBSTACLE_COUNTS for k in range(MAPS_PER_COUNT)]
    return {"fig6": [fig6], "ladder": ladder(fig6, config), "random11": r11, "obstacles": clutter}


def random11_family(name: str, per_kind: int, seed: int, config: Config | None = None) -> list[Map]:
    """`per_kind` blocked and as many open random 11-obstacle maps (start–goal in `START_GOAL`),
    drawn like ``random11`` but from `seed`, named ``<name>-<kind>-<k>``."""
    config = config or Config()
    rng = np.random.default_rng(seed)
    return [random_scene(rng, config, 11, kind, name=f"{name}-{kind}-{k:02d}")
            for k in range(per_kind) for kind in ("blocked", "open")]


def generate_heldout(config: Config | None = None, seed: int = HELDOUT_SEED) -> list[Map]:
    """The held-out family: `HELDOUT_PER_KIND` blocked and as many open maps from `seed`."""
    return random11_family(HELDOUT, HELDOUT_PER_KIND, seed, config)


def generate_validation(config: Config | None = None, seed: int = VALIDATION_SEED) -> list[Map]:
    """The validation family: `VALIDATION_PER_KIND` blocked and as many open maps from `seed`."""
    return random11_family(VALIDATION, VALIDATION_PER_KIND, seed, config)


def generate_dynamic(config: Config | None = None, seed: int = DYNAMIC_SEED) -> list[Map]:
    """The dynamic family: `DYNAMIC_PER_KIND` blocked and as many open maps from `seed`."""
    return random11_family(DYNAMIC, DYNAMIC_PER_KIND, seed, config)


def family_json(name: str, maps: list[Map], seed: int = FAMILY_SEED) -> str:
    """The text of ``data/maps/families/<name>.json``: the maps and how they were drawn."""
    # "boxpush.maps": the generator's module when the families were committed (the pre-registration); kept
    doc = {"family": name, "generator": {"module": "boxpush.maps", "version": GENERATOR_VERSION, "seed": seed},
           "maps": [m.to_dict() for m in maps]}
    return json.dumps(doc, indent=1) + "\n"


def write_families(folder: str | Path = FAMILIES_DIR, config: Config | None = None) -> list[Path]:
    """(Re)write every family file in `folder`; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, maps in generate_families(config).items():
        path = folder / f"{name}.json"
        path.write_text(family_json(name, maps))
        paths.append(path)
    path = folder / f"{HELDOUT}.json"
    path.write_text(family_json(HELDOUT, generate_heldout(config), HELDOUT_SEED))
    valid = folder / f"{VALIDATION}.json"
    valid.write_text(family_json(VALIDATION, generate_validation(config), VALIDATION_SEED))
    dynamic = folder / f"{DYNAMIC}.json"
    dynamic.write_text(family_json(DYNAMIC, generate_dynamic(config), DYNAMIC_SEED))
    return paths + [path, valid, dynamic]


def load_family(path: str | Path, config: Config | None = None) -> list[Map]:
    """The maps of one family file, each checked against `config`. A file read and checked
    against the default config is kept for the process, keyed by its path, size and
    modification time (the studies' planners read every committed family once per test unit)."""
    path = Path(path)
    if not os.path.lexists(path):
        raise ConfigError(f"{path}: no such map family file")
    if config is None:
        st = path.stat()
        return list(_checked_family(str(path), str(path.resolve()), st.st_size, st.st_mtime_ns))
    return _read_family(path, config)


@functools.lru_cache(maxsize=32)
def _checked_family(path: str, resolved: str, size: int, mtime_ns: int) -> tuple[Map, ...]:
    """`_read_family` against the default config, once per file (`resolved`) and version (`size`,
    `mtime_ns`); `path` as given, for its messages."""
    return tuple(_read_family(Path(path), Config()))


def _read_family(path: Path, config: Config) -> list[Map]:
    """The maps of the family file at `path`, each checked against `config`."""
    try:
        doc = load_json_file(path, "map family file")
    except InputError as e:
        raise ConfigError(str(e)) from None
    try:
        maps = [Map.from_dict(d) for d in doc["maps"]]
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
    except (KeyError, TypeError) as e:
        raise ConfigError(f"{path}: not a map family file ({e.__class__.__name__})") from None
    for m in maps:
        m.check(config)
    return maps


def test_maps(folder: str | Path = FAMILIES_DIR) -> dict[str, list[Map]]:
    """The pre-registered test map families by name, read from the committed files: the
    exploratory `FAMILY_NAMES`, the confirmatory `HELDOUT`, the contest's `VALIDATION`, then the
    dynamic world's `DYNAMIC`."""
    return {name: load_family(Path(folder) / f"{name}.json")
            for name in (*FAMILY_NAMES, HELDOUT, VALIDATION, DYNAMIC)}


test_maps.__test__ = False  # not a pytest test, despite its name


def main() -> int:
    """``python -m boxpush.study.maps``: rewrite data/maps/families/ (only ever needed once)."""
    for p in write_families():
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
