"""Configuration: every parameter of the paper (Sec. V) and every decision it leaves open.

`Config` is frozen and typed. Each field carries a one-line docstring that says what it
means here and where its value comes from ("paper" = Wang & de Silva 2006, Sec. V;
"decision" = this project's choice where the paper is silent, see ``DECISIONS.md``).
Invalid values are refused when the config is made, with a message that names the field,
the value and the allowed range. A learner's own parameters (`Config.params`) are its own:
`Config` keeps them and the learner registry checks them when the learner is made, so making
a config loads no learner, no engine, no numba and no pymunk (this module is on the lowest
floor of the package, with `checks`, `safeio`, `arguments` and `scene`: CONTRIBUTING.md, "The floors").

Most of this module is the one `Config` dataclass, whose every field carries its docstring
(what it means, where its value comes from); the documented ranges of its numbers and the
check of its fields when it is made are `boxpush.config_checks`' (`FLOAT_RANGES`,
`check_fields`, `check_seeds`, ...), all importable from here too.

`Map`, one fixed scene (box start, goal, obstacles), is `boxpush.scene`'s; the checks of a
number (`is_number`, `as_int`, ...) and `ConfigError` are `boxpush.checks`'; both are
importable from here too. The shipped maps load here (`load_map`, `fig6_map`): a map is
checked against a `Config`.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path

from .checks import ConfigError, as_int, is_int, is_number
from .config_checks import (
    FLOAT_RANGES,
    INT_RANGES,
    MAX_ARENA,
    MAX_MAP_BYTES,
    MAX_SEED,
    MAX_SEEDS,
    MAX_TEST_ROUNDS,
    MAX_TRAIN_OBSTACLES,
    NAME,
    PARAMETER,
    RESULTS_V1_PARAMS,
    check_fields,
    check_seeds,
)
from .safeio import InputError, load_json_file, short
from .scene import MAX_ANGLE, MAX_COORD, MAX_MAP_OBSTACLES, MAX_NAME, Map, box_circle_gap

__all__ = [  # what other modules import from here, the re-exported names of checks and scene included
    "BOOL_FIELDS", "DATA_DIR", "FIELD_NAMES", "FLOAT_RANGES", "INT_RANGES", "LATER_FIELDS", "MAX_ANGLE", "MAX_ARENA",
    "MAX_COORD", "MAX_MAP_BYTES", "MAX_MAP_OBSTACLES", "MAX_NAME", "MAX_SEED", "MAX_SEEDS", "MAX_TEST_ROUNDS",
    "MAX_TRAIN_OBSTACLES", "NAME", "RESULTS_V1_PARAMS", "Config", "ConfigError", "Map", "as_int", "box_circle_gap",
    "check_seeds", "fig6_map", "is_int", "is_number", "load_map", "map_names", "maps_dir",
]

def map_names() -> list[str]:
    """The names of the maps shipped with the package (``boxpush/data/maps/NAME.json``, package
    data read with `importlib.resources`, so they load from any install): ``load_map(NAME)``."""
    return sorted(p.name[: -len(".json")] for p in maps_dir().iterdir() if p.name.endswith(".json"))


def maps_dir():
    """The shipped maps' folder (package data, `importlib.resources`): ``maps_dir() / "fig6.json"``."""
    from importlib.resources import files

    return files("boxpush") / "data" / "maps"


def _is_map_name(spec: str | Path) -> bool:
    """Whether `spec` names a shipped map: a bare name (no folder, no .json) that is no file here."""
    return (isinstance(spec, str) and spec.replace("_", "").replace("-", "").isalnum()
            and not Path(spec).exists())


def load_map(path: str | Path, config: Config | None = None) -> Map:
    """Read a map and check it against `config` (default `Config()`).

    `path` is either the name of a map shipped with the package (`map_names`: ``"fig5"``,
    ``"fig6"``) or the path of a JSON file (e.g. one written with ``Map.to_dict``).
    """
    if _is_map_name(path):
        resource = maps_dir() / f"{path}.json"
        if not resource.is_file():
            raise ConfigError(f"{path!r}: no such map; the shipped maps are {', '.join(map_names())}, "
                              "or give the path of a JSON map file")
        path = str(resource)  # shipped, and read as any other map file: a damaged one is named
    path = Path(path)
    if not os.path.lexists(path):
        raise ConfigError(f"{path}: no such map file")
    try:
        data = load_json_file(path, "JSON map", MAX_MAP_BYTES)
    except InputError as e:
        raise ConfigError(str(e)) from None
    try:
        m = Map.from_dict(data)
        m.check(config or Config())
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
    return m


DATA_DIR = Path(__file__).resolve().parent.parent / "data"
"""The repository's ``data/`` folder (results cache, benchmarks); maps are package data."""


def fig6_map() -> Map:
    """The fixed 11-obstacle test map of Figs. 6-7, shipped as ``boxpush/data/maps/fig6.json``."""
    return load_map("fig6")


@dataclass(frozen=True)
class Config:
    """All parameters of the model. Defaults are the paper's values where it gives them."""

    # --- learning (paper, Sec. II, III, V) ---
    beta: float = 0.9
    """Discount rate β of the Q update (Sec. II/III; paper: 0.9)."""
    tau: float = 0.9
    """Initial Boltzmann temperature τ (Sec. V lists 0.9; Sec. II says 0.99; we follow Sec. V)."""
    tau_decay: float = 0.999
    """Per-step factor of the τ schedule, τ ← 0.999·τ (Sec. II)."""
    tau_min: float = 0.01
    """Decision: floor of τ. The paper has none; 0.9·0.999^t underflows (gap 2). At 0.01 the
    softmax over Q values of order 1 is nearly greedy but still breaks near-ties at random."""
    tau_reset_each_round: bool = True
    """Decision: τ restarts at `tau` at the start of every round. The paper initialises τ
    when the algorithm starts, and each round is a new run of it with the Q tables inherited
    (Sec. V). Without the restart τ reaches its floor within the first round, the policy
    freezes on whatever was tried first (standing still earns w2·0.1 + w3·1 > 0), and
    single-agent Q stops learning (docs/decisions.md has the measurement)."""
    epsilon: float = 0.8
    """Learning rate ε of the Q update (Sec. II/III; paper: 0.8)."""
    glie_c: float = 1.0
    """Team Q GLIE schedule: a robot explores with probability glie_c / n(s)^p, n(s) the
    visits to state s so far (Singh et al. 2000). Decision: the paper names GLIE with no
    schedule."""
    glie_exponent: float | None = None
    """The power p of the GLIE schedule; None means 1/n_robots. Decision: robots explore
    independently, so a given joint action is explored with probability ~ ε^n; only
    Σ ε^n = ∞ makes every joint action tried infinitely often (GLIE over joint actions),
    which c/n(s) (p = 1, the single-agent textbook choice) does not give for n ≥ 2."""

    # --- reward (paper, eqs. 2-5) ---
    c_d: float = 0.5
    """Coefficient of the distance reward, eq. (2) (paper: 0.5)."""
    w1: float = 0.7
    """Weight of R_distance in eq. (5) (paper: 0.7)."""
    w2: float = 0.05
    """Weight of R_rotation in eq. (5) (paper: 0.05)."""
    w3: float = 0.25
    """Weight of R_obstacle in eq. (5) (paper: 0.25)."""

    # --- physics (paper names c_f, c_t, l; their meaning here is a decision) ---
    c_f: float = 0.2
    """Coulomb coefficient of the box's sliding friction on the floor: the friction force is at
    most c_f·m·g (paper: 0.2; its meaning is a decision, paper gap "Physics")."""
    c_t: float = 0.02
    """Coefficient of the box's spin friction: the friction torque is at most c_t·m·g·r, r the
    half-diagonal of the box (paper: 0.02; meaning is a decision)."""
    l: float = 10.0  # noqa: E741 - the paper's name
    """Offset of the off-centre pushing points from the centre of a long face (paper: 10;
    meaning is a decision): a push there turns the box with torque l·push_force."""
    push_force: float = 10.0
    """Force of one robot's push (decision). With box_mass·gravity = 75, friction holds 15:
    one robot (10) cannot move the box, two (20) can."""
    box_mass: float = 7.5
    """Mass of the box (decision)."""
    gravity: float = 10.0
    """g, for the friction normal force m·g (decision; arena units per s²)."""
    dt: float = 1.0
    """Δt, the duration of one push = one step (decision; seconds of simulated time)."""

    # --- geometry (paper, Sec. V) ---
    arena_size: tuple[float, float] = (950.0, 700.0)
    """Arena width and height (paper: 950×700)."""
    box_size: tuple[float, float] = (120.0, 80.0)
    """Box length and width (paper: 120×80)."""
    robot_radius: float = 2.0
    """Robots are drawn as circles of this radius (paper: 2); they are contact points."""
    n_robots: int = 3
    """Number of robots (paper: 3)."""
    detection_radius: float = 150.0
    """Radius of the detection circle around the box centre (decision; paper silent; the
    2010 lab robots sensed 1.5 m): an obstacle counts when its disc reaches into the circle."""
    goal_tolerance: float = 40.0
    """The goal is reached when the box centre is this close to it (decision)."""

    # --- rounds (paper, Sec. V) ---
    max_steps: int = 5000
    """Maximum steps per round (paper: 5,000)."""
    rounds: int = 10000
    """Training rounds (paper: 10,000)."""
    sync_rounds: int = 100
    """Decision (engine): every this many rounds the batched worlds wait for each other and
    the pymunk Space is rebuilt; runs stop and resume only at these boundaries."""
    n_obstacles_train: tuple[int, int] = (0, 11)
    """Decision: each training round draws an obstacle count uniformly from this inclusive
    range (the paper re-draws obstacles each round without saying how many)."""
    obstacle_radius_train: tuple[float, float] = (20.0, 45.0)
    """Decision: each training obstacle's radius is drawn uniformly from this range."""
    min_start_goal_distance: float = 300.0
    """Decision: a random round's goal is at least this far from the box start."""

    # --- the fixed scene, if any ---
    map: Map | None = None
    """A fixed scene for every round (evaluation, Fig. 5); None draws a random scene each round."""

    algorithm: str = "single"
    """Learner of every robot, a name of `boxpush.learners.registry`: "single" (Sec. II, independent
    Q), "team" (Sec. III, Team Q) or a later or user-registered learner."""

    team_tie_break: str = "lowest"
    """Team Q: which of several greedy joint actions the robots play. "lowest" (decision, the
    paper's results): the lowest joint index, a fixed order every robot knows; "random": one
    drawn from a team stream spawned from the seed, the same for every robot of the team."""

    reward_offset: float = 0.0
    """A constant added to every step's R of eq. (5) (0: the paper's reward). The mechanism
    study's shifted reward R' (`boxpush.study.why.AT_REST_SHIFT`) sets it to -(w2·R_rotation
    at rest + w3·R_obstacle with nothing detected) = -0.255, so that a box at rest earns at
    most 0, never the +0.255 a step that makes standing still a positive-return policy.
    Added after results version 1 (`LATER_FIELDS`)."""

    team_exploration: str = "robot"
    """Team Q: who draws GLIE's exploration. "robot" (decision, the results of version 1): each
    robot explores with probability ε on its own draw (readings R1, R2 of docs/decisions.md,
    "Verdict rules, version 2"); "team": one draw of a team stream spawned from the seed
    decides for the whole team, which then plays a uniformly random joint action (reading R3,
    ε-greedy over joint actions, the most literal reading of a team policy). Added after
    results version 1 (`LATER_FIELDS`)."""

    obstacle_turnover: float = 0.0
    """The dynamic world's hazard λ per step (docs/decisions.md, "The dynamic world"): after
    each push each obstacle disappears with probability λ and a new one appears at once where
    `world.random_map` would draw one (`engine.dynamic`), so its mean lifetime is 1/λ steps.
    0 (decision, every result of versions 1 and 2): static obstacles. Added after results
    version 1 (`LATER_FIELDS`)."""

    q_init: float = 0.0
    """The start value of every Q-table entry of single-agent Q and Team Q (and the learners
    built on them), 0 (decision, every result of versions 1 and 2) or, for the mechanism
    study's optimism-matched control, Q₀ = 0.255/(1 - β) (`boxpush.study.why.optimistic_start`):
    the paper's R started where R' from zero tables starts, shifted by 0.255/(1 - β). A
    `Config` field, not a learner parameter, since it is one setting of two learners' shared
    Q-learning (a learner parameter belongs to one learner); a learner that keeps no such
    table refuses a value other than 0 (`learners.base.TabularLearner`). Added after results
    version 1 (`LATER_FIELDS`)."""

    params: tuple[tuple[str, object], ...] = ()
    """The learners' own parameters given to this config, as (name, value) pairs sorted by name:
    ``Config(params={"lenient_alpha": 0.1})``, a learner's ``Params`` instance, or the pairs.
    Each learner declares its parameters beside it (`learners.params.LearnerParams`, e.g.
    ``lenient_alpha`` of `learners.lenient_q.LenientParams`) and reads them as
    ``learner.params``. `Config` knows none of them and imports no learner: it keeps the values
    given (those of `RESULTS_V1_PARAMS` at their default dropped), and the registry checks them
    when the learner is made (`learners.registry.learner_params`: a value its learner refuses,
    or a parameter the config's learner does not read, is a `ConfigError`). `from_dict`,
    `replace`, ``train --set`` and the sweeps' overrides take them by name like any field, and
    `to_dict` lists them by name (keys as when they were fields of `Config`)."""

    def __post_init__(self) -> None:
        check_fields(self)
        object.__setattr__(self, "params", _learner_params(self.params))

    @property
    def farthest_start_goal(self) -> float:
        """The largest distance a random round's goal can have from its box start (`world.random_map`)."""
        w, h = self.arena_size
        span = self.box_radius + self.goal_tolerance
        return math.hypot(max(w - span, 0.0), max(h - span, 0.0))

    @property
    def glie_power(self) -> float:
        """The power p in ε = c / n(s)^p: `glie_exponent`, or 1/n_robots when it is None."""
        return 1.0 / self.n_robots if self.glie_exponent is None else float(self.glie_exponent)

    @property
    def box_radius(self) -> float:
        """Half the box diagonal: the radius of the circle that holds the box."""
        return math.hypot(*self.box_size) / 2

    @property
    def friction_force(self) -> float:
        """Largest sliding-friction force on the box, c_f·m·g."""
        return self.c_f * self.box_mass * self.gravity

    @property
    def friction_torque(self) -> float:
        """Largest spin-friction torque on the box, c_t·m·g·r."""
        return self.c_t * self.box_mass * self.gravity * self.box_radius

    def replace(self, **changes) -> Config:
        """A copy with some fields changed (validated again); a name that is no field is a
        learner parameter (``replace(lenient_alpha=0.1)``), checked when its learner is made."""
        given = {k: v for k, v in changes.items() if k not in FIELD_NAMES and k != "params"}
        own = {k: v for k, v in changes.items() if k not in given}
        if given:
            own["params"] = {**dict(_learner_params(own.get("params", self.params))), **given}
        return dataclasses.replace(self, **own)

    def to_dict(self) -> dict:
        """The config as plain JSON-ready data (the map included): every field, then every
        learner parameter by name (those of `RESULTS_V1_PARAMS` always, any later one as
        given; `learners.params`), without `LATER_FIELDS` at their defaults."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
             if f.name != "params" and not (f.name in LATER_FIELDS and getattr(self, f.name) == f.default)}
        d["map"] = self.map.to_dict() if self.map is not None else None
        given = dict(self.params)
        d |= {name: given.pop(name, default) for name, default in RESULTS_V1_PARAMS.items()}
        d |= given  # later ones: only when given, as LATER_FIELDS
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}

    @classmethod
    def from_dict(cls, d: dict) -> Config:
        """Rebuild a config from `to_dict` data; a name that is no field is a learner parameter
        (checked when its learner is made, `learners.registry.check_config`)."""
        if not isinstance(d, dict):
            raise ConfigError(f"a config must be a JSON object of Config fields, got {short(d)}")
        learner = set(d) - FIELD_NAMES
        kw = {k: v for k, v in d.items() if k not in learner}  # pairs (arena_size...) may be lists: made tuples
        if kw.get("map") is not None:
            kw["map"] = Map.from_dict(kw["map"])
        return cls(**kw, params={k: d[k] for k in learner})


LATER_FIELDS = ("team_exploration", "reward_offset", "obstacle_turnover", "q_init")
"""Fields added after results version 1: `Config.to_dict` (and so every cache key and saved
config) lists one only when it differs from its default, so each result computed before the
field existed keeps its key and stays valid (its default reproduces that result)."""

FIELD_NAMES = frozenset(f.name for f in dataclasses.fields(Config)) - {"params"}
"""The names of `Config`'s own fields (learner parameters aside)."""

def _learner_params(given) -> tuple[tuple[str, object], ...]:
    """Learner parameters (a mapping, a ``Params`` instance or (name, value) pairs) as sorted
    (name, value) pairs, lists made tuples, without those of `RESULTS_V1_PARAMS` at their
    default (of its type too: `to_dict` lists those always, and 1 and 1.0 differ in JSON)."""
    if hasattr(type(given), "names") and dataclasses.is_dataclass(given):  # a learner's Params instance
        given = {full: getattr(given, short) for full, short in type(given).names().items()}
    try:
        pairs = dict(given.items() if isinstance(given, dict) else given)
    except (TypeError, ValueError):
        raise ConfigError(f"Config.params = {short(given)} is invalid: must map learner parameter names "
                          "to values") from None
    pairs = {k: tuple(v) if isinstance(v, list) else v for k, v in pairs.items()}
    for k, v in pairs.items():
        if not isinstance(k, str) or not PARAMETER.fullmatch(k) or k in FIELD_NAMES:
            raise ConfigError(f"unknown Config field {short(k)}: a learner's parameter is named after its "
                              "learner, LEARNER_NAME (e.g. 'lenient_alpha'), and is not a field")
        try:
            hash(v)  # a Config is hashable (a cache's dict key)
        except TypeError:
            raise ConfigError(f"Config.{k} = {short(v)} is invalid: must be a number, a string, a boolean, "
                              "null or a list of them") from None

    def default(k, v) -> bool:
        return k in RESULTS_V1_PARAMS and v == RESULTS_V1_PARAMS[k] and type(v) is type(RESULTS_V1_PARAMS[k])

    return tuple(sorted((k, v) for k, v in pairs.items() if not default(k, v)))


BOOL_FIELDS = tuple(f.name for f in dataclasses.fields(Config) if f.type == "bool")
"""The yes/no fields of `Config`: only True or False are taken (not "no", None, 0 or 2)."""


