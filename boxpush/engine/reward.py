"""The common-payoff reward of Sec. IV-C, eqs. (2)-(5).

Every term is a pure function over arrays (any shape, broadcast). Every robot receives the
whole R (paper gap 5: "the same reward"). Angles are in radians.

Decision (paper gap 8): ψ is the angle between the net pushing force and the direction from
the box centre to the detected obstacle closest *in angle* to that force, so ψ ∈ [0, π]
and R_obstacle ∈ [-0.45, 1.05]. When no obstacle is detected ψ is absent (NaN in arrays,
None in `reward`) and R_obstacle = 1.0. When the net force is zero ψ = π/2.
"""

from __future__ import annotations

import numpy as np

from ..config import Config


def r_distance(dist_old, dist_new, c_d):
    """Eq. (2): R_distance = (Dist_old - Dist_new)·c_d."""
    return (np.asarray(dist_old) - np.asarray(dist_new)) * c_d


def r_rotation(angle_old, angle_new):
    """Eq. (3): R_rotation = cos(α2 - α1) - 0.9 (positive only for abs(Δα) < 25.84°)."""
    return np.cos(np.asarray(angle_new) - np.asarray(angle_old)) - 0.9


def r_obstacle(psi):
    """Eq. (4): 1.0 if no obstacle (ψ NaN), else 1.5·(sin(ψ/2) - 0.3)."""
    psi = np.asarray(psi, dtype=float)
    return np.where(np.isnan(psi), 1.0, 1.5 * (np.sin(psi / 2) - 0.3))


def total_reward(r_dist, r_rot, r_obs, w1, w2, w3):
    """Eq. (5): R = w1·R_distance + w2·R_rotation + w3·R_obstacle."""
    return w1 * r_dist + w2 * r_rot + w3 * r_obs


def rewards(dist_old, dist_new, angle_old, angle_new, psi, config: Config) -> np.ndarray:
    """Eqs. (2)-(5) for a batch; `psi` NaN where no obstacle is detected; plus
    `Config.reward_offset` (0 for the paper's reward)."""
    r = total_reward(
        r_distance(dist_old, dist_new, config.c_d),
        r_rotation(angle_old, angle_new),
        r_obstacle(psi),
        config.w1, config.w2, config.w3,
    )
    return r + config.reward_offset if config.reward_offset != 0.0 else r


def reward(dist_old, dist_new, angle_old, angle_new, psi, config: Config | None = None) -> float:
    """Eq. (5) for one step; ``psi=None`` when no obstacle is detected."""
    config = config or Config()
    return float(rewards(dist_old, dist_new, angle_old, angle_new, np.nan if psi is None else psi, config))


def obstacle_angle(force_xy, directions, hit) -> np.ndarray:
    """ψ of eq. (4) for a batch: the angle between the net force and the detected obstacle
    direction nearest to it in angle.

    force_xy (B, 2) world frame; directions (B, N) world-frame angles from the box centre to
    the obstacles and hit (B, N) bool, both from `state.obstacle_geometry`. Returns (B,) in
    [0, π]; NaN where nothing is detected; π/2 where the net force is zero.
    """
    f_ang = np.arctan2(force_xy[:, 1], force_xy[:, 0])
    diff = np.abs(np.mod(directions - f_ang[:, None] + np.pi, 2 * np.pi) - np.pi)
    psi = np.where(hit, diff, np.inf).min(axis=1, initial=np.inf)
    psi = np.where((force_xy[:, 0] == 0) & (force_xy[:, 1] == 0), np.pi / 2, psi)
    return np.where(hit.any(axis=1), psi, np.nan)
