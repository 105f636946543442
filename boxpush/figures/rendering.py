"""Pictures of the box-pushing world as files: single frames (PNG) and animated rounds (GIF).

A frame is drawn by `boxpush.engine.drawing.draw_frame` (the env draws with it too, which is why
it lives on the engine's floor); its names are re-exported here for the figures and the notebooks.
Pillow is imported inside the functions that need it. Files are written atomically: to a
temporary file in the target directory, then moved onto the name with `os.replace`.
"""

# the drawing names the figures, the notebooks and the tests import from here are re-exported
# ruff: noqa: F401
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..config import Config, Map, fig6_map
from ..engine.drawing import FIGURE_INCHES, RENDER_FPS, SECTOR_FILL, box_corners, draw_frame, occupied_sectors
from ..engine.world import ACTION_NAMES
from ..io.archives import write_atomically

MAX_FRAMES = 1000
"""Most frames `render_round` may draw: they are held in memory until the GIF is written
(0.75 MB each at 72 dpi, so 0.75 GB at most); a round that could need more is refused up front."""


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
    ``SeedSequence([seed, id, 0])`` (the team's id of `evaluation.team_stream_ids`), and
    they go on learning unless ``learn=False``. The round runs in the engine itself
    (`rounds.run_rounds`, one `step.step` per push), and each frame shows the robots'
    actual pushes and the obstacles as they are then (in the dynamic world,
    `Config.obstacle_turnover` > 0, they come and go).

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
    from ..evaluation import team_stream_ids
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
    keys = [[seed, team_stream_ids(tables, [team])[0], 0]]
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
            start.update(pose=(tuple(worlds.box_xy[0]), float(worlds.box_angle[0]), tuple(worlds.goal_xy[0]),
                               worlds.obstacles[0].copy()),
                         trail=[(float(worlds.box_xy[0, 0]), float(worlds.box_xy[0, 1]))])
            trail.extend(start["trail"])
            return
        if start:  # the first frame: the robots where they make their first pushes, at step 0
            first = " ".join(ACTION_NAMES[k] for k in actions[0])
            frames.append(draw_frame(config, *start.pop("pose"), actions[0].copy(),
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
                                 tuple(worlds.goal_xy[0]), worlds.obstacles[0].copy(), actions[0].copy(),
                                 np.array(trail),
                                 title=f"{label}: {text}", dpi=dpi))

    log, _ = run_rounds(config, learner, keys, streams[0], 1, fixed_map=scene, learn=learn, on_step=draw)
    save_gif(frames, path, fps=RENDER_FPS)
    row = log.iloc[0]
    return {"steps": int(row.steps), "success": bool(row.success), "return": float(row["return"]),
            "final_distance": float(row.final_distance), "frames": len(frames), "path": str(path)}
