"""The robots' actions (Sec. IV): where each of the six pushes a face of the box, and
the force and torque it puts on the box.

Action a_k of a robot is a push of `Config.push_force` along the inward normal of a face at
a fixed contact point (`ACTION_LAYOUT`); the sum of the pushes is applied to the box as a
force at its centre and a torque, which is what ``apply_force_at_local_point`` would do
(`push_wrench` and `rotate` are the formulas; `kernels.push_forces` computes them in the
step). `world` re-exports these names, where they were first defined.
"""

from __future__ import annotations

import numpy as np

from ..config import Config

N_ACTIONS = 6

# One row per action a1..a6. Contact point in the box frame = (kL·L + kl·l, kW·W) with L, W
# half the box length and width and l the paper's l; push direction (dx, dy), box frame.
# With these six, two robots translate the box both ways along both axes (a1+a1, a2+a2,
# a3+a4, a5+a6) and turn it both ways (a3+a6 counter-clockwise, a4+a5 clockwise).
ACTION_LAYOUT = np.array(
    [
        # kL  kl  kW   dx  dy
        [-1, 0, 0, +1, 0],  # a1: centre of the rear short face, pushes forward (+x)
        [+1, 0, 0, -1, 0],  # a2: centre of the front short face, pushes back (-x)
        [0, +1, -1, 0, +1],  # a3: lower long face, l right of centre, pushes +y (turns CCW)
        [0, -1, -1, 0, +1],  # a4: lower long face, l left of centre, pushes +y (turns CW)
        [0, +1, +1, 0, -1],  # a5: upper long face, l right of centre, pushes -y (turns CW)
        [0, -1, +1, 0, -1],  # a6: upper long face, l left of centre, pushes -y (turns CCW)
    ],
    dtype=float,
)
ACTION_NAMES = tuple(f"a{k + 1}" for k in range(N_ACTIONS))


def action_geometry(config: Config) -> tuple[np.ndarray, np.ndarray]:
    """Contact points (6, 2) and unit push directions (6, 2) of the actions, box frame."""
    half_l, half_w = config.box_size[0] / 2, config.box_size[1] / 2
    k = ACTION_LAYOUT
    points = np.stack([k[:, 0] * half_l + k[:, 1] * config.l, k[:, 2] * half_w], axis=1)
    return points, k[:, 3:5].copy()


def action_wrenches(config: Config) -> tuple[np.ndarray, np.ndarray]:
    """Force (6, 2) and torque (6,) about the box centre of each action's push, box frame."""
    points, dirs = action_geometry(config)
    f = dirs * config.push_force
    return f, points[:, 0] * f[:, 1] - points[:, 1] * f[:, 0]


def push_wrench(actions, config: Config, wrenches=None) -> tuple[np.ndarray, np.ndarray]:
    """Net force (B, 2) and torque (B,) in the box frame of the robots' actions (B, n)."""
    f, t = action_wrenches(config) if wrenches is None else wrenches
    return f[actions].sum(axis=1), t[actions].sum(axis=1)


def rotate(v, angle) -> np.ndarray:
    """Rotate 2-vectors v (B, 2) by angles (B,)."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.empty_like(v, dtype=float)
    out[:, 0] = c * v[:, 0] - s * v[:, 1]
    out[:, 1] = s * v[:, 0] + c * v[:, 1]
    return out
