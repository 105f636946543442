"""The paper's equations shared by the learners, each as an array function and, where a step
computes it, as the compiled kernel beside it: Boltzmann selection (Sec. II), the Q update
(Secs. II-III), the τ schedule (Sec. II), GLIE's exploration schedule (Team Q, Sec. III),
joint actions and a tie-breaking argmax.

The array functions state the equations and are the reference: tests/learners/test_learner_kernels.py
checks every kernel against them. The kernels (numba, `engine.jitcache.unrefcounted`) compute
the same per step on a batch of worlds, writing into arrays the caller owns and drawing nothing
at random (the uniforms come from `streams.RobotStreams`); they allocate nothing, so they are
compiled without reference counting (counted, each call of them counted its arrays in and out,
a few per robot and step). A rule only one learner uses
lives in that learner's module (single-agent Q's draw in `single_q`, Team Q's move in
`team_q`).
"""

from __future__ import annotations

import math

import numpy as np

from ..engine.jitcache import unrefcounted
from ..engine.world import N_ACTIONS


def boltzmann_probabilities(q, tau) -> np.ndarray:
    """P(a_k) = exp(Q(s,a_k)/τ) / Σ_l exp(Q(s,a_l)/τ) (Sec. II), computed stably.

    q (..., m), tau broadcastable to q[..., 0]. Subtracting the row maximum before exp keeps
    every term in (0, 1], so no overflow at small τ.
    """
    z = np.asarray(q, dtype=float) / np.asarray(tau, dtype=float)[..., None]
    z = z - z.max(axis=-1, keepdims=True)
    p = np.exp(z)
    return p / p.sum(axis=-1, keepdims=True)


def sample_categorical(p, u) -> np.ndarray:
    """Inverse-CDF draw of one index per row of p (..., m) with uniforms u (...)."""
    cdf = np.cumsum(p, axis=-1)
    k = (u[..., None] * cdf[..., -1:] >= cdf).sum(axis=-1)
    return np.minimum(k, p.shape[-1] - 1)


@unrefcounted
def draw_from_weights(p, total, cdf, u):
    """The index drawn by the uniform u from weights p (m,) summing to `total`, as
    `sample_categorical`: the count of cumulative shares u·cdf[-1] reaches, capped at m - 1;
    `cdf` (m,) is scratch. Single-agent Q's and SQKF's Boltzmann draws."""
    m = p.shape[0]
    cdf[0] = p[0] / total
    for k in range(1, m):
        cdf[k] = cdf[k - 1] + p[k] / total
    threshold = u * cdf[m - 1]
    count = 0
    for k in range(m):
        count += threshold >= cdf[k]
    return min(count, m - 1)


def q_update(q_sa, r, q_next_max, terminal, epsilon, beta) -> np.ndarray:
    """The Q update of Secs. II-III: (1 - ε)·Q(s,a) + ε·(r + β·max_a' Q(s',a')); no bootstrap
    at a terminal step."""
    target = r + np.where(terminal, 0.0, beta * q_next_max)
    return (1.0 - epsilon) * q_sa + epsilon * target


WIDE = 16
"""Rows at least this wide (Team Q's 6^n joint actions) are scanned by `_wide_max`."""


@unrefcounted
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


@unrefcounted
def row_max(rows, row):
    """max_a rows[row, a], as a scan in column order returns it (-inf for no column)."""
    if rows.shape[1] >= WIDE:
        return _wide_max(rows, row)
    best = -math.inf
    for j in range(rows.shape[1]):
        best = max(best, rows[row, j])
    return best


@unrefcounted
def td_target(rows, nxt, r, terminal, beta):
    """The bootstrapped target of every Q update of the learners, r + β·max_a Q(s', a)
    (Secs. II-III), with no bootstrap at a terminal step (the goal): the one place they
    compute it."""
    return r + (0.0 if terminal else beta * row_max(rows, nxt))


@unrefcounted
def q_learn(rows, base, s, cols, r, s2, terminal, active, epsilon, beta):
    """The Q update of Secs. II-III (`q_update`) on every table row (b, k) of state s and
    column cols[b, k]: rows (R, m) flat table view, base (B, k) row offsets. No bootstrap at
    a terminal step, nothing where a world rests. Single-agent Q's update (cols the robots'
    own actions) and Team Q's (cols the executed joint action, `joint_columns`)."""
    for b in range(base.shape[0]):
        if not active[b]:
            continue
        for k in range(base.shape[1]):
            row, nxt = base[b, k] + s[b], base[b, k] + s2[b]
            target = td_target(rows, nxt, r[b], terminal[b], beta)
            col = cols[b, k]
            rows[row, col] = (1.0 - epsilon) * rows[row, col] + epsilon * target


@unrefcounted
def decay_tau(tau, active, decay, floor):
    """τ ← max(decay·τ, τ_min) in every active world (Sec. II: τ ← 0.999·τ each step), in
    place: the schedule of single-agent Q and of the learners that draw as it does."""
    for b in range(tau.shape[0]):
        if active[b]:
            tau[b] = max(tau[b] * decay, floor)


def glie_epsilon(visits, c, power) -> np.ndarray:
    """GLIE exploration probability c / n(s)^power, n(s) ≥ 1 the visits to s including this one."""
    return c / np.maximum(visits, 1) ** power


def joint_index(actions, n_actions: int = N_ACTIONS) -> np.ndarray:
    """Joint action (B, n) -> index in [0, m^n): robot 0 is the most significant digit."""
    idx = np.zeros(actions.shape[0], dtype=np.int64)
    for i in range(actions.shape[1]):
        idx = idx * n_actions + actions[:, i]
    return idx


@unrefcounted
def joint_columns(actions, n_actions, copies, out):
    """Joint action index of each world (robot 0 the most significant digit), repeated for
    every table copy: out (B, copies), as `joint_index`."""
    for b in range(actions.shape[0]):
        idx = 0
        for i in range(actions.shape[1]):
            idx = idx * n_actions + actions[b, i]
        for k in range(copies):
            out[b, k] = idx


def joint_actions(index, n_robots: int, n_actions: int = N_ACTIONS) -> np.ndarray:
    """Inverse of `joint_index`: (...) -> (..., n)."""
    index = np.asarray(index, dtype=np.int64)
    out = np.empty(index.shape + (n_robots,), dtype=np.int64)
    for i in range(n_robots - 1, -1, -1):
        index, out[..., i] = np.divmod(index, n_actions)
    return out


def random_tie_argmax(q: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Argmax over the last axis of q (..., m), ties broken by the uniforms u (...): the
    k-th of the c maximal entries, k = INT(u·c)."""
    tie = q == q.max(axis=-1, keepdims=True)
    count = tie.sum(axis=-1)
    k = np.minimum((u * count).astype(np.int64), count - 1)
    return (np.cumsum(tie, axis=-1) > k[..., None]).argmax(axis=-1)


@unrefcounted
def tied_argmax(rows, row, u):
    """The column `random_tie_argmax` picks in row `row` of rows (R, m) with the uniform u:
    the k-th of the c entries equal to the row's maximum (`row_max`), k = INT(u·c)."""
    best = row_max(rows, row)
    count = 0
    for j in range(rows.shape[1]):
        count += rows[row, j] == best
    pick = min(int(u * count), count - 1)
    for j in range(rows.shape[1]):
        if rows[row, j] == best:
            if pick == 0:
                return j
            pick -= 1
    return 0


@unrefcounted
def greedy_random_act(rows, base, s, u, active, out):
    """Every robot's greedy action with ties at random from its own uniform u[b, i]
    (`tied_argmax` of its row base[b, i] + s[b]): the "greedy_random" mode of the learners
    with one row of their own actions per robot. A resting world plays action 0."""
    for b in range(base.shape[0]):
        if not active[b]:
            out[b, :] = 0
            continue
        for i in range(base.shape[1]):
            out[b, i] = tied_argmax(rows, base[b, i] + s[b], u[b, i])
