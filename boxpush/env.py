"""A PettingZoo `ParallelEnv` over the box-pushing engine: one world, one robot per agent.

The step is `step.step`, the one `rounds.run_rounds` calls (push → ψ → reward → goal
test → observe), on a `world.Worlds` of a single world, so an agent that drives this env
with the learners' random streams follows the same trajectory as the batched engine does
on a fixed map (a test checks it). Frames are drawn by `boxpush.engine.drawing` (the env's
`render`, `frame_data` and `caption` are `boxpush.env_render.Rendering`'s), and the spaces,
the checks of actions and the observations and global state are `boxpush.env_spaces`'
(`STATE_BITS`, `OBSERVATIONS`, `OBSTACLE_FEATURES` are importable from here too); the env loads
no figure, study or file module (no pandas, no scipy).

PettingZoo's module conventions: `parallel_env` (this class), `raw_env` (its AEC form) and
`env` (the AEC form with PettingZoo's order check), each taking ``max_cycles``,
``render_mode``, ``observation`` and any `Config` field.
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from .config import Config, Map
from .engine.drawing import RENDER_FPS
from .engine.dynamic import Turnover, turnover_stream
from .engine.step import observe, step
from .engine.world import N_ACTIONS, Worlds, random_map
from .env_render import Rendering
from .env_spaces import (  # noqa: F401 - STATE_BITS, OBSTACLE_FEATURES: importable from here too
    OBSERVATIONS,
    OBSTACLE_FEATURES,
    STATE_BITS,
    env_config,
    global_state,
    joint_action,
    map_option,
    observation_space,
    observations,
    reset_seed,
    state_space,
)


class BoxPushingEnv(Rendering, ParallelEnv):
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

    Each agent observes the 13-bit state code (Sec. IV-A, Figs. 2-3, `state.encode_state`);
    angles are measured counter-clockwise from the box's long axis:

    ======  ==============================================================================
    bits    meaning
    ======  ==============================================================================
    0-4     goal bin INT(θ / 11.25°), θ the direction of the goal (eq. 1)
    5-12    bit 5+k: sector k = [45k°, 45k° + 45°) of the detection circle holds an obstacle
    ======  ==============================================================================

    ``observation="code"`` (default, what the paper's tables index): ``Discrete(8192)``, the
    code as a numpy scalar of the space's dtype (``np.int64``). ``observation="bits"``:
    ``Box(0, 1, (13,), float32)``, element k = bit k of the code, for the wrappers and
    networks that need vectors (SuperSuit's ``dtype``, ``flatten``, ``normalize_obs``,
    ``frame_stack``; Stable-Baselines3's MLPs). The detection circle has radius
    `detection_radius` (150) around the box centre; an obstacle counts when its disc reaches into it.

    .. rubric:: Global state (centralised critics)

    `state` returns a float32 vector in `state_space` = ``Box(-1, 1, (8 + 3n + 5K,))``, all
    the world holds that the robots' 13 bits coarsen, for critics trained with the whole
    picture (MAPPO, QMIX, COMA): [0:2] box centre / arena size, [2:4] cos and sin of the box
    heading, [4:6] goal / arena size, [6:8] goal minus box centre in the box frame / arena
    diagonal (what eq. 1 bins); per robot i, [8+3i : 11+3i] its contact point of the last
    push / arena size and 1 (all 0 before the first push: robots are points that stand where
    they push); then K = `max_obstacles` slots, nearest obstacle disc first, each its centre
    minus the box centre in the box frame / arena diagonal, radius / arena diagonal,
    detected (reaches into the detection circle: 0 or 1) and 1 (empty slots all 0). K is
    the most obstacles a scene of the config can hold (``n_obstacles_train[1]``, or the
    fixed map's count); a scene given by ``reset(options=...)`` with more shows its K nearest.
    The box is at rest between steps, so this state is Markov for the physics.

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
    depends only on its scene and its actions, not on the episodes before it. In the dynamic
    world (`Config.obstacle_turnover` > 0, `engine.dynamic`) obstacles also turn over after
    every push, from a stream of the episode's own: child k of the env's generator's
    `SeedSequence` for the k-th episode since it was seeded (`dynamic.turnover_stream`).

    .. rubric:: Episode End

    * Termination: the box centre comes within `goal_tolerance` (40) of the goal; every
      agent's ``terminations`` is True.
    * Truncation: ``max_cycles`` (= `Config.max_steps`, 5,000) steps pass without reaching
      the goal; every agent's ``truncations`` is True. A step that reaches the goal is a
      termination, never also a truncation (learners bootstrap from a truncated step, not
      from a terminal one).

    At the end ``agents`` is emptied; `reset` starts the next episode.

    .. rubric:: Infos

    Every value is a number, a bool or a pair of floats (never None or NaN: replay buffers
    stack them). A step's infos carry, per agent, ``distance`` (box centre to goal), ``psi``
    (ψ of the step in radians; 0.0 when ``obstacle_detected`` is False), ``obstacle_detected``,
    the three reward terms ``r_distance``, ``r_rotation``, ``r_obstacle``, ``step``,
    ``box_xy``, ``box_angle``, ``success`` (goal reached) and ``TimeLimit.truncated`` (the
    step limit ended the episode: Stable-Baselines3 then bootstraps). Reset's infos have
    other keys, ``start_distance``, ``start_box_xy``, ``start_box_angle``, so a vector env
    that merges the next episode's reset infos into the last step's (SuperSuit's
    ``pettingzoo_env_to_vec_env_v1``) overwrites none of them.

    .. rubric:: Seeding and copies

    ``reset(seed=s)`` (0 included) restarts the env's generator with
    ``np.random.default_rng(s)``; without a seed the generator goes on. An env never seeded
    draws its generator's seed from the operating system at its first reset (as Gymnasium
    does; `np_random_seed` then holds it), so copies made before that (SuperSuit's
    ``concat_vec_envs_v1``, ``SubprocVecEnv``) draw different scenes. An env pickles and
    deep-copies at any moment and the copy continues bit for bit: the copy rebuilds its
    pymunk world from the scene and replays the episode's pushes (`__setstate__`). Chipmunk
    warm-starts each step from the last one's impulses: a world rebuilt at the last pose loses
    those of the contacts and the friction joints, and pymunk's own ``Space.copy`` (pymunk
    7.4) keeps the contacts' but not the joints', so neither continues exactly (each left the
    original's path in some trials; the replay never does).

    .. rubric:: Arguments

    ``BoxPushingEnv(config=None, *, max_cycles=None, render_mode=None, observation="code", **config_kwargs)``

    * ``config_kwargs``: any `Config` field, e.g. ``n_robots=2, map=boxpush.fig6_map()``;
      they change ``config`` (default `Config()`, the paper's values) and are validated by it.
    * ``max_cycles``: the step limit, PettingZoo's name for `Config.max_steps`.
    * ``render_mode``: None, ``"rgb_array"`` (`render` returns an (H, W, 3) uint8 frame drawn
      with matplotlib's Agg backend, no display needed) or ``"human"`` (`render` shows the
      frame in a matplotlib window; where there is no display it says so once, in one warning
      line, and draws nothing).
    * ``observation``: ``"code"`` or ``"bits"`` (see Observation Space).

    Option keys of `reset` other than ``"map"`` are ignored (PettingZoo's API test passes one).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": RENDER_FPS, "name": "boxpush_v0"}

    def __init__(self, config: Config | None = None, *, max_cycles: int | None = None,
                 render_mode: str | None = None, observation: str = "code", **config_kwargs):
        self.config = env_config(config, max_cycles, config_kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r} is invalid: must be None or one of "
                             f"{self.metadata['render_modes']}")
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation = {observation!r} is invalid: must be one of {list(OBSERVATIONS)}")
        self.render_mode = render_mode
        self.observation = observation
        self.possible_agents = [f"robot_{i}" for i in range(self.config.n_robots)]
        self.agents: list[str] = []
        self.action_spaces = {a: spaces.Discrete(N_ACTIONS) for a in self.possible_agents}
        self.observation_spaces = {a: observation_space(observation) for a in self.possible_agents}
        c = self.config
        self.max_obstacles = max(c.n_obstacles_train[1], len(c.map.obstacles) if c.map is not None else 0)
        self.state_space = state_space(c, self.max_obstacles)
        self.np_random_seed: int | None = None
        self._np_random: np.random.Generator | None = None
        self.scene: Map | None = None
        self.worlds: Worlds | None = None
        self.steps = 0
        self.last_actions: np.ndarray | None = None
        self.played: list[np.ndarray] = []  # the episode's actions, which a copy replays
        self.trail: list[tuple[float, float]] = []
        self._window: Any = None
        self._episodes = 0  # since the generator was seeded: the dynamic world's stream of the next one
        self._turnover_start: dict | None = None  # its stream's first state (a copy replays it)
        self._turnover: Turnover | None = None

    @property
    def np_random(self) -> np.random.Generator:
        """The env's generator of scenes; seeded from the operating system on first use if `reset` never got a seed."""
        if self._np_random is None:
            entropy = np.random.SeedSequence().entropy
            self._np_random, self.np_random_seed = np.random.default_rng(entropy), entropy
        return self._np_random

    def observation_space(self, agent: str) -> spaces.Space:
        """``Discrete(8192)`` or ``Box(0, 1, (13,), float32)``: the state code (the same object on every call)."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        """``Discrete(6)``: actions a1..a6 (the same object on every call)."""
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode; returns (observations, infos). See the class docstring.

        `seed` is None or an integer >= 0 and `options` None or a dict (its ``"map"``, a `Map`,
        read; other keys are ignored, as PettingZoo's API test expects); anything else is
        refused (TypeError, ValueError) naming the argument."""
        if seed is not None:
            self._np_random, self.np_random_seed = np.random.default_rng(reset_seed(seed)), seed
            self._episodes = 0
        scene = map_option(options, self.config)
        if scene is None:  # the config's map, or a random scene drawn from the env's generator
            scene = self.config.map if self.config.map is not None else random_map(self.np_random, self.config)
        self.scene = scene
        if self.config.obstacle_turnover > 0:
            self._turnover_start = turnover_stream(self.np_random, self._episodes).bit_generator.state
            self._episodes += 1
        self._build_world()
        self.steps = 0
        self.last_actions = None
        self.played = []
        self.trail = [tuple(float(v) for v in self.worlds.box_xy[0])]
        self.agents = list(self.possible_agents)
        w = self.worlds
        info = {"start_distance": float(self._seen.distance[0]), "start_box_xy": self.trail[0],
                "start_box_angle": float(w.box_angle[0])}
        return self._observations(self._seen.state[0]), {a: dict(info) for a in self.agents}

    def _build_world(self) -> None:
        """A new pymunk world of one box in `scene`, and what the robots observe of it."""
        self.worlds = Worlds(self.config, 1, max_obstacles=len(self.scene.obstacles))
        self.worlds.place(0, self.scene)
        self._turnover = None
        if self._turnover_start is not None:
            rng = np.random.Generator(np.random.PCG64())
            rng.bit_generator.state = self._turnover_start
            self._turnover = Turnover(self.config, 1, self.worlds.max_obstacles)
            self._turnover.start_round(self.worlds, 0, rng)
        self._seen = observe(self.worlds)

    def step(self, actions: dict[str, int]):
        """Every robot pushes for Δt; returns (observations, rewards, terminations,
        truncations, infos), each keyed by the agents that acted. With no live agent, ``step({})`` returns
        five empty dicts (PettingZoo's convention, which wrappers that keep stepping rely on)."""
        if not isinstance(actions, Mapping):
            raise TypeError(f"step({reprlib.repr(actions)}): actions must be a dict of one action per live agent, "
                            f"e.g. {{{', '.join(f'{a!r}: 0' for a in self.possible_agents)}}}")
        if not self.agents and not actions:
            return {}, {}, {}, {}, {}
        if not self.agents:
            raise RuntimeError("the episode has ended (or never started): call reset() before step()")
        a = joint_action(actions, self.agents, self.possible_agents)
        out = self._push(a)
        c, w = self.config, self.worlds
        r = float(out.reward[0])
        psi = float(out.psi[0])
        goal = bool(out.goal[0])
        self.steps += 1
        truncated = not goal and self.steps >= c.max_steps
        self.last_actions = a[0]
        self.played.append(self.last_actions)
        self.trail.append(tuple(float(v) for v in w.box_xy[0]))
        detected = not math.isnan(psi)  # ψ is NaN exactly when no obstacle reached into the detection circle
        terms = out.terms[0]
        info = {"distance": float(self._seen.distance[0]), "psi": psi if detected else 0.0,
                "obstacle_detected": detected, "r_distance": float(terms[0]), "r_rotation": float(terms[1]),
                "r_obstacle": float(terms[2]), "step": self.steps, "box_xy": self.trail[-1],
                "box_angle": float(w.box_angle[0]), "success": goal, "TimeLimit.truncated": truncated}
        agents = self.agents
        result = (self._observations(self._seen.state[0]), {ag: r for ag in agents}, {ag: goal for ag in agents},
                  {ag: truncated for ag in agents}, {ag: dict(info) for ag in agents})
        if goal or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return result

    def _push(self, a: np.ndarray):
        """One push of the robots' actions a (1, n) on the world; the next observation becomes `_seen`."""
        out = step(self.worlds, a, None, self._seen, self.config, self._turnover)
        self._seen = out.next
        return out

    def _observations(self, code) -> dict[str, Any]:
        """Each live agent's observation of state code `code` (`env_spaces.observations`)."""
        return observations(code, self.agents, self.observation_spaces, self.observation)

    def state(self) -> np.ndarray:
        """The global state, float32 in `state_space` (see the class docstring): box, goal, robots, obstacles."""
        if self.worlds is None:
            raise RuntimeError("no world yet: call reset() before state()")
        return global_state(self.config, self.worlds, self.last_actions, self._seen.hit[0], self.max_obstacles)

    def close(self) -> None:
        """Release the pymunk world and close the window, if any."""
        self.worlds = None
        self.agents = []
        if self._window:
            self._window.close()
        self._window = None

    def __getstate__(self) -> dict[str, Any]:
        """What a copy needs: everything but the pymunk world (C objects) and the window; see `__setstate__`."""
        state = {k: v for k, v in self.__dict__.items() if k not in ("worlds", "_seen", "_window", "_turnover")}
        state["live"] = self.worlds is not None
        if state["live"]:
            w = self.worlds
            state["pose"] = (w.box_xy.copy(), w.box_angle.copy())
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild the world from the scene and replay the episode's pushes: the copy is where the original was,
        to the bit, with the same contact and joint impulses for the next push (checked against the pose saved)."""
        live, pose = state.pop("live"), state.pop("pose", None)
        self.__dict__.update(state, worlds=None, _window=None, _turnover=None)
        if not live:
            return
        self._build_world()
        for a in self.played:
            self._push(a[None, :])
        w = self.worlds
        if not (np.array_equal(w.box_xy, pose[0]) and np.array_equal(w.box_angle, pose[1])):
            raise RuntimeError("this env copy did not replay to the pose it was saved at: it was pickled by another "
                               "version of boxpush or pymunk; copy it with the same versions")


def parallel_env(**kwargs) -> BoxPushingEnv:
    """The env as a PettingZoo `ParallelEnv` (PettingZoo's convention): ``BoxPushingEnv(**kwargs)``."""
    return BoxPushingEnv(**kwargs)


def raw_env(**kwargs):
    """The env as a PettingZoo `AECEnv`, unwrapped: robots act in turn, one parallel step per cycle."""
    return parallel_to_aec_wrapper(BoxPushingEnv(**kwargs))


def env(**kwargs):
    """The env as a PettingZoo `AECEnv` with PettingZoo's order check (what ``parallel_to_aec`` gives)."""
    return OrderEnforcingWrapper(raw_env(**kwargs))
