"""Tests of boxpush.engine.kernels: each compiled kernel of the world's step agrees with the array functions it
replaces."""

import math

import numpy as np
import pytest
from numba import njit

from boxpush import Config
from boxpush.engine import kernels
from boxpush.engine.reward import obstacle_angle, r_distance, r_obstacle, r_rotation, rewards
from boxpush.engine.state import goal_bits, obstacle_geometry, sector_bits
from boxpush.engine.world import action_wrenches, push_wrench, rotate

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
