"""Tests of the learners' compiled kernels (boxpush.learners.equations and the learners' own): each agrees with
the equation it computes."""

import numpy as np
import pytest

from boxpush.learners import (
    boltzmann_probabilities,
    equations,
    glie_epsilon,
    joint_actions,
    joint_index,
    q_update,
    sample_categorical,
)
from boxpush.learners.single_q import single_act
from boxpush.learners.team_q import team_act

B = 64


@pytest.fixture
def rng():
    return np.random.default_rng(7)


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
    single_act(rows, base, s, tau, u, np.ones(B, bool), out)
    q_s = q[np.arange(B), :, s]
    ref = sample_categorical(boltzmann_probabilities(q_s, tau[:, None]), u)
    np.testing.assert_array_equal(out, ref)
    active = np.arange(B) % 3 > 0
    single_act(rows, base, s, tau, u, active, out)  # resting worlds play 0, the others as before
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
    single_act(q.reshape(-1, 6), (np.arange(B)[:, None] * n + np.arange(n)) * S, s, tau, u,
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
        got = equations.row_max(rows, r)
        assert np.float64(got).tobytes() == np.float64(ref).tobytes(), (r, got, ref)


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
    equations.q_learn(q.reshape(-1, 6), base, s, a, r, s2, terminal, active, 0.8, 0.9)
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
    team_act(q.reshape(-1, m**n), base, visits.reshape(-1), np.arange(B) * S, s, active, u, 1.0, 1 / 3,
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
    team_act(q.reshape(-1, m**n), np.arange(B)[:, None] * S, visits.reshape(-1), np.arange(B) * S, s,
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
    equations.joint_columns(a, 6, 2, out)
    np.testing.assert_array_equal(out, np.repeat(joint_index(a)[:, None], 2, axis=1))


def test_decay_tau_multiplies_down_to_the_floor_in_active_worlds():
    """τ ← max(0.999·τ, τ_min) where active, unchanged elsewhere."""
    tau = np.array([0.9, 0.01001, 0.5])  # 0.01001 · 0.999 is below the floor
    equations.decay_tau(tau, np.array([True, True, False]), 0.999, 0.01)
    assert tau.tolist() == [0.9 * 0.999, 0.01, 0.5]
