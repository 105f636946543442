"""The rendering half of the PettingZoo env (`boxpush.env.BoxPushingEnv`): its frame, caption and window.

Rendering lives apart from the dynamics (Gymnasium's habit): `Rendering` is a base class of
`BoxPushingEnv` that reads the episode the env keeps (its config, world, scene, last actions
and trail) and draws it with `boxpush.engine.drawing` (matplotlib, loaded when a frame is
first drawn); the env class docstring's ``render_mode`` is its specification.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from .engine.drawing import Window, draw_frame
from .engine.world import ACTION_NAMES

__all__ = ["Rendering"]


class Rendering:
    """`BoxPushingEnv`'s `render`, `frame_data` and `caption`, on the attributes the env keeps of its episode
    (``config``, ``worlds``, ``scene``, ``steps``, ``agents``, ``last_actions``, ``trail``, ``render_mode``, and
    its own ``_seen``, ``_turnover`` and ``_window``: this class is a part of the env's, not a user of it)."""

    def frame_data(self) -> dict[str, Any]:
        """The scene as `drawing.draw_frame` takes it: pose, goal, obstacles, last actions, trail."""
        if self.worlds is None:
            raise RuntimeError("nothing to draw yet: call reset() first")
        w = self.worlds
        return {"box_xy": tuple(w.box_xy[0]), "box_angle": float(w.box_angle[0]), "goal_xy": tuple(w.goal_xy[0]),
                "obstacles": self.scene.obstacles if self._turnover is None else w.obstacles[0].copy(),
                "actions": self.last_actions, "trail": np.array(self.trail)}

    def render(self) -> np.ndarray | None:
        """An (H, W, 3) uint8 frame in ``"rgb_array"`` mode; in ``"human"`` mode the frame goes to a window and
        None is returned; without a render_mode, None with a warning."""
        if self.render_mode is None:
            warnings.warn("render() called without a render_mode; make the env with render_mode='rgb_array' "
                          "or 'human'", stacklevel=2)
            return None
        if self.render_mode == "human":
            if self._window is None:
                self._window = Window.open()
            if self._window:
                self._window.show(draw_frame(self.config, **self.frame_data(), title=self.caption()))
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
