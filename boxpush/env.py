"""A PettingZoo `ParallelEnv` over the box-pushing engine: one world, one robot per agent.

The step is `step.step`, the one `training.run_rounds` calls (push → ψ → reward → goal
test → observe), on a `world.Worlds` of a single world, so an agent that drives this env
with the learners' random streams follows the same trajectory as the batched engine does
on a fixed map (a test checks it). Frames are drawn by `boxpush.figures.rendering`, which does not
import this module.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from .config import Config, ConfigError, Map, as_int
from .engine.state import N_STATES
from .engine.step import observe, step
from .engine.world import ACTION_NAMES, N_ACTIONS, Worlds, random_map
from .figures.rendering import RENDER_FPS, draw_frame
from .safeio import short

DEFAULT_SEED = 0
"""Seed of the env's generator when `reset` has never been given one (determinism first)."""


class BoxPushingEnv(ParallelEnv):
    """Multi-robot box-pushing (Wang & de Silva 2006) as a PettingZoo parallel environment.

    .. rubric:: Description

    ``n_robots`` robots push a 120×80 box across a 950×700 arena to a goal, past circular
    obstacles they know only through the box's detection circle. Each step every robot
    picks one of six pushes; the pushes act together for Δt on the box (pymunk, with floor
    friction: one robot alone cannot move the box, two can); then every robot receives the
    same reward, eq. (5). The physics, the state code and the reward are those of the
    training engine (`boxpush.engine.world`, `boxpush.engine.state`, `boxpush.engine.reward`).

    .. rubric:: Action Space

    Each agent ``robot_i`` has ``Discrete(6)``: where on the box it pushes, and which way
    (`world.ACTION_LAYOUT`; box frame, x along the long axis, L = 60 and W = 40 the half
    length and width, l = `Config.l` = 10, values for the default config):

    ======  ====  ==========================================  ==============  =================
    action  name  contact point (box frame)                   push direction  torque
    ======  ====  ==========================================  ==============  =================
    0       a1    (-L, 0): centre of the rear short face      +x (forward)    none
    1       a2    (+L, 0): centre of the front short face     -x (back)       none
    2       a3    (+l, -W): lower long face, l towards front  +y              counter-clockwise
    3       a4    (-l, -W): lower long face, l towards rear   +y              clockwise
    4       a5    (+l, +W): upper long face, l towards front  -y              clockwise
    5       a6    (-l, +W): upper long face, l towards rear   -y              counter-clockwise
    ======  ====  ==========================================  ==============  =================

    One push alone does not overcome the floor friction; two or more together do, and a
    pair of opposite torques (a3 + a4, a5 + a6) translates the box without turning it.

    .. rubric:: Observation Space

    Each agent observes ``Discrete(8192)``, the same 13-bit state code (Sec. IV-A, Figs. 2-3,
    `state.encode_state`), given as a numpy scalar of the space's dtype (``np.int64``), as
    PettingZoo's AEC wrappers and SuperSuit's vector envs expect; angles are measured
    counter-clockwise from the box's long axis:

    ======  ==============================================================================
    bits    meaning
    ======  ==============================================================================
    0-4     goal bin INT(θ / 11.25°), θ the direction of the goal (eq. 1)
    5-12    bit 5+k: sector k = [45k°, 45k° + 45°) of the detection circle holds an obstacle
    ======  ==============================================================================

    The detection circle has radius `detection_radius` (150) around the box centre; an
    obstacle counts when its disc reaches into it.

    .. rubric:: Rewards

    Every agent receives the whole team reward of eq. (5),
    R = w1·R_distance + w2·R_rotation + w3·R_obstacle, with R_distance = c_d·(Dist_old -
    Dist_new) (eq. 2), R_rotation = cos(α2 - α1) - 0.9 (eq. 3) and R_obstacle = 1 with no
    obstacle detected, else 1.5·(sin(ψ/2) - 0.3) (eq. 4), ψ the angle between the net push
    and the nearest detected obstacle direction (`reward.obstacle_angle`). Worked number,
    default weights: three robots playing a1 move an unobstructed box 2 units straight at
    the goal, R = 0.7·(0.5·2) + 0.05·(cos 0 - 0.9) + 0.25·1 = 0.7 + 0.005 + 0.25 = 0.955.

    .. rubric:: Starting State

    A scene is the box pose, the goal and the obstacles. `reset` draws one with
    `world.random_map` from the env's own ``np.random.Generator`` (box uniform over the
    arena and all angles, goal at least `min_start_goal_distance` away, obstacle count and
    radii uniform in `n_obstacles_train` and `obstacle_radius_train`), unless the config
    fixes one (``map=...``) or ``reset(options={"map": Map(...)})`` fixes it for one episode.
    The box starts at rest. The pymunk world is built anew at every reset, so an episode
    depends only on its scene and its actions, not on the episodes before it.

    .. rubric:: Episode End

    * Termination: the box centre comes within `goal_tolerance` (40) of the goal; every
      agent's ``terminations`` is True.
    * Truncation: `max_steps` (5,000) steps pass without reaching the goal; every agent's
      ``truncations`` is True. A step that reaches the goal is a termination, never also a
      truncation (the learners bootstrap from a truncated step, not from a terminal one).

    At the end ``agents`` is emptied; `reset` starts the next episode. Infos carry, per
    agent, ``distance`` (box centre to goal), ``psi`` (ψ of the step in radians, None when
    no obstacle was detected), the three reward terms (0 at reset), ``step``, ``box_xy``, ``box_angle``
    and ``success`` (goal reached).

    .. rubric:: Arguments

    ``BoxPushingEnv(config=None, *, render_mode=None, **config_kwargs)``

    * ``config_kwargs``: any `Config` field, e.g. ``n_robots=2, max_steps=500,
      map=boxpush.fig6_map()``; they change ``config`` (default `Config()`, the paper's
      values) and are validated by it.
    * ``render_mode``: None or ``"rgb_array"`` (`render` returns an (H, W, 3) uint8 frame
      drawn with matplotlib's Agg backend, no display needed).

    ``reset(seed=None, options=None)``: a seed (0 included) restarts the env's generator
    with ``np.random.default_rng(seed)``; with no seed the generator goes on, and an env
    never seeded starts from `DEFAULT_SEED`, so runs are reproducible by default. Option
    keys other than ``"map"`` are ignored (PettingZoo's API test passes one).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS, "name": "boxpush_v0"}

    def __init__(self, config: Config | None = None, *, render_mode: str | None = None, **config_kwargs):
        base = config if config is not None else Config()
        if not isinstance(base, Config):
            raise ConfigError(f"config = {config!r} is invalid: must be a boxpush.Config or None")
        self.config = base.replace(**config_kwargs) if config_kwargs else base
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r} is invalid: must be None or one of "
                             f"{self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.possible_agents = [f"robot_{i}" for i in range(self.config.n_robots)]
        self.agents: list[str] = []
        self.action_spaces = {a: spaces.Discrete(N_ACTIONS) for a in self.possible_agents}
        self.observation_spaces = {a: spaces.Discrete(N_STATES) for a in self.possible_agents}
        self.np_random = np.random.default_rng(DEFAULT_SEED)
        self.scene: Map | None = None
        self.worlds: Worlds | None = None
        self.steps = 0
        self.last_actions: np.ndarray | None = None
        self.trail: list[tuple[float, float]] = []

    def observation_space(self, agent: str) -> spaces.Discrete:
        """``Discrete(8192)``: the 13-bit state code (the same object on every call)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        """``Discrete(6)``: actions a1..a6 (the same object on every call)."""
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode; returns (observations, infos). See the class docstring."""
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        scene = (options or {}).get("map")
        if scene is not None:
            if not isinstance(scene, Map):
                raise ConfigError(f"options['map'] = {scene!r} is invalid: must be a boxpush.Map")
            scene.check(self.config)
        elif self.config.map is not None:
            scene = self.config.map
        else:
            scene = random_map(self.np_random, self.config)
        self.scene = scene
        self.worlds = Worlds(self.config, 1, max_obstacles=len(scene.obstacles))
        self.worlds.place(0, scene)
        self._seen = observe(self.worlds)
        self.steps = 0
        self.last_actions = None
        self.trail = [tuple(float(v) for v in self.worlds.box_xy[0])]
        self.agents = list(self.possible_agents)
        info = self._info(psi=None, terms=(0.0, 0.0, 0.0), success=False)
        return self._observations(self._seen.state[0]), {a: dict(info) for a in self.agents}

    def step(self, actions: dict[str, int]):
        """Every robot pushes for Δt; returns (observations, rewards, terminations,
        truncations, infos), each keyed by the agents that acted."""
        if not self.agents:
            raise RuntimeError("the episode has ended (or never started): call reset() before step()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"step() needs an action for every live agent; missing {missing}")
        # an action is an integer 0..5 (a Python or NumPy integer), never rounded: 2.7 or "3" is
        # refused, not played as 2 or 3, and True is not action 1
        picked = {ag: as_int(actions[ag]) for ag in self.possible_agents}
        bad = [ag for ag, k in picked.items() if k is None or not 0 <= k < N_ACTIONS]
        if bad:
            given = ", ".join(f"{ag}: {short(actions[ag])}" for ag in bad)
            raise ValueError(f"actions {{{given}}} are not in Discrete({N_ACTIONS}): each must be an integer "
                             f"0..{N_ACTIONS - 1} (a1..a6), not a bool, float or string")
        a = np.array([[picked[ag] for ag in self.possible_agents]], dtype=np.int64)
        c, w = self.config, self.worlds
        out = step(w, a, None, self._seen, c)
        r = float(out.reward[0])
        psi = float(out.psi[0])
        terms = tuple(float(v) for v in out.terms[0])
        s2, dist2 = out.next.state, out.next.distance
        goal = bool(dist2[0] <= c.goal_tolerance)
        self.steps += 1
        truncated = not goal and self.steps >= c.max_steps
        self._seen = out.next
        self.last_actions = a[0].copy()
        self.trail.append(tuple(float(v) for v in w.box_xy[0]))
        info = self._info(psi=None if math.isnan(psi) else psi, terms=terms, success=goal)
        agents = self.agents
        out = (self._observations(s2[0]), {ag: r for ag in agents}, {ag: goal for ag in agents},
               {ag: truncated for ag in agents}, {ag: dict(info) for ag in agents})
        if goal or truncated:
            self.agents = []
        return out

    def _observations(self, code) -> dict[str, np.integer]:
        """Each live agent's observation: the state code as a numpy scalar of its observation space's dtype
        (np.int64 for Discrete), which is what PettingZoo's API test and SuperSuit's vector envs expect."""
        return {a: self.observation_spaces[a].dtype.type(code) for a in self.agents}

    def _info(self, psi, terms, success) -> dict[str, Any]:
        w = self.worlds
        return {"distance": float(self._seen.distance[0]), "psi": psi, "r_distance": terms[0], "r_rotation": terms[1],
                "r_obstacle": terms[2], "step": self.steps, "box_xy": tuple(float(v) for v in w.box_xy[0]),
                "box_angle": float(w.box_angle[0]), "success": success}

    def frame_data(self) -> dict[str, Any]:
        """The scene as `rendering.draw_frame` takes it: pose, goal, obstacles, last actions, trail."""
        if self.worlds is None:
            raise RuntimeError("nothing to draw yet: call reset() first")
        w = self.worlds
        return {"box_xy": tuple(w.box_xy[0]), "box_angle": float(w.box_angle[0]), "goal_xy": tuple(w.goal_xy[0]),
                "obstacles": self.scene.obstacles, "actions": self.last_actions, "trail": np.array(self.trail)}

    def render(self) -> np.ndarray | None:
        """An (H, W, 3) uint8 frame in ``"rgb_array"`` mode; None (with a warning) otherwise."""
        if self.render_mode is None:
            warnings.warn("render() called without a render_mode; make the env with render_mode='rgb_array'",
                          stacklevel=2)
            return None
        return draw_frame(self.config, **self.frame_data(), title=self.caption())

    def caption(self) -> str:
        """A one-line description of the current moment: scene, step, last actions, outcome."""
        text = f"{self.scene.name if self.scene else 'no scene'} - step {self.steps}"
        if self.last_actions is not None:
            text += " - actions " + " ".join(ACTION_NAMES[k] for k in self.last_actions)
        if self.worlds is not None and not self.agents and self.steps:
            text += " - goal reached" if self._seen.distance[0] <= self.config.goal_tolerance else " - step limit"
        return text

    def close(self) -> None:
        """Release the pymunk world."""
        self.worlds = None
        self.agents = []
