"""What a valid `Config` is: the documented ranges of its numbers and the check of its fields.

The limits (`MAX_SEED`, `FLOAT_RANGES`, ...) are those of docs/decisions.md, "Hostile input"; a
`Map`'s are `boxpush.scene`'s. `check_fields` is the body of `Config`'s check when it is made,
kept apart from the one dataclass whose fields carry their docstrings (`boxpush.config`, which
re-exports every name of this module). On the lowest floor, with `checks`, `scene` and `config`:
it loads no engine and no learner.
"""

from __future__ import annotations

import dataclasses
import re

from .checks import ConfigError, as_int, as_sequence, is_int, is_number
from .safeio import short
from .scene import Map

__all__ = ["FLOAT_RANGES", "INT_RANGES", "MAX_ARENA", "MAX_MAP_BYTES", "MAX_SEED", "MAX_SEEDS", "MAX_TEST_ROUNDS",
           "MAX_TRAIN_OBSTACLES", "NAME", "PARAMETER", "RESULTS_V1_PARAMS", "check_fields",
           "check_seeds"]

# Documented ranges of every number of a Config (docs/decisions.md, "Hostile input"; a Map's are in `scene`).
# They are wide (the paper's values sit far inside) but keep every number the kernels and
# pymunk see finite and far from overflow.
MAX_MAP_BYTES = 1 << 20
"""Size of a map or config JSON file (a map of 256 obstacles takes ~15 kB)."""
MAX_ARENA = 2000.0
"""Largest arena side: under results version 1, worlds sit `world.WORLD_SPACING` = 2048 units apart
in one Space (version 2 gives each world a Space of its own; the limit is kept for both)."""
MAX_TRAIN_OBSTACLES = 64
"""Largest obstacle count of a random training scene."""
MAX_SEED = 2**63
"""Seeds are integers in [0, 2**63): they are stored as int64 in logs and checkpoints."""
MAX_SEEDS = 4096
"""Seeds (independent teams) of one run; each is a world and a set of tables in memory."""
MAX_TEST_ROUNDS = 100_000
"""Test rounds per team of one `evaluate` call."""
FLOAT_RANGES = {
    "beta": (0.0, 1.0), "epsilon": (0.0, 1.0), "tau_decay": (0.0, 1.0),
    "tau": (1e-6, 1e6), "tau_min": (1e-6, 1e6), "glie_c": (0.0, 1.0),
    "c_d": (0.0, 1e3), "w1": (0.0, 1.0), "w2": (0.0, 1.0), "w3": (0.0, 1.0), "reward_offset": (-10.0, 10.0),
    "obstacle_turnover": (0.0, 1.0), "q_init": (-1e3, 1e3),
    "c_f": (0.0, 10.0), "c_t": (0.0, 10.0), "l": (0.0, 1e3),
    "push_force": (1e-6, 1e6), "box_mass": (1e-3, 1e6), "gravity": (1e-3, 1e3), "dt": (1e-3, 1e3),
    "robot_radius": (1e-3, 100.0), "detection_radius": (1e-3, 1e4), "goal_tolerance": (1e-3, 1e3),
    "min_start_goal_distance": (0.0, 1e4),
}
"""Allowed [min, max] of every float field of `Config` (combinations are checked besides)."""
INT_RANGES = {"n_robots": 5, "max_steps": 1_000_000, "rounds": 10_000_000, "sync_rounds": 10_000_000}
"""Largest value of every integer field of `Config` (the smallest is 1)."""


def check_seeds(seeds) -> tuple[int, ...]:
    """`seeds` as a tuple of distinct ints in [0, 2**63), at least one, at most `MAX_SEEDS`."""
    if isinstance(seeds, (str, bytes)) or not hasattr(seeds, "__len__"):
        raise ConfigError(f"seeds = {short(seeds)} is invalid: must be a list of integers")
    if not 1 <= len(seeds) <= MAX_SEEDS:
        raise ConfigError(f"seeds: {len(seeds)} given, must be 1 to {MAX_SEEDS:,}")
    out = []
    for s in seeds:
        if not is_int(s) or not 0 <= as_int(s) < MAX_SEED:
            raise ConfigError(f"seed {short(s)} is invalid: must be an integer in [0, 2**63)")
        out.append(as_int(s))
    if len(set(out)) != len(out):
        raise ConfigError(f"seeds {short(tuple(out))} repeat a seed: each seed is one independent run")
    return tuple(out)


NAME = re.compile(r"[a-z][a-z0-9_]{0,31}")
"""A learner's name (`Config.algorithm`, as `learners.registry` takes it), matched whole
(`re.fullmatch`: ``$`` would also match before a final newline)."""


PARAMETER = re.compile(r"[a-z][a-z0-9_]*_[a-z0-9]+")
"""A learner parameter's name outside its class: its learner's prefix (the learner's name and an
underscore, `learners.params.LearnerParams.PREFIX`), then its field's name."""

RESULTS_V1_PARAMS = {
    "distributed_q0": 0.0, "hysteretic_increase": None, "hysteretic_decrease": 0.08, "lenient_alpha": None,
    "lenient_max_temp": 50.0, "lenient_min_temp": 2.0, "lenient_temp_decay": 0.995, "lenient_theta": 1.0,
    "lenient_selection": 1.0, "lenient_diffusion": 0.1, "lenient_initial_q": 0.0,
}
"""The learner parameters that were `Config` fields in results version 1, with their defaults,
in that version's order (`learners.params`, ``RESULTS_V1``): `to_dict` lists them always, at
their defaults too, as every cache key of that version does, so `Config` knows these names and
defaults without importing their learners. Each is its learner's own parameter all the same;
tests/test_config.py pins that they equal the learners' declared defaults (a changed default
must change the keys)."""


def check_fields(config) -> None:
    """Refuse a `Config` whose fields are out of their documented ranges (`FLOAT_RANGES`, `INT_RANGES`,
    the combinations besides), with a `ConfigError` naming the field, the value and what is allowed;
    integers, pairs and counts are set to their plain types (`Config.__post_init__` runs this on
    every config made, its learner parameters aside)."""
    bool_fields = tuple(f.name for f in dataclasses.fields(config) if f.type == "bool")
    if not isinstance(config.algorithm, str) or not NAME.fullmatch(config.algorithm):
        raise ConfigError(f"Config.algorithm = {short(config.algorithm)} is invalid: must be a learner's name "
                          "(lower-case letters, digits, '_', at most 32)")
    if not isinstance(config.team_tie_break, str) or config.team_tie_break not in ("lowest", "random"):
        raise ConfigError(f"Config.team_tie_break = {short(config.team_tie_break)} is invalid: "
                          "must be 'lowest' or 'random'")

    if not isinstance(config.team_exploration, str) or config.team_exploration not in ("robot", "team"):
        raise ConfigError(f"Config.team_exploration = {short(config.team_exploration)} is invalid: "
                          "must be 'robot' or 'team'")

    def need(name: str, ok: bool, allowed: str) -> None:
        if not ok:
            raise ConfigError(f"Config.{name} = {short(getattr(config, name))} is invalid: must be {allowed}")

    for name, (lo, hi) in FLOAT_RANGES.items():
        v = getattr(config, name)
        need(name, is_number(v) and lo <= v <= hi, f"a finite number in [{lo:g}, {hi:g}]")
    need("beta", config.beta < 1, "< 1 (discount rate, Sec. II)")
    g = config.glie_exponent
    need("glie_exponent", g is None or (is_number(g) and 0 < g <= 1), "None or a number in (0, 1]")
    total = config.w1 + config.w2 + config.w3
    if abs(total - 1.0) > 1e-9:
        raise ConfigError(f"Config weights w1 + w2 + w3 = {total:g} is invalid: must sum to 1 (eq. 5)")
    need("tau_min", config.tau_min <= config.tau, f"in [{FLOAT_RANGES['tau_min'][0]:g}, tau = {config.tau:g}]")
    for name, hi in INT_RANGES.items():
        v = getattr(config, name)
        need(name, is_int(v) and 1 <= v <= hi, f"an integer in [1, {hi:,}]")
        object.__setattr__(config, name, as_int(v))  # a NumPy integer is kept as an int (JSON, keys)
    for name in bool_fields:
        need(name, isinstance(getattr(config, name), bool), "true or false")
    for name in ("arena_size", "box_size", "n_obstacles_train", "obstacle_radius_train"):
        v = as_sequence(getattr(config, name), 2)
        need(name, v is not None, "a pair of numbers")
        object.__setattr__(config, name, v)
    need("arena_size", all(is_number(c) and 1 <= c <= MAX_ARENA for c in config.arena_size),
         f"(width, height), each in [1, {MAX_ARENA:g}] (worlds sit {MAX_ARENA:g}+ units apart)")
    need("box_size", all(is_number(c) and 0 < c for c in config.box_size) and config.box_size[0] >= config.box_size[1],
         "(length, width), numbers > 0 with length >= width")
    w, h = config.arena_size
    need("box_size", 2 * config.box_radius <= min(w, h),
         f"a box whose diagonal ({2 * config.box_radius:g}) fits in the {w:g}x{h:g} arena at any angle")
    need("goal_tolerance", config.goal_tolerance < min(w, h) / 2,
         f"< half the arena's smaller side ({min(w, h) / 2:g})")
    lo, hi = config.n_obstacles_train
    need("n_obstacles_train", is_int(lo) and is_int(hi) and 0 <= lo <= hi <= MAX_TRAIN_OBSTACLES,
         f"(min, max) integers with 0 <= min <= max <= {MAX_TRAIN_OBSTACLES}")
    object.__setattr__(config, "n_obstacles_train", (as_int(lo), as_int(hi)))
    rlo, rhi = config.obstacle_radius_train
    need("obstacle_radius_train", is_number(rlo) and is_number(rhi) and 0 < rlo <= rhi <= min(w, h) / 2,
         f"(min, max) with 0 < min <= max <= {min(w, h) / 2:g} (half the arena's smaller side)")
    need("l", config.l < config.box_size[0] / 2, f"< half the box length ({config.box_size[0] / 2:g})")
    far = config.farthest_start_goal
    need("min_start_goal_distance", config.min_start_goal_distance <= far,
         f"<= {far:.1f}, the farthest a goal can be from a box start in the {w:g}x{h:g} arena")
    travel = config.push_force * config.n_robots / config.box_mass * config.dt**2
    if travel > config.box_size[1] / 2:
        raise ConfigError(
            f"Config push_force * n_robots / box_mass * dt^2 = {travel:.3g} is invalid: one push may move the "
            f"box at most half its width ({config.box_size[1] / 2:g}), or it would pass through walls and obstacles "
            f"(collisions are tested once per step)")
    if config.map is not None:
        if not isinstance(config.map, Map):
            raise ConfigError(f"Config.map = {short(config.map)} is invalid: must be a boxpush.Map or None")
        config.map.check(config)
