"""Pictures of the box-pushing world: single frames (PNG) and animated rounds (GIF).

A frame shows the arena, the obstacles, the goal with its tolerance circle, the box and
its trail, the robots at their contact points with their pushes, and the detection circle
with its 8 sectors, the occupied ones shaded. Which sectors are occupied is computed by
`state.obstacle_geometry` and `state.sector_bits`, the code that makes the robots' state,
so the picture shows what the robots observe.

Robots are contact points in the model (`Config.robot_radius` = 2, too small to see); they
are drawn with radius `ROBOT_DRAW_RADIUS`, and the legend says so.

matplotlib (its object API on an Agg canvas, never pyplot, so no display and no global
state) and Pillow are imported inside the functions that need them. Files are written
atomically: to a temporary file in the target directory, then moved onto the name with `os.replace`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..config import Config, Map, fig6_map
from ..engine.state import N_SECTORS, decode_state, obstacle_geometry, sector_bits
from ..engine.world import ACTION_NAMES, action_geometry
from ..io.archives import write_atomically

ROBOT_DRAW_RADIUS = 9.0  # arena units: drawn size of a robot (the model's robots are points)
PUSH_ARROW_LENGTH = 30.0  # arena units: length of the arrow that shows a push
FIGURE_INCHES = (7.6, 6.4)  # width, height: arena (950x700) plus a strip for the legend
ROBOT_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e")
SECTOR_FILL = "#ffbf00"  # occupied sectors of the detection circle
RENDER_FPS = 10  # frames per second of an animated round (the env's metadata says the same)
MAX_FRAMES = 1000
"""Most frames `render_round` may draw: they are held in memory until the GIF is written
(0.75 MB each at 72 dpi, so 0.75 GB at most); a round that could need more is refused up front."""


def box_corners(config: Config, box_xy, box_angle) -> np.ndarray:
    """Corners (4, 2) of the box at pose (box_xy, box_angle), counter-clockwise from rear-right."""
    hx, hy = config.box_size[0] / 2, config.box_size[1] / 2
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return _to_world(local, box_xy, box_angle)


def _to_world(local, box_xy, box_angle) -> np.ndarray:
    c, s = np.cos(box_angle), np.sin(box_angle)
    rot = np.array([[c, -s], [s, c]])
    return np.asarray(local, dtype=float) @ rot.T + np.asarray(box_xy, dtype=float)


def occupied_sectors(config: Config, box_xy, box_angle, obstacles) -> tuple[list[int], np.ndarray]:
    """Sectors of the detection circle that hold an obstacle, and which obstacles are detected.

    Computed by `state.obstacle_geometry` and `state.sector_bits`, as the state code is.
    Returns (sorted sector indices, hit (N,) bool).
    """
    obs = np.asarray(obstacles, dtype=float).reshape(1, -1, 3)
    xy = np.asarray(box_xy, dtype=float).reshape(1, 2)
    hit, directions = obstacle_geometry(xy, obs, config.detection_radius)
    bits = int(sector_bits(hit, directions, np.array([float(box_angle)]))[0])
    return decode_state(bits)[0], hit[0]


def robot_poses(config: Config, box_xy, box_angle, actions) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where to draw each robot: drawn centre (n, 2), contact point (n, 2), push direction (n, 2).

    A robot's disc touches the box at its action's contact point, on the outside of the face.
    Robots that chose the same action are stacked outwards so each stays visible.
    """
    points, dirs = action_geometry(config)
    actions = np.asarray(actions, dtype=np.int64)
    contact = _to_world(points[actions], box_xy, box_angle)
    d = _to_world(dirs[actions], (0.0, 0.0), box_angle)
    rank = np.array([np.sum(actions[:i] == actions[i]) for i in range(len(actions))])
    centre = contact - d * (ROBOT_DRAW_RADIUS * (1 + 2 * rank))[:, None]
    return centre, contact, d


def draw_frame(
    config: Config,
    box_xy,
    box_angle: float,
    goal_xy,
    obstacles,
    actions=None,
    trail=None,
    title: str | None = None,
    *,
    dpi: int = 100,
) -> np.ndarray:
    """Draw one moment of a round; returns an RGB image (H, W, 3) uint8.

    Parameters
    ----------
    config : Config
        Geometry: arena, box size, detection radius, goal tolerance, l.
    box_xy, box_angle : pair of float, float
        Box centre (arena units) and heading (radians, counter-clockwise from +x).
    goal_xy : pair of float
        The goal.
    obstacles : sequence of (x, y, radius)
        The obstacles (NaN rows are ignored).
    actions : sequence of int, optional
        Each robot's action (0..5 = a1..a6); robots are drawn at their contact points with
        an arrow for the push. None draws no robots (e.g. before the first step).
    trail : array (T, 2), optional
        Box centres so far, drawn as a line.
    title : str, optional
        Text above the arena.
    dpi : int
        Resolution; the figure is `FIGURE_INCHES` (760x640 pixels at the default 100).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, FancyArrow, Polygon, Wedge

    w, h = config.arena_size
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
    obstacles = obstacles[~np.isnan(obstacles).any(axis=1)]
    box_angle = float(box_angle)
    fig = Figure(figsize=FIGURE_INCHES, dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.03, 0.12, 0.94, 0.83))
    ax.set_xlim(-10, w + 10)
    ax.set_ylim(-10, h + 10)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for side in ax.spines.values():
        side.set_visible(False)
    ax.add_patch(Polygon([(0, 0), (w, 0), (w, h), (0, h)], closed=True, facecolor="#fafafa",
                         edgecolor="black", linewidth=1.5))
    handles = []

    # detection circle: 8 sectors, measured from the box's long axis (state.py), occupied ones shaded
    sectors, hit = occupied_sectors(config, box_xy, box_angle, obstacles)
    r_det = config.detection_radius
    width = 360.0 / N_SECTORS
    base = np.degrees(box_angle)
    for k in range(N_SECTORS):
        occupied = k in sectors
        ax.add_patch(Wedge(box_xy, r_det, base + k * width, base + (k + 1) * width,
                           facecolor=SECTOR_FILL if occupied else "none", alpha=0.45 if occupied else 1.0,
                           edgecolor="#888888", linewidth=0.6, linestyle=":", zorder=1))
    handles.append(Wedge((0, 0), 1, 0, 45, facecolor=SECTOR_FILL, alpha=0.45, edgecolor="#888888",
                         label=f"occupied sector (detection r={r_det:g})"))

    for (x, y, r), seen in zip(obstacles, hit):
        ax.add_patch(Circle((x, y), r, facecolor="#7f7f7f", edgecolor="#b35900" if seen else "#404040",
                            linewidth=2.0 if seen else 0.8, zorder=2))
    handles.append(Circle((0, 0), 1, facecolor="#7f7f7f", edgecolor="#404040", label="obstacle"))

    ax.add_patch(Circle(goal_xy, config.goal_tolerance, facecolor="#2ca02c", alpha=0.15, edgecolor="#2ca02c",
                        linestyle="--", zorder=2))
    ax.plot([goal_xy[0]], [goal_xy[1]], marker="*", markersize=14, color="#2ca02c", zorder=3)
    handles.append(Line2D([], [], marker="*", markersize=10, color="#2ca02c", linestyle="none",
                          label=f"goal (tolerance r={config.goal_tolerance:g})"))

    if trail is not None and len(trail) > 1:
        t = np.asarray(trail, dtype=float)
        ax.plot(t[:, 0], t[:, 1], color="#1f3b73", linewidth=1.2, alpha=0.8, zorder=3)
        handles.append(Line2D([], [], color="#1f3b73", label="box path"))

    corners = box_corners(config, box_xy, box_angle)
    ax.add_patch(Polygon(corners, closed=True, facecolor="#c8a165", edgecolor="#5a3d1a", linewidth=1.5, zorder=4))
    ax.plot(corners[1:3, 0], corners[1:3, 1], color="#5a3d1a", linewidth=4, zorder=5)  # front face (+x)
    handles.append(Polygon([(0, 0)], facecolor="#c8a165", edgecolor="#5a3d1a", label="box (thick edge: front)"))

    if actions is not None:
        actions = np.asarray(actions, dtype=np.int64).reshape(-1)
        centre, contact, d = robot_poses(config, box_xy, box_angle, actions)
        for i, a in enumerate(actions):
            colour = ROBOT_COLOURS[i % len(ROBOT_COLOURS)]
            ax.add_patch(Circle(centre[i], ROBOT_DRAW_RADIUS, facecolor=colour, edgecolor="black",
                                linewidth=0.6, zorder=6))
            tail = contact[i] - d[i] * PUSH_ARROW_LENGTH * 0.2
            ax.add_patch(FancyArrow(*tail, *(d[i] * PUSH_ARROW_LENGTH), width=2.5, head_width=9,
                                    head_length=9, length_includes_head=True, color=colour, zorder=7))
            handles.append(Line2D([], [], marker="o", markersize=7, color=colour, markeredgecolor="black",
                                  linestyle="none", label=f"robot_{i}: {ACTION_NAMES[a]}"))
        handles.append(Line2D([], [], linestyle="none",
                              label=f"robots drawn r={ROBOT_DRAW_RADIUS:g} (model r={config.robot_radius:g})"))
    if title:
        fig.suptitle(title, fontsize=10, y=0.985)
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=7.5, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def save_png(frame: np.ndarray, path) -> Path:
    """Write an RGB frame (H, W, 3) uint8 to `path` as PNG, atomically; returns the path."""
    from PIL import Image

    image = Image.fromarray(np.asarray(frame, dtype=np.uint8), mode="RGB")
    return write_atomically(path, lambda tmp: image.save(tmp, format="PNG", optimize=True))


def save_gif(frames, path, fps: float = 10.0) -> Path:
    """Write RGB frames as an animated GIF that loops, `fps` frames per second, atomically."""
    from PIL import Image

    images = [Image.fromarray(np.asarray(f, dtype=np.uint8), mode="RGB") for f in frames]
    if not images:
        raise ValueError("save_gif needs at least one frame")
    duration = int(round(1000.0 / fps))
    return write_atomically(path, lambda tmp: images[0].save(
        tmp, format="GIF", save_all=True, append_images=images[1:], duration=duration, loop=0, optimize=False))


def render_round(
    tables,
    scene: Map | None = None,
    config: Config | None = None,
    path="round.gif",
    seed: int = 0,
    every: int = 10,
    max_steps: int | None = None,
    learn: bool = True,
    *,
    team: int = 0,
    dpi: int = 72,
    exploration: str = "train",
    on_step: Callable[[int], None] | None = None,
) -> dict:
    """Run one test round of a team on `scene` and write it as an animated GIF.

    The round is test round 0 of `evaluation.evaluate` with the same `seed`: the robots start
    from team `team`'s tables and exploration state, their random streams come from
    ``SeedSequence([seed, team, 0])``, and they go on learning unless ``learn=False``. The
    round runs in the engine itself (`training.run_rounds`, one `step.step` per push), and
    each frame shows the robots' actual pushes.

    Parameters
    ----------
    tables : training.Tables
        Learned (or `Tables.zeros`) tables.
    scene : Map, optional
        The scene (default: the 11-obstacle map of Fig. 6a, `fig6_map`).
    config : Config, optional
        Default ``tables.config``; its algorithm is taken from the tables.
    path : str or Path
        Where the GIF goes (written atomically).
    seed : int
        Seed of the robots' random streams (the ``seed`` of `evaluate`).
    every : int
        Draw every this many steps; the first and the last frame are always drawn. At most
        `MAX_FRAMES` frames: ``max_steps // every + 2`` must not exceed it.
    max_steps : int, optional
        Step limit of the round (default ``config.max_steps``).
    learn : bool
        Whether the robots update their tables while they push.
    team : int
        Which team of `tables` pushes.
    dpi : int
        Resolution of the frames (72 gives 547x460 pixels).
    exploration : str
        The learner's test-time mode, as in `evaluation.evaluate`.
    on_step : callable, optional
        Called with the number of steps done after every step (a progress bar's hook).

    Returns
    -------
    dict
        ``steps``, ``success``, ``return``, ``final_distance``, ``frames`` (number drawn) and
        ``path`` (of the GIF).
    """
    from ..training import make_learner, run_rounds, seed_streams

    if not isinstance(every, int) or every < 1:
        raise ValueError(f"every = {every!r} is invalid: must be an integer >= 1")
    config = (config or tables.config).replace(algorithm=tables.algo, map=None)
    if max_steps is not None:
        config = config.replace(max_steps=max_steps)
    scene = scene if scene is not None else fig6_map()
    scene.check(config)
    frames_max = config.max_steps // every + 2  # step 0, every every-th step, the last
    if frames_max > MAX_FRAMES:
        raise ValueError(f"every = {every} with max_steps = {config.max_steps} may draw {frames_max:,} frames, "
                         f"more than the {MAX_FRAMES:,} held in memory at most (rendering.MAX_FRAMES); use every >= "
                         f"{-(-config.max_steps // (MAX_FRAMES - 2)):,} or fewer steps")
    from ..safeio import InputError, check_memory

    width, height = FIGURE_INCHES
    try:
        check_memory(frames_max * round(width * dpi) * round(height * dpi) * 3, f"{frames_max:,} frames at {dpi} dpi")
    except InputError as e:
        raise ValueError(str(e)) from None
    if not 0 <= team < len(tables):
        raise ValueError(f"team = {team} is invalid: the tables hold teams 0..{len(tables) - 1}")
    keys = [[seed, team, 0]]
    streams = seed_streams(keys, config)
    learner = make_learner(config, 1, streams, tables, teams=np.array([team]), exploration=exploration)
    label = getattr(learner, "label", "") or tables.algo
    frames: list[np.ndarray] = []
    trail: list[tuple[float, float]] = []

    start: dict = {}

    def draw(worlds, actions, steps, ended) -> None:
        """Keep the box path; draw the first frame, every `every`-th and the last."""
        n = int(steps[0])
        if actions is None:  # before the first push: keep the pose, draw it with the first pushes
            start.update(pose=(tuple(worlds.box_xy[0]), float(worlds.box_angle[0]), tuple(worlds.goal_xy[0])),
                         trail=[(float(worlds.box_xy[0, 0]), float(worlds.box_xy[0, 1]))])
            trail.extend(start["trail"])
            return
        if start:  # the first frame: the robots where they make their first pushes, at step 0
            first = " ".join(ACTION_NAMES[k] for k in actions[0])
            frames.append(draw_frame(config, *start.pop("pose"), scene.obstacles, actions[0].copy(),
                                     np.array(start.pop("trail")),
                                     title=f"{label}: {scene.name} - step 0 - first pushes {first}", dpi=dpi))
        trail.append((float(worlds.box_xy[0, 0]), float(worlds.box_xy[0, 1])))
        if on_step is not None:
            on_step(n)
        if n % every and not ended[0]:
            return
        text = f"{scene.name} - step {n} - actions " + " ".join(ACTION_NAMES[k] for k in actions[0])
        if ended[0]:
            reached = worlds.goal_distance()[0] <= config.goal_tolerance
            text += " - goal reached" if reached else " - step limit"
        frames.append(draw_frame(config, tuple(worlds.box_xy[0]), float(worlds.box_angle[0]),
                                 tuple(worlds.goal_xy[0]), scene.obstacles, actions[0].copy(), np.array(trail),
                                 title=f"{label}: {text}", dpi=dpi))

    log, _ = run_rounds(config, learner, keys, streams[0], 1, fixed_map=scene, learn=learn, on_step=draw)
    save_gif(frames, path, fps=RENDER_FPS)
    row = log.iloc[0]
    return {"steps": int(row.steps), "success": bool(row.success), "return": float(row["return"]),
            "final_distance": float(row.final_distance), "frames": len(frames), "path": str(path)}
