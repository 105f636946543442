"""The PettingZoo env's spaces and what crosses them: its arguments checked, actions in, observations out.

`BoxPushingEnv` (`boxpush.env`) keeps an episode (reset, step, copy, render); this module holds
the checks and encodings it applies at its edges, as pure functions: its config from its
arguments (`env_config`), `reset`'s seed and map (`reset_seed`, `map_option`), the observation and global-state
spaces, the agents' actions checked and made the engine's (1, n) array (`joint_action`), the
state code as each agent's observation (`observations`: the code or its 13 bits) and the global
state vector for centralised critics (`global_state`). The class docstring of `BoxPushingEnv`
is their specification. On the env's floor: it loads no study, figure, pandas or scipy.
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces

from .checks import as_int
from .config import Config, ConfigError, Map
from .engine.state import N_STATES
from .engine.world import N_ACTIONS, Worlds, action_geometry

__all__ = ["OBSERVATIONS", "OBSTACLE_FEATURES", "STATE_BITS", "env_config", "global_state", "joint_action",
           "map_option", "observation_space", "observations", "reset_seed", "state_space"]

STATE_BITS = 13
"""Bits of the state code (5 goal bits, 8 sector bits): the length of the ``"bits"`` observation."""
OBSERVATIONS = ("code", "bits")
"""The observation options: the state code as ``Discrete(8192)`` (default) or its bits as a float32 Box."""
OBSTACLE_FEATURES = 5
"""Numbers per obstacle slot of `global_state`: offset x, y in the box frame, radius, detected, present."""


def env_config(config: Config | None, max_cycles: int | None, config_kwargs: dict) -> Config:
    """The env's config: `config` (default `Config()`) changed by `config_kwargs` (any `Config` field) and
    `max_cycles` (PettingZoo's name for `Config.max_steps`); anything else, or the two limits disagreeing, is
    refused (`ConfigError`)."""
    base = config if config is not None else Config()
    if not isinstance(base, Config):
        raise ConfigError(f"config = {config!r} is invalid: must be a boxpush.Config or None")
    if max_cycles is not None:
        if config_kwargs.get("max_steps", max_cycles) != max_cycles:
            raise ConfigError(f"max_cycles = {max_cycles!r} and max_steps = {config_kwargs['max_steps']!r} "
                              "disagree: give one of them (max_cycles is PettingZoo's name for max_steps)")
        config_kwargs["max_steps"] = max_cycles
    return base.replace(**config_kwargs) if config_kwargs else base


def reset_seed(seed) -> int:
    """`reset`'s seed as an int; one that is no integer >= 0 is refused (TypeError, ValueError) naming it."""
    k = as_int(seed)
    if k is None or k < 0:
        raise (TypeError if k is None else ValueError)(
            f"reset(seed={reprlib.repr(seed)}): seed must be None or an integer >= 0")
    return k


def map_option(options, config: Config) -> Map | None:
    """The scene `reset`'s `options` fix for one episode (their ``"map"``, checked against `config`), or None;
    options that are no mapping, or a map that is no `Map`, are refused naming them."""
    if options is not None and not isinstance(options, Mapping):
        raise TypeError(f"reset(options={reprlib.repr(options)}): options must be None or a dict, "
                        "e.g. {'map': boxpush.fig6_map()}")
    scene = (options or {}).get("map")
    if scene is not None:
        if not isinstance(scene, Map):
            raise ConfigError(f"options['map'] = {scene!r} is invalid: must be a boxpush.Map")
        scene.check(config)
    return scene


def observation_space(observation: str) -> spaces.Space:
    """One agent's observation space: ``Discrete(8192)`` for ``"code"``, ``Box(0, 1, (13,), float32)`` for
    ``"bits"``."""
    return spaces.Discrete(N_STATES) if observation == "code" else spaces.Box(0.0, 1.0, (STATE_BITS,), np.float32)


def state_space(config: Config, max_obstacles: int) -> spaces.Box:
    """The global state's space, ``Box(-1, 1, (8 + 3n + 5K,), float32)`` for n robots and K obstacle slots."""
    return spaces.Box(-1.0, 1.0, (8 + 3 * config.n_robots + OBSTACLE_FEATURES * max_obstacles,), np.float32)


def joint_action(actions, live: list[str], agents: list[str]) -> np.ndarray:
    """The live agents' `actions` (a mapping with one per live agent) as the engine's (1, n) int64 array in
    the order of `agents`; a missing or invalid action is refused (ValueError) naming the agents."""
    missing = [a for a in live if a not in actions]
    if missing:
        raise ValueError(f"step() needs an action for every live agent; missing {missing}")
    # an action is an integer 0..5 (a Python or NumPy integer), never rounded: 2.7 or "3" is
    # refused, not played as 2 or 3, and True is not action 1
    picked = {ag: as_int(actions[ag]) for ag in agents}
    bad = [ag for ag, k in picked.items() if k is None or not 0 <= k < N_ACTIONS]
    if bad:
        given = ", ".join(f"{ag}: {reprlib.repr(actions[ag])}" for ag in bad)
        raise ValueError(f"actions {{{given}}} are not in Discrete({N_ACTIONS}): each must be an integer "
                         f"0..{N_ACTIONS - 1} (a1..a6), not a bool, float or string")
    return np.array([[picked[ag] for ag in agents]], dtype=np.int64)


def observations(code, live: list[str], observation_spaces: dict[str, spaces.Space],
                 observation: str) -> dict[str, Any]:
    """Each live agent's observation of state code `code`: a numpy scalar of Discrete's dtype (what
    PettingZoo's API test and SuperSuit's vector envs expect), or its 13 bits as float32 (one array each)."""
    if observation == "code":
        return {a: observation_spaces[a].dtype.type(code) for a in live}
    bits = ((int(code) >> np.arange(STATE_BITS)) & 1).astype(np.float32)
    return {a: bits.copy() for a in live}


def global_state(config: Config, worlds: Worlds, last_actions: np.ndarray | None, hit: np.ndarray,
                 max_obstacles: int) -> np.ndarray:
    """The global state of world 0, float32 in `state_space`: box, goal, robots (where they last pushed),
    the `max_obstacles` obstacles nearest the box (`hit`: the state code's detection flags of each)."""
    c, w = config, worlds
    size = np.asarray(c.arena_size, dtype=float)
    diagonal = math.hypot(*c.arena_size)
    xy, angle = w.box_xy[0], float(w.box_angle[0])
    cos, sin = math.cos(angle), math.sin(angle)
    to_box = np.array([[cos, sin], [-sin, cos]])  # world frame -> box frame
    robots = np.zeros((c.n_robots, 3))
    if last_actions is not None:
        points, _ = action_geometry(c)
        robots[:, :2] = (points[last_actions] @ to_box + xy) / size
        robots[:, 2] = 1.0
    obstacles = np.zeros((max_obstacles, OBSTACLE_FEATURES))
    discs = w.obstacles[0]  # what is there now (the scene's, or those of the dynamic world)
    if len(discs):
        gap = np.hypot(*(discs[:, :2] - xy).T) - discs[:, 2]
        near = np.argsort(gap, kind="stable")[:max_obstacles]
        obstacles[: len(near), :2] = (discs[near, :2] - xy) @ to_box.T / diagonal
        obstacles[: len(near), 2] = discs[near, 2] / diagonal
        obstacles[: len(near), 3] = hit[near]  # the state code's own flags
        obstacles[: len(near), 4] = 1.0
    goal = np.asarray(w.goal_xy[0])
    out = np.concatenate([xy / size, [cos, sin], goal / size, to_box @ (goal - xy) / diagonal,
                          robots.ravel(), obstacles.ravel()])
    return np.clip(out, -1.0, 1.0).astype(np.float32)
