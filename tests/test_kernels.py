"""Tests of boxpush.engine.kernels: each compiled kernel agrees with the array functions it replaces."""

import math

import numpy as np
import pytest
from numba import njit

from boxpush import Config
from boxpush.engine import kernels
from boxpush.engine.reward import obstacle_angle, r_distance, r_obstacle, r_rotation, rewards
from boxpush.engine.state import goal_bits, obstacle_geometry, sector_bits
from boxpush.engine.world import action_wrenches, push_wrench, rotate
from boxpush.learners import (
    boltzmann_probabilities,
    glie_epsilon,
    joint_actions,
    joint_index,
    q_update,
    sample_categorical,
)

B, M = 64, 11


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def scenes(rng):
    box = rng.uniform(100, 800, (B, 2))
    angle = rng.uniform(-10, 10, B)  # any real angle, not only [0, 2π)
    goal = rng.uniform(0, 900, (B, 2))
    obstacles = np.column_stack([rng.uniform(0, 950, (B * M, 2)), rng.uniform(20, 60, B * M)]).reshape(B, M, 3)
    obstacles[rng.random((B, M)) < 0.3] = np.nan  # padding rows
    return box, angle, goal, obstacles


def test_observe_gives_the_state_code_and_geometry_of_the_array_functions(rng):
    """State code (Figs. 2-3, eq. 1), detections and directions equal the `state` functions'."""
    box, angle, goal, obstacles = scenes(rng)
    code, hit, directions = np.empty(B, np.int64), np.empty((B, M), bool), np.empty((B, M))
    kernels.observe(box, angle, goal, obstacles, 150.0, np.arange(B), code, hit, directions)
    ref_hit, ref_dir = obstacle_geometry(box, obstacles, 150.0)
    ref_code = sector_bits(ref_hit, ref_dir, angle) | goal_bits(box, angle, goal)
    assert ref_hit.any() and not ref_hit.all()
    np.testing.assert_array_equal(hit, ref_hit)
    np.testing.assert_allclose(directions[hit], ref_dir[hit], rtol=1e-15, atol=0)
    assert (directions[~hit] == 0).all()  # not computed where nothing is detected
    np.testing.assert_array_equal(code, ref_code)
    slot = np.where(np.arange(B) % 4 == 0, -1, np.arange(B))  # retired worlds observe nothing
    kernels.observe(box, angle, goal, obstacles, 150.0, slot, code, hit, directions)
    gone = slot < 0
    np.testing.assert_array_equal(code[~gone], ref_code[~gone])
    np.testing.assert_array_equal(hit[~gone], ref_hit[~gone])
    assert (code[gone] == 0).all() and not hit[gone].any() and (directions[gone] == 0).all()


def test_observe_decides_detections_at_the_edge_of_the_circle_as_the_array_functions():
    """Obstacles within a few ulps of the detection circle, and about a unit off it, are
    detected exactly where `state.obstacle_geometry` detects them (the squared-distance
    shortcut of `observe` never decides one)."""
    radius, n = 150.0, 400
    rng = np.random.default_rng(7)
    r = rng.uniform(5, 60, n)
    edge = radius + r + rng.choice([-1e-9, -1e-13, 0.0, 1e-13, 1e-9, 0.999999, 1.0, 1.000001], n)
    phi = rng.uniform(0, 2 * np.pi, n)
    box = rng.uniform(0, 900, (n, 2))
    obstacles = np.stack([box[:, 0] + edge * np.cos(phi), box[:, 1] + edge * np.sin(phi), r], axis=1)[:, None]
    code, hit, directions = np.empty(n, np.int64), np.empty((n, 1), bool), np.empty((n, 1))
    kernels.observe(box, np.zeros(n), box + 1.0, obstacles, radius, np.arange(n), code, hit, directions)
    ref_hit, _ = obstacle_geometry(box, obstacles, radius)
    assert ref_hit.any() and not ref_hit.all()
    np.testing.assert_array_equal(hit, ref_hit)


def test_goal_distance_is_the_euclidean_distance(rng):
    """Distance box centre to goal, as np.hypot."""
    box, _, goal, _ = scenes(rng)
    out = np.empty(B)
    kernels.goal_distance(box, goal, out)
    np.testing.assert_allclose(out, np.hypot(*(goal - box).T), rtol=1e-15)


def test_push_forces_are_the_rotated_wrench_and_zero_where_a_world_rests(rng):
    """World-frame force and torque equal push_wrench + rotate; resting worlds get nothing."""
    c = Config()
    actions = rng.integers(0, 6, (B, 3))
    active = rng.random(B) < 0.8
    angle = rng.uniform(-4, 4, B)
    f, t = action_wrenches(c)
    force, torque = np.empty((B, 2)), np.empty(B)
    kernels.push_forces(actions, active, angle, f, t, force, torque)
    ref_f, ref_t = push_wrench(actions, c)
    ref_f = rotate(ref_f, angle)
    ref_f[~active], ref_t[~active] = 0.0, 0.0
    np.testing.assert_allclose(force, ref_f, rtol=1e-13, atol=1e-12)
    np.testing.assert_array_equal(torque, ref_t)


def test_psi_and_reward_equal_eqs_2_to_5_of_the_array_functions(rng):
    """R of eq. (5), ψ and the three terms, with ψ from the pre-push detections; zero force and
    no detection included."""
    c = Config()
    box, angle, goal, obstacles = scenes(rng)
    hit, directions = obstacle_geometry(box, obstacles, 150.0)
    hit[:5] = False  # no obstacle detected: R_obstacle = 1
    force = rng.normal(0, 10, (B, 2))
    force[5:8] = 0.0  # no net push: ψ = π/2
    d_old, d_new = rng.uniform(0, 900, B), rng.uniform(0, 900, B)
    a_new = angle + rng.normal(0, 0.3, B)
    out, psi, terms = np.empty(B), np.empty(B), np.empty((B, 3))
    kernels.psi_and_reward(force, directions, hit, d_old, d_new, angle, a_new, c.c_d, c.w1, c.w2, c.w3, 0.0, out,
                           psi, terms)
    ref_psi = obstacle_angle(force, directions, hit)
    ref = rewards(d_old, d_new, angle, a_new, ref_psi, c)
    np.testing.assert_allclose(out, ref, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(psi, ref_psi, rtol=1e-13, atol=1e-13)  # NaN where nothing is detected
    np.testing.assert_allclose(terms, np.stack([r_distance(d_old, d_new, c.c_d), r_rotation(angle, a_new),
                                                r_obstacle(ref_psi)], axis=1), rtol=1e-13, atol=1e-13)


def test_single_act_draws_what_the_boltzmann_policy_draws(rng):
    """Each robot's action is the inverse-CDF draw of its Boltzmann probabilities at its state."""
    n, S = 3, 40
    q = rng.normal(0, 3, (B, n, S, 6))
    s = rng.integers(0, S, B)
    tau = rng.uniform(0.05, 2.0, B)
    u = rng.random((B, n))
    rows = q.reshape(-1, 6)
    base = (np.arange(B)[:, None] * n + np.arange(n)) * S
    out = np.empty((B, n), np.int64)
    kernels.single_act(rows, base, s, tau, u, np.ones(B, bool), out)
    q_s = q[np.arange(B), :, s]
    ref = sample_categorical(boltzmann_probabilities(q_s, tau[:, None]), u)
    np.testing.assert_array_equal(out, ref)
    active = np.arange(B) % 3 > 0
    kernels.single_act(rows, base, s, tau, u, active, out)  # resting worlds play 0, the others as before
    np.testing.assert_array_equal(out[active], ref[active])
    assert (out[~active] == 0).all()


def test_single_act_draws_the_same_with_ties_and_at_a_low_temperature(rng):
    """Rows with tied maxima, all-zero rows and a τ low enough that exp underflows (the
    kernel's two shortcuts around exp) draw what the Boltzmann policy draws."""
    n, S = 3, 40
    q = rng.integers(-3, 4, (B, n, S, 6)).astype(float)  # many ties
    q[:, :, : S // 4] = 0.0  # unvisited rows
    s = rng.integers(0, S, B)
    tau = rng.choice([1e-3, 0.01, 0.5], B)  # 1e-3: every gap of 1 underflows
    u = rng.random((B, n))
    out = np.empty((B, n), np.int64)
    kernels.single_act(q.reshape(-1, 6), (np.arange(B)[:, None] * n + np.arange(n)) * S, s, tau, u,
                       np.ones(B, bool), out)
    ref = sample_categorical(boltzmann_probabilities(q[np.arange(B), :, s], tau[:, None]), u)
    np.testing.assert_array_equal(out, ref)


@pytest.mark.parametrize("width", [6, 16, 19, 216])
def test_row_max_is_the_column_order_scan_bit_for_bit(width):
    """row_max returns, to the bit, what max() over the row in column order returns: with
    ties, +0 and -0 in either order, NaN and -inf entries (the wide rows take four chains)."""
    rng = np.random.default_rng(width)
    rows = rng.integers(-2, 3, (400, width)).astype(float)
    zeros = rng.random((400, width)) < 0.3
    rows[zeros] = np.where(rng.random(zeros.sum()) < 0.5, 0.0, -0.0)
    rows[100:200] = np.minimum(rows[100:200], 0.0)  # maxima of ±0
    rows[rng.random((400, width)) < 0.05] = np.nan
    rows[rng.random((400, width)) < 0.05] = -np.inf
    rows[200] = -np.inf
    rows[201] = np.nan
    for r in range(len(rows)):
        ref = -np.inf
        for x in rows[r]:
            ref = max(ref, x)
        got = kernels.row_max(rows, r)
        assert np.float64(got).tobytes() == np.float64(ref).tobytes(), (r, got, ref)


def test_mod_two_pi_is_pythons_float_modulo_bit_for_bit(rng):
    """mod_two_pi(v) is v % 2π to the bit, compiled and as Python computes it: in and around
    each of its fast ranges, at their edges (±0, ±2π, 4π and their neighbours), far angles,
    infinities and NaN."""
    two_pi = kernels.TWO_PI
    edges = [0.0, -0.0, two_pi, -two_pi, 2 * two_pi, -2 * two_pi, math.pi, -math.pi, 3 * math.pi, 1e-300, -1e-300]
    values = list(edges) + [np.nextafter(e, d) for e in edges for d in (-np.inf, np.inf)]
    values += list(rng.uniform(-5 * two_pi, 5 * two_pi, 20000)) + list(rng.uniform(-1e-6, 1e-6, 2000))
    values += list(rng.normal(0, 1e6, 200)) + [math.inf, -math.inf, math.nan, 1e300, -1e300]

    @njit
    def compiled_modulo(v):
        return v % kernels.TWO_PI

    for v in values:
        v = float(v)
        got = kernels.mod_two_pi(v)
        for ref in (v % two_pi, compiled_modulo(v)):
            assert np.float64(got).tobytes() == np.float64(ref).tobytes(), (v, got, ref)


def test_q_learn_applies_the_update_rule_only_where_worlds_are_active(rng):
    """Q(s,a) ← (1-ε)Q + ε(r + β max Q(s')), no bootstrap at the goal, resting worlds untouched."""
    n, S = 3, 8
    q = rng.normal(0, 1, (B, n, S, 6))
    ref = q.copy()
    s, s2 = rng.integers(0, S, B), rng.integers(0, S, B)
    a = rng.integers(0, 6, (B, n))
    r = rng.normal(0, 1, B)
    terminal, active = rng.random(B) < 0.2, rng.random(B) < 0.8
    base = (np.arange(B)[:, None] * n + np.arange(n)) * S
    kernels.q_learn(q.reshape(-1, 6), base, s, a, r, s2, terminal, active, 0.8, 0.9)
    for b in np.flatnonzero(active):
        for i in range(n):
            q_next = ref[b, i, s2[b]].max()
            ref[b, i, s[b], a[b, i]] = q_update(ref[b, i, s[b], a[b, i]], r[b], q_next, terminal[b], 0.8, 0.9)
    np.testing.assert_array_equal(q, ref)


@pytest.mark.parametrize("copies", [1, 3])
def test_team_act_plays_the_greedy_digit_or_explores_at_the_glie_rate(rng, copies):
    """Visits count up; each robot plays its digit of argmax Q(s,·) of its copy or explores below ε; resting: 0."""
    n, S, m = 3, 6, 6
    q = rng.normal(0, 1, (B, copies, S, m**n))
    q[:4] = 0.0  # all ties: the lowest joint index
    visits = rng.integers(0, 5, (B, S))
    ref_visits = visits.copy()
    s = rng.integers(0, S, B)
    active = rng.random(B) < 0.8
    u = rng.random((B, n))
    base = (np.arange(B)[:, None] * copies + np.arange(copies)) * S
    out = np.empty((B, n), np.int64)
    kernels.team_act(q.reshape(-1, m**n), base, visits.reshape(-1), np.arange(B) * S, s, active, u, 1.0, 1 / 3,
                     m, np.full(B, -1.0), np.full(B, -1.0), out)
    ref_visits[np.arange(B), s] += active
    np.testing.assert_array_equal(visits, ref_visits)
    eps = glie_epsilon(ref_visits[np.arange(B), s], 1.0, 1 / 3)[:, None]
    digits = joint_actions(q[np.arange(B), :, s].argmax(axis=-1), n, m)  # (B, copies, n)
    mine = digits[:, 0] if copies == 1 else digits[:, np.arange(n), np.arange(n)]
    explore = u < eps
    ref = np.where(explore, np.minimum((u / eps * m).astype(np.int64), m - 1), mine)
    assert explore.any() and not explore.all() and not active.all()
    np.testing.assert_array_equal(out[active], ref[active])
    assert (out[~active] == 0).all()


def test_team_act_with_a_team_draw_explores_as_one_team(rng):
    """With a team draw (reading R3) the whole team explores when it is below ε, each robot then
    playing INT(6·u_i); above it every robot plays its greedy digit."""
    n, S, m = 3, 6, 6
    q = rng.normal(0, 1, (B, 1, S, m**n))
    visits = rng.integers(0, 3, (B, S))
    s = rng.integers(0, S, B)
    active = np.ones(B, bool)
    u = rng.random((B, n))
    team_u = rng.random(B)
    out = np.empty((B, n), np.int64)
    eps = glie_epsilon(visits[np.arange(B), s] + 1, 1.0, 1.0)
    kernels.team_act(q.reshape(-1, m**n), np.arange(B)[:, None] * S, visits.reshape(-1), np.arange(B) * S, s,
                     active, u, 1.0, 1.0, m, np.full(B, -1.0), team_u, out)
    greedy = joint_actions(q[np.arange(B), 0, s].argmax(axis=-1), n, m)
    explore = team_u < eps
    assert explore.any() and not explore.all()
    ref = np.where(explore[:, None], np.minimum((u * m).astype(np.int64), m - 1), greedy)
    np.testing.assert_array_equal(out, ref)


def test_joint_columns_is_the_joint_index_for_every_copy(rng):
    """Robot 0 is the most significant digit; every copy gets the same column."""
    a = rng.integers(0, 6, (B, 3))
    out = np.empty((B, 2), np.int64)
    kernels.joint_columns(a, 6, 2, out)
    np.testing.assert_array_equal(out, np.repeat(joint_index(a)[:, None], 2, axis=1))


def test_decay_tau_multiplies_down_to_the_floor_in_active_worlds():
    """τ ← max(0.999·τ, τ_min) where active, unchanged elsewhere."""
    tau = np.array([0.9, 0.01001, 0.5])  # 0.01001 · 0.999 is below the floor
    kernels.decay_tau(tau, np.array([True, True, False]), 0.999, 0.01)
    assert tau.tolist() == [0.9 * 0.999, 0.01, 0.5]


def test_tally_counts_steps_and_returns_and_ends_rounds_at_goal_or_limit():
    """Active worlds add a step and the reward; a round ends at the goal or at max_steps."""
    active = np.array([True, True, True, False])
    goal = np.array([True, False, False, True])
    steps, ret, ended = np.array([3, 4, 9, 9]), np.zeros(4), np.zeros(4, bool)
    n = kernels.tally(active, goal, np.array([1.0, 2.0, 3.0, 4.0]), steps, ret, 10, ended)
    assert n == 2 and ended.tolist() == [True, False, True, False]
    assert steps.tolist() == [4, 5, 10, 9] and ret.tolist() == [1.0, 2.0, 3.0, 0.0]


def test_constants_are_the_papers_bins():
    """Eight 45° sectors (Fig. 3) and 32 goal bins of 11.25° (eq. 1)."""
    assert kernels.SECTOR_WIDTH == pytest.approx(math.pi / 4) and kernels.GOAL_BIN_DEG == 11.25


def test_box_contacts_matches_box_circle_gap():
    """box_contacts flags exactly the boxes whose config.box_circle_gap to some disc is <= tolerance."""
    from boxpush.config import box_circle_gap

    rng = np.random.default_rng(7)
    b, m = 200, 3
    xy = rng.uniform(0, 300, (b, 2))
    ang = rng.uniform(0, 2 * np.pi, b)
    obs = np.concatenate([rng.uniform(0, 300, (b, m, 2)), rng.uniform(5, 40, (b, m, 1))], axis=2)
    obs[::4, 2] = np.nan  # unused slots never touch
    out = np.empty(b, bool)
    kernels.box_contacts(xy, ang, obs, 60.0, 40.0, 0.5, out)
    ref = [any(np.isfinite(o[0]) and box_circle_gap(xy[k], ang[k], (120.0, 80.0), o) <= 0.5 for o in obs[k])
           for k in range(b)]
    assert out.tolist() == ref and 0 < out.sum() < b


def test_box_contacts_decides_at_the_tolerance_as_box_circle_gap():
    """Discs a few ulps from the contact tolerance off a box corner or face are flagged exactly
    where config.box_circle_gap says (the distance shortcut of `_touches` never decides one)."""
    from boxpush.config import box_circle_gap

    rng = np.random.default_rng(11)
    n, tol, hl, hw = 400, 0.5, 60.0, 40.0
    r = rng.uniform(5, 40, n)
    gap = tol + rng.choice([-1e-9, -1e-13, 0.0, 1e-13, 1e-9, 1.0], n)
    corner = rng.random(n) < 0.5  # off the corner along the diagonal, or off the long face's middle
    diag = np.array([hl, hw]) / np.hypot(hl, hw)
    local = np.where(corner[:, None], np.array([hl, hw]) + (r + gap)[:, None] * diag,
                     np.stack([np.zeros(n), hw + r + gap], axis=1))
    ang = rng.uniform(0, 2 * np.pi, n)
    c, s = np.cos(ang), np.sin(ang)
    xy = rng.uniform(0, 900, (n, 2))
    centre = xy + np.stack([c * local[:, 0] - s * local[:, 1], s * local[:, 0] + c * local[:, 1]], axis=1)
    obs = np.concatenate([centre, r[:, None]], axis=1)[:, None]
    out = np.empty(n, bool)
    kernels.box_contacts(xy, ang, obs, hl, hw, tol, out)
    ref = [box_circle_gap(xy[k], ang[k], (2 * hl, 2 * hw), obs[k, 0]) <= tol for k in range(n)]
    assert out.tolist() == ref and 0 < out.sum() < n


def test_count_contacts_adds_the_contacts_of_rounds_under_way():
    """count_contacts adds box_contacts' flags where steps > 0 and leaves resting worlds (steps 0) alone."""
    rng = np.random.default_rng(8)
    b = 300
    xy, ang = rng.uniform(0, 300, (b, 2)), rng.uniform(0, 2 * np.pi, b)
    obs = np.concatenate([rng.uniform(0, 300, (b, 3, 2)), rng.uniform(5, 40, (b, 3, 1))], axis=2)
    touch = np.empty(b, bool)
    kernels.box_contacts(xy, ang, obs, 60.0, 40.0, 0.5, touch)
    steps = rng.integers(0, 3, b)
    count = rng.integers(0, 5, b)
    want = count + (touch & (steps > 0))
    kernels.count_contacts(xy, ang, obs, 60.0, 40.0, 0.5, steps, count)
    assert np.array_equal(count, want) and (touch & (steps == 0)).any() and (touch & (steps > 0)).any()
