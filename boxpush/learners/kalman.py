"""The decoupled Kalman filter of SQKF's part (b) (`learners.sqkf`; Chang, Ho & Kaelbling, NIPS 2003):
a robot's local reward r̂ of the table entry it played, extracted from the shared reward g = r + b
with b, the others' part, a random walk of drift μ (docs/decisions.md, "SQKF").

`kalman_step` states one step on scalars and is the reference; `kalman_filter` computes the
same in place on the learner's arrays (compiled, called from SQKF's learning kernel), and
tests/learners/test_sqkf.py checks the two agree. A support module of the learners (no learner
registers here: `boxpush.learners.SUPPORT`); `learners.sqkf` re-exports both names.
"""

from __future__ import annotations

from ..engine.jitcache import njit

__all__ = ["kalman_filter", "kalman_step"]


def kalman_step(rhat, rvar, noise, noise_var, drift, g, process_var, obs_var, drift_rate):
    """One decoupled Kalman step of SQKF's (b) (`learners.sqkf`): predict b, then split the innovation
    g - r̂ - b̂ between the played entry's r̂ and b̂. Scalars in, the new (rhat, rvar, noise,
    noise_var, drift) out; the reference the compiled `kalman_filter` is tested against."""
    b_prior = noise + drift
    p_b = noise_var + process_var
    s = rvar + p_b + obs_var
    e = g - rhat - b_prior
    k_r, k_b = rvar / s, p_b / s
    b_post = b_prior + k_b * e
    drift = drift + drift_rate * ((b_post - noise) - drift)
    return rhat + k_r * e, rvar * (1.0 - k_r), b_post, p_b * (1.0 - k_b), drift


@njit
def kalman_filter(rhat, rvar, noise, noise_var, drift, b, i, row, k, g, process_var, obs_var, drift_rate):
    """`kalman_step` in place for robot i of world b at entry (row, k); returns the local reward r̂."""
    b_prior = noise[b, i] + drift[b, i]
    p_b = noise_var[b, i] + process_var
    s = rvar[row, k] + p_b + obs_var
    e = g - rhat[row, k] - b_prior
    k_r, k_b = rvar[row, k] / s, p_b / s
    b_post = b_prior + k_b * e
    drift[b, i] = drift[b, i] + drift_rate * ((b_post - noise[b, i]) - drift[b, i])
    rhat[row, k] = rhat[row, k] + k_r * e
    rvar[row, k] = rvar[row, k] * (1.0 - k_r)
    noise[b, i] = b_post
    noise_var[b, i] = p_b * (1.0 - k_b)
    return rhat[row, k]
