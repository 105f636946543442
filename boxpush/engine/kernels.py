"""Compiled kernels (numba) of the world's part of one step: the same maths as the array
functions of `state`, `reward` and `world`, fused into a few loops over the batch.

Why: at the batch sizes a study uses (10 seeds per job) a step of the array code is about
a hundred small numpy calls, ~170 µs of fixed cost against ~15 µs of pymunk. Each kernel
here replaces one stage of the world's step (push forces, observe-and-reward, tally, the
contact count) with one call. The array functions stay the reference: they carry the
paper's equations, serve the PettingZoo environment, and `tests/engine/test_kernels.py` checks
every kernel against them. The learning rules (act and learn) are the learners' own:
their kernels live beside their equations in `boxpush.learners`.

Every kernel writes into arrays the caller owns and draws nothing at random; `fused` calls
them from its one loop.
"""

from __future__ import annotations

import math

import numpy as np

from .jitcache import njit as _jit

TWO_PI = 2.0 * math.pi
SECTOR_WIDTH = TWO_PI / 8  # Fig. 3: eight equal sectors
GOAL_BIN_DEG = 360.0 / 32  # eq. (1): INT(θ / (360/32))
RAD_TO_DEG = 180.0 / math.pi



EDGE = 1e-6
"""Half-width of the band around a circle's edge where `_within` asks hypot (arena units):
squared distances carry rounding errors of ~1e-13 units at arena scale, so outside the band
the squared test and hypot always agree."""


@_jit
def _within(dx, dy, r, limit):
    """``math.hypot(dx, dy) - r <= limit``: the detection test of `state.obstacle_geometry`
    (limit the detection radius) and the contact test of `_touches` (limit the tolerance).

    Decided by the squared distance away from the edge, where it cannot differ, and by the
    expression itself within `EDGE` of the edge (glibc's hypot is ~40 ns, called for every
    obstacle slot every step). False for NaN (an unused obstacle slot), as the comparison is.
    """
    d2 = dx * dx + dy * dy
    far = limit + r + EDGE
    if not d2 <= far * far:  # also NaN
        return False
    near = limit + r - EDGE
    if near > 0.0 and d2 <= near * near:
        return True
    return math.hypot(dx, dy) - r <= limit


@_jit
def mod_two_pi(v):
    """``v % TWO_PI`` (Python's float modulo, as numba compiles it), without the fmod call
    for v in (-TWO_PI, 2·TWO_PI), where every angle difference of a step falls.

    Exact, not approximate: there fmod(v, TWO_PI) is v itself (abs(v) < TWO_PI) or v - TWO_PI
    (TWO_PI <= v < 2·TWO_PI: the subtraction is exact by Sterbenz's lemma), and Python's
    modulo then adds TWO_PI to a negative remainder and gives +0.0 for a zero one, as
    here. Anything else (NaN, infinities, far angles) takes the modulo itself.
    `numba_fmod` was 1.6% of single-agent Q's training samples (issue 24)."""
    if 0.0 < v < TWO_PI:
        return v
    if -TWO_PI < v < 0.0:
        return v + TWO_PI
    if TWO_PI <= v < 2.0 * TWO_PI:
        return v - TWO_PI
    return v % TWO_PI


@_jit
def observe(box_xy, box_angle, goal_xy, obstacles, radius, slot, code, hit, directions):
    """State code (Figs. 2-3, eq. 1) and obstacle geometry of every world, in place.

    As `state.obstacle_geometry` + `state.sector_bits` | `state.goal_bits`:
    code (B,) int64, hit (B, N) bool, directions (B, N) world-frame angles of the detected
    obstacles (0 where an obstacle is not detected: nothing reads it there). Returns the
    number of worlds whose pose or goal is not finite: their code is set to 0 (a valid row)
    so no table is ever indexed out of bounds, and the caller stops the run. A world
    retired from the Space (slot[b] < 0, `world.Worlds.retire`) observes nothing: code 0,
    no detection (no one acts on it again).

    Why `_within` and atan2 only where detected: hypot and atan2 of every obstacle slot were
    ~0.9 µs of a world-step at 11 obstacles, more than a third of a test round's world-step.
    """
    bad = 0
    for b in range(box_xy.shape[0]):
        if slot[b] < 0:
            code[b] = 0
            for j in range(obstacles.shape[1]):
                hit[b, j] = False
                directions[b, j] = 0.0
            continue
        bx, by, ang = box_xy[b, 0], box_xy[b, 1], box_angle[b]
        bits = 0
        for j in range(obstacles.shape[1]):
            dx = obstacles[b, j, 0] - bx
            dy = obstacles[b, j, 1] - by
            h = _within(dx, dy, obstacles[b, j, 2], radius)
            hit[b, j] = h
            directions[b, j] = 0.0
            if h:
                directions[b, j] = math.atan2(dy, dx)
                phi = mod_two_pi(directions[b, j] - ang)
                bits |= 1 << (5 + min(int(phi / SECTOR_WIDTH), 7))
        theta = mod_two_pi(math.atan2(goal_xy[b, 1] - by, goal_xy[b, 0] - bx) - ang)
        if math.isfinite(theta) and math.isfinite(bx) and math.isfinite(by):
            code[b] = bits | min(int(theta * RAD_TO_DEG / GOAL_BIN_DEG), 31)
        else:
            code[b] = 0
            bad += 1
    return bad


@_jit
def goal_distance(box_xy, goal_xy, out):
    """Distance from each box centre to its goal, in place (B,)."""
    for b in range(box_xy.shape[0]):
        out[b] = math.hypot(goal_xy[b, 0] - box_xy[b, 0], goal_xy[b, 1] - box_xy[b, 1])


@_jit
def _push_force(actions, active, b, c, s, wrench_force, wrench_torque, force, torque):
    """World b's row of `push_forces`, its box's cos and sin given (c, s)."""
    fx = fy = t = 0.0
    if active[b]:
        for i in range(actions.shape[1]):
            k = actions[b, i]
            fx += wrench_force[k, 0]
            fy += wrench_force[k, 1]
            t += wrench_torque[k]
    force[b, 0] = c * fx - s * fy
    force[b, 1] = s * fx + c * fy
    torque[b] = t


@_jit
def push_forces(actions, active, box_angle, wrench_force, wrench_torque, force, torque):
    """Net push of each world's robots, as `world.push_wrench` then `world.rotate`.

    actions (B, n); wrench_force (6, 2) and wrench_torque (6,) per action in the box frame.
    Writes the world-frame force (B, 2) and the torque (B,); zero where a world rests.
    """
    for b in range(actions.shape[0]):
        _push_force(actions, active, b, math.cos(box_angle[b]), math.sin(box_angle[b]), wrench_force,
                    wrench_torque, force, torque)


@_jit
def rotated_push_forces(actions, active, rotation, wrench_force, wrench_torque, force, torque):
    """`push_forces` with each box's cos and sin of its angle given, rotation (B, 2): those
    Chipmunk holds (`chipmunk.rotations`), the same bits, not computed a second time."""
    for b in range(actions.shape[0]):
        _push_force(actions, active, b, rotation[b, 0], rotation[b, 1], wrench_force, wrench_torque, force, torque)


@_jit
def psi_and_reward(force, directions, hit, dist_old, dist_new, angle_old, angle_new,
                   c_d, w1, w2, w3, offset, out, psi_out, terms):
    """Eqs. (2)-(5) of every world with ψ from the obstacles detected before the push, in place.

    As `reward.obstacle_angle` then `reward.rewards`: ψ is the angle from the net force to
    the nearest detected obstacle direction (π/2 for a zero force); no detection, R_obstacle 1.
    Writes R (B,) into out, ψ (B,) into psi_out (NaN where nothing is detected) and the three
    terms R_distance, R_rotation, R_obstacle into terms (B, 3). `offset` (`Config.reward_offset`)
    is added to R when it is not 0 (so the paper's R keeps its bits, -0.0 included).
    """
    for b in range(force.shape[0]):
        fx, fy = force[b, 0], force[b, 1]
        seen = False
        for j in range(hit.shape[1]):
            seen = seen or hit[b, j]
        psi = math.inf
        if seen and fx == 0.0 and fy == 0.0:
            psi = math.pi / 2
        elif seen:  # the force's direction only where some obstacle is detected: atan2 is dear
            f_ang = math.atan2(fy, fx)
            for j in range(hit.shape[1]):
                if hit[b, j]:
                    d = abs(mod_two_pi(directions[b, j] - f_ang + math.pi) - math.pi)
                    psi = min(psi, d)
        r_obs = 1.5 * (math.sin(psi / 2) - 0.3) if seen else 1.0  # eq. (4)
        r_dist = (dist_old[b] - dist_new[b]) * c_d  # eq. (2)
        r_rot = math.cos(angle_new[b] - angle_old[b]) - 0.9  # eq. (3)
        out[b] = w1 * r_dist + w2 * r_rot + w3 * r_obs  # eq. (5)
        if offset != 0.0:
            out[b] += offset
        psi_out[b] = psi if seen else math.nan
        terms[b, 0] = r_dist
        terms[b, 1] = r_rot
        terms[b, 2] = r_obs


@_jit
def tally(active, goal, r, steps, ret, max_steps, ended):
    """Count the step and its reward in every active world; mark the rounds that end
    (goal reached or step limit). Returns how many ended."""
    count = 0
    for b in range(active.shape[0]):
        e = False
        if active[b]:
            steps[b] += 1
            ret[b] += r[b]
            e = goal[b] or steps[b] >= max_steps
        ended[b] = e
        count += e
    return count


def observe_worlds(worlds, hit, directions) -> np.ndarray:
    """`observe` on a `world.Worlds`: the state codes (B,), filling its obstacle geometry
    into hit (B, M) and directions (B, M). The one observation of the engine and the env."""
    code = np.empty(worlds.n, np.int64)
    if observe(worlds.box_xy, worlds.box_angle, worlds.goal_xy, worlds.obstacles, worlds.config.detection_radius,
               worlds.slots, code, hit, directions):
        raise_not_finite(worlds.box_xy, worlds.box_angle, worlds.goal_xy)
    return code


@_jit
def _touches(box_xy, box_angle, obstacles, b, half_l, half_w, tolerance):
    """Whether box b touches an obstacle: the gap between the rotated box and some obstacle
    disc (as `config.box_circle_gap`) is at most `tolerance`. NaN rows (unused obstacle
    slots) never touch. An obstacle whose centre is over a unit farther than the box's
    half-diagonal + r + tolerance cannot touch, so only the others take the exact test
    (and the box's cosine and sine are computed only for them)."""
    corner = half_l + half_w  # ≥ the half-diagonal
    rotated = False
    c = s = 0.0
    for j in range(obstacles.shape[1]):
        dx = obstacles[b, j, 0] - box_xy[b, 0]
        dy = obstacles[b, j, 1] - box_xy[b, 1]
        reach = corner + obstacles[b, j, 2] + tolerance + 1.0
        if not dx * dx + dy * dy <= reach * reach:  # far, or a NaN row
            continue
        if not rotated:
            c, s, rotated = math.cos(box_angle[b]), math.sin(box_angle[b]), True
        lx, ly = c * dx + s * dy, -s * dx + c * dy  # obstacle centre in the box frame
        qx, qy = min(max(lx, -half_l), half_l), min(max(ly, -half_w), half_w)
        if _within(lx - qx, ly - qy, obstacles[b, j, 2], tolerance):
            return True
    return False


@_jit
def box_contacts(box_xy, box_angle, obstacles, half_l, half_w, tolerance, out):
    """Whether each box touches an obstacle (`_touches`), in place (B,) bool."""
    for b in range(box_xy.shape[0]):
        out[b] = _touches(box_xy, box_angle, obstacles, b, half_l, half_w, tolerance)


@_jit
def count_contacts(box_xy, box_angle, obstacles, half_l, half_w, tolerance, steps, count):
    """count[b] += 1 where world b's round is under way (steps[b] > 0: a resting world has
    steps 0) and its box touches an obstacle (`_touches`): the per-step tally of
    `evaluation.ContactCounter` in one call instead of five numpy ones (~40 µs a step at
    50 worlds, more than a sixth of a Team Q test unit)."""
    for b in range(box_xy.shape[0]):
        if steps[b] > 0 and _touches(box_xy, box_angle, obstacles, b, half_l, half_w, tolerance):
            count[b] += 1


class SimulationError(ValueError):
    """The simulation left the finite numbers (a pose became NaN or infinite): the run stops."""


def raise_not_finite(box_xy, box_angle, goal_xy) -> None:
    """Stop with a `SimulationError` naming the first world whose pose is not finite."""
    ok = np.isfinite(box_xy).all(axis=1) & np.isfinite(box_angle) & np.isfinite(goal_xy).all(axis=1)
    k = int(np.flatnonzero(~ok)[0]) if (~ok).any() else 0
    raise SimulationError(
        f"world {k}: the box pose became non-finite (x, y = {box_xy[k, 0]:g}, {box_xy[k, 1]:g}, angle "
        f"{box_angle[k]:g}); the physics constants (push_force, box_mass, gravity, dt) drive it out of range, "
        "so the run stops (its last checkpoint is kept)")
