"""One moment of a box-pushing world as a picture: the frame the env renders and the figures reuse.

A frame shows the arena, the obstacles, the goal with its tolerance circle, the box and
its trail, the robots at their contact points with their pushes, and the detection circle
with its 8 sectors, the occupied ones shaded. Which sectors are occupied is computed by
`state.obstacle_geometry` and `state.sector_bits`, the code that makes the robots' state,
so the picture shows what the robots observe.

Robots are contact points in the model (`Config.robot_radius` = 2, too small to see); they
are drawn with radius `ROBOT_DRAW_RADIUS`, and the legend says so.

Why here, on the engine's floor: the PettingZoo env (`boxpush.env`) draws its frames with
`draw_frame`, and the env must not load the figure modules (pandas, scipy, the studies);
`boxpush.figures.rendering` writes these frames to PNG and GIF files and animates rounds.
matplotlib is imported inside `draw_frame` (its object API on an Agg canvas, never pyplot,
so no display and no global state); `Window`, the env's "human" window, imports pyplot when it opens.
"""

from __future__ import annotations

import os
import sys
import warnings

import numpy as np

from ..config import Config
from .state import N_SECTORS, decode_state, obstacle_geometry, sector_bits
from .world import ACTION_NAMES, action_geometry

ROBOT_DRAW_RADIUS = 9.0  # arena units: drawn size of a robot (the model's robots are points)
PUSH_ARROW_LENGTH = 30.0  # arena units: length of the arrow that shows a push
FIGURE_INCHES = (7.6, 6.4)  # width, height: arena (950x700) plus a strip for the legend
ROBOT_COLOURS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e")
SECTOR_FILL = "#ffbf00"  # occupied sectors of the detection circle
RENDER_FPS = 10  # frames per second of an animated round (the env's metadata says the same)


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


class Window:
    """The window of the env's ``render_mode="human"``: a matplotlib figure whose image each frame replaces.

    pyplot (its GUI backends, global state) is imported only here, when a window opens.
    """

    def __init__(self, figure, image) -> None:
        self.figure, self.image = figure, image

    @classmethod
    def open(cls) -> Window | bool:
        """A new window, or False (after one warning line) where no display or no GUI backend is available."""
        headless = sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                             or os.environ.get("WAYLAND_DISPLAY"))
        if not headless:
            import matplotlib.pyplot as plt

            backend = plt.get_backend().lower()
            if backend not in ("agg", "pdf", "ps", "svg", "pgf", "cairo", "template") and "inline" not in backend:
                figure = plt.figure("boxpush", figsize=FIGURE_INCHES)
                axes = figure.add_axes((0, 0, 1, 1))
                axes.set_axis_off()
                return cls(figure, axes.imshow(np.zeros((2, 2, 3), dtype=np.uint8)))
        warnings.warn("render_mode='human': no display here (no DISPLAY, or a non-GUI matplotlib backend), so no "
                      "window opens; use render_mode='rgb_array' for frames", stacklevel=3)
        return False

    def show(self, frame: np.ndarray) -> None:
        """Show `frame` and let the GUI draw it, pausing one frame period (`RENDER_FPS`)."""
        import matplotlib.pyplot as plt

        self.image.set_data(frame)
        self.image.set_extent((0, frame.shape[1], frame.shape[0], 0))
        plt.pause(1.0 / RENDER_FPS)

    def close(self) -> None:
        """Close the window."""
        import matplotlib.pyplot as plt

        plt.close(self.figure)
