"""Compiled kernels (numba) of one training step: the same maths as the array functions of
`state`, `reward`, `world` and `learners`, fused into a few loops over the batch.

Why: at the batch sizes a study uses (10 seeds per job) a step of the array code is about
a hundred small numpy calls, ~170 µs of fixed cost against ~15 µs of pymunk. Each kernel
here replaces one stage of the step (act, push forces, observe-and-reward, learn) with one
call. The array functions stay the reference: they carry the paper's equations, serve the
PettingZoo environment, and `tests/test_kernels.py` checks every kernel against them.

Every kernel writes into arrays the caller owns and draws nothing at random: the uniforms
come from `learners.RobotStreams`, so the seeding is the array code's.

Size (~450 lines): one kernel per stage of the step, each a short function; they are compiled
and cached together (`jitcache`), and `fused` inlines them into one loop, so splitting the
module would split the cache and the one place that states the compiled step.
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
def push_forces(actions, active, box_angle, wrench_force, wrench_torque, force, torque):
    """Net push of each world's robots, as `world.push_wrench` then `world.rotate`.

    actions (B, n); wrench_force (6, 2) and wrench_torque (6,) per action in the box frame.
    Writes the world-frame force (B, 2) and the torque (B,); zero where a world rests.
    """
    for b in range(actions.shape[0]):
        fx = fy = t = 0.0
        if active[b]:
            for i in range(actions.shape[1]):
                k = actions[b, i]
                fx += wrench_force[k, 0]
                fy += wrench_force[k, 1]
                t += wrench_torque[k]
        c, s = math.cos(box_angle[b]), math.sin(box_angle[b])
        force[b, 0] = c * fx - s * fy
        force[b, 1] = s * fx + c * fy
        torque[b] = t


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
def single_act(rows, base, s, tau, u, active, out):
    """Boltzmann draw of every robot (Sec. II), as `learners.boltzmann_probabilities` then
    `learners.sample_categorical`. rows (R, m) flat table view; base (B, n) row offsets.
    A resting world (not `active`) plays action 0, which nothing executes."""
    m = rows.shape[1]
    z, p, cdf = np.empty(m), np.empty(m), np.empty(m)
    for b in range(base.shape[0]):
        if not active[b]:
            out[b, :] = 0
            continue
        for i in range(base.shape[1]):
            row = base[b, i] + s[b]
            z_max = -math.inf
            for k in range(m):
                z[k] = rows[row, k] / tau[b]
                z_max = max(z_max, z[k])
            total = 0.0
            for k in range(m):
                d = z[k] - z_max
                # exp(0) is 1 and exp(d) rounds to 0 below -745.2: exactly what exp returns, for
                # a greedy entry (every entry of an unvisited row) and at a low τ without the call
                p[k] = 1.0 if d == 0.0 else (0.0 if d < -746.0 else math.exp(d))
                total += p[k]
            out[b, i] = draw_from_weights(p, total, cdf, u[b, i])


@_jit
def draw_from_weights(p, total, cdf, u):
    """The index drawn by the uniform u from weights p (m,) summing to `total`, as
    `learners.sample_categorical`: the count of cumulative shares u·cdf[-1] reaches, capped
    at m - 1; `cdf` (m,) is scratch. Single-agent Q's and SQKF's Boltzmann draws."""
    m = p.shape[0]
    cdf[0] = p[0] / total
    for k in range(1, m):
        cdf[k] = cdf[k - 1] + p[k] / total
    threshold = u * cdf[m - 1]
    count = 0
    for k in range(m):
        count += threshold >= cdf[k]
    return min(count, m - 1)


WIDE = 16
"""Rows at least this wide (Team Q's 6^n joint actions) are scanned by `_wide_max`."""


@_jit
def _wide_max(rows, row):
    """max_a rows[row, a] of a wide row in four interleaved chains of selects, which the CPU
    runs side by side (one chain of comparisons waits on each: ~2.7 ns a column at 216
    columns, against ~0.7 here).

    Exactly what the scan in column order returns: the maximum is the same value in any
    order and NaN is skipped both ways; the one thing order can change, the sign of a zero
    maximum where +0 and -0 both occur, is settled by returning the first entry equal to it
    (the scan keeps the first of equal values)."""
    m = rows.shape[1]
    a0 = a1 = a2 = a3 = -math.inf
    j = 0
    while j + 4 <= m:
        x0, x1, x2, x3 = rows[row, j], rows[row, j + 1], rows[row, j + 2], rows[row, j + 3]
        a0 = x0 if x0 > a0 else a0
        a1 = x1 if x1 > a1 else a1
        a2 = x2 if x2 > a2 else a2
        a3 = x3 if x3 > a3 else a3
        j += 4
    while j < m:
        x0 = rows[row, j]
        a0 = x0 if x0 > a0 else a0
        j += 1
    a0 = a1 if a1 > a0 else a0
    a2 = a3 if a3 > a2 else a2
    best = a2 if a2 > a0 else a0
    if best == 0.0:  # +0 or -0: the scan keeps the first zero it meets
        for k in range(m):
            if rows[row, k] == 0.0:
                return rows[row, k]
    return best


@_jit
def row_max(rows, row):
    """max_a rows[row, a], as a scan in column order returns it (-inf for no column)."""
    if rows.shape[1] >= WIDE:
        return _wide_max(rows, row)
    best = -math.inf
    for j in range(rows.shape[1]):
        best = max(best, rows[row, j])
    return best


@_jit
def td_target(rows, nxt, r, terminal, beta):
    """The bootstrapped target of every Q update here, r + β·max_a Q(s', a) (Secs. II-III),
    with no bootstrap at a terminal step (the goal): the one place the learners compute it."""
    return r + (0.0 if terminal else beta * row_max(rows, nxt))


@_jit
def q_learn(rows, base, s, cols, r, s2, terminal, active, epsilon, beta):
    """The Q update of Secs. II-III on every table row (b, k) of state s and column cols[b, k],
    as `learners.q_update`: no bootstrap at a terminal step, nothing where a world rests."""
    for b in range(base.shape[0]):
        if not active[b]:
            continue
        for k in range(base.shape[1]):
            row, nxt = base[b, k] + s[b], base[b, k] + s2[b]
            target = td_target(rows, nxt, r[b], terminal[b], beta)
            col = cols[b, k]
            rows[row, col] = (1.0 - epsilon) * rows[row, col] + epsilon * target


@_jit
def team_act(rows, base, visits, vbase, s, active, u, glie_c, glie_power, n_actions, tie_u, team_u, out):
    """Team Q's move (Sec. III): count the visit, then each robot plays its digit of the
    greedy joint action or, with prob. c / n(s)^p, explores.

    rows (R, 6^n) flat table view; base (B, copies); with one copy every robot reads it,
    otherwise robot i reads copy i. visits flat (B·S,), vbase (B,) offsets. Ties go to the
    lowest index where tie_u[b] < 0, else to the k-th maximal entry, k = INT(tie_u[b]·count).
    Where team_u[b] < 0 each robot draws its own exploration (u[b, i] < ε, reading R1/R2 of
    docs/decisions.md); else the team explores together when team_u[b] < ε, every robot then
    playing the uniform action INT(6·u[b, i]) (reading R3: ε-greedy over joint actions).
    """
    n = out.shape[1]
    m_joint = rows.shape[1]
    shared = base.shape[1] == 1
    for b in range(base.shape[0]):
        if not active[b]:  # a resting world: nothing executes its move, and it counts no visit
            out[b, :] = 0
            continue
        v = vbase[b] + s[b]
        visits[v] += 1
        eps = glie_c / max(visits[v], 1) ** glie_power
        greedy = -1
        for i in range(n):
            if greedy < 0 or not shared:
                row = base[b, 0 if shared else i] + s[b]
                greedy, best = 0, rows[row, 0]
                for j in range(1, m_joint):
                    if rows[row, j] > best:
                        greedy, best = j, rows[row, j]
                if tie_u[b] >= 0.0:
                    count = 0
                    for j in range(m_joint):
                        count += rows[row, j] == best
                    pick = min(int(tie_u[b] * count), count - 1)
                    for j in range(m_joint):
                        if rows[row, j] == best:
                            if pick == 0:
                                greedy = j
                                break
                            pick -= 1
            digit = greedy
            for _ in range(n - 1 - i):
                digit //= n_actions
            digit %= n_actions
            if team_u[b] >= 0.0:  # one draw for the team
                if team_u[b] < eps:
                    out[b, i] = min(int(u[b, i] * n_actions), n_actions - 1)
                else:
                    out[b, i] = digit
            elif u[b, i] < eps:
                out[b, i] = min(int(u[b, i] / eps * n_actions), n_actions - 1)
            else:
                out[b, i] = digit


@_jit
def joint_columns(actions, n_actions, copies, out):
    """Joint action index of each world (robot 0 the most significant digit), repeated for
    every table copy: out (B, copies), as `learners.joint_index`."""
    for b in range(actions.shape[0]):
        idx = 0
        for i in range(actions.shape[1]):
            idx = idx * n_actions + actions[b, i]
        for k in range(copies):
            out[b, k] = idx


@_jit
def decay_tau(tau, active, decay, floor):
    """τ ← max(decay·τ, τ_min) in every active world (Sec. II), in place."""
    for b in range(tau.shape[0]):
        if active[b]:
            tau[b] = max(tau[b] * decay, floor)


@_jit
def actions_in_range(actions, n_actions):
    """Whether every entry of actions (B, n) is in 0..n_actions-1 (`learners.checked_actions`)."""
    for b in range(actions.shape[0]):
        for i in range(actions.shape[1]):
            if not 0 <= actions[b, i] < n_actions:
                return False
    return True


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
