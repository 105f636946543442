"""Tests of boxpush.engine.state: the 13-bit state code of Figs. 2-3 and eq. (1)."""

import numpy as np
import pytest

from boxpush import decode_state, encode_state, encode_states

R = 150.0


def polar(angle_deg, dist, origin=(0.0, 0.0)):
    a = np.radians(angle_deg)
    return (origin[0] + dist * np.cos(a), origin[1] + dist * np.sin(a))


@pytest.mark.parametrize(
    "goal_deg, expected",
    [(5.0, 0), (11.24, 0), (11.26, 1), (90.0, 8), (180.0, 16), (270.0, 24), (359.9, 31), (-0.1, 31)],
)
def test_goal_bits_follow_eq_1(goal_deg, expected):
    """Bits 0-4 are INT(θ / 11.25) for the goal direction θ in the box frame."""
    assert encode_state((0, 0), 0.0, polar(goal_deg, 300), np.empty((0, 3)), R) == expected


@pytest.mark.parametrize(
    "obs_deg, bit",
    [(1.0, 5), (44.9, 5), (45.1, 6), (90.5, 7), (135.1, 8), (181.0, 9), (226.0, 10), (271.0, 11), (350.0, 12)],
)
def test_obstacle_sectors_at_boundaries(obs_deg, bit):
    """Sector k = [45k, 45k+45) degrees from the long axis sets bit 5+k."""
    goal = polar(0.5, 300)
    code = encode_state((0, 0), 0.0, goal, [(*polar(obs_deg, 100), 10.0)], R)
    assert code == (1 << bit)


def test_sectors_are_measured_in_the_box_frame():
    """Rotating the box by 90 degrees moves an obstacle from sector 2 to sector 0."""
    obs = [(*polar(100.0, 100), 10.0)]
    assert decode_state(encode_state((0, 0), 0.0, (300, 0), obs, R))[0] == [2]
    assert decode_state(encode_state((0, 0), np.pi / 2, (300, 0), obs, R))[0] == [0]


def test_detection_radius_counts_the_obstacle_disc():
    """An obstacle counts when its disc reaches into the detection circle, not otherwise."""
    goal = polar(0.5, 300)
    assert encode_state((0, 0), 0.0, goal, [(*polar(10, 170), 25.0)], R) == 1 << 5
    assert encode_state((0, 0), 0.0, goal, [(*polar(10, 180), 25.0)], R) == 0


def test_fig3_example_code():
    """The paper's example high bits 10100100 (bits 12, 10, 7) come from sectors 7, 5 and 2."""
    obs = [(*polar(45 * k + 20, 100), 5.0) for k in (2, 5, 7)]
    code = encode_state((0, 0), 0.0, polar(0.5, 300), obs, R)
    assert code >> 5 == 0b10100100


def test_code_is_invariant_under_rigid_motion():
    """Moving and rotating the whole scene rigidly leaves the code unchanged."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        box = rng.uniform(0, 900, 2)
        ang = rng.uniform(0, 2 * np.pi)
        goal = rng.uniform(0, 900, 2)
        obs = np.column_stack([box + rng.uniform(-200, 200, (6, 2)), rng.uniform(5, 40, 6)])
        shift, rot = rng.uniform(-500, 500, 2), rng.uniform(0, 2 * np.pi)
        c, s = np.cos(rot), np.sin(rot)
        m = np.array([[c, -s], [s, c]])
        obs2 = np.column_stack([obs[:, :2] @ m.T + shift, obs[:, 2]])
        a = encode_state(box, ang, goal, obs, R)
        b = encode_state(box @ m.T + shift, ang + rot, goal @ m.T + shift, obs2, R)
        assert a == b


def test_batched_form_equals_single_form_and_ignores_nan_padding():
    """encode_states over a batch equals encode_state per scene; NaN rows are padding."""
    rng = np.random.default_rng(3)
    B = 20
    box, ang, goal = rng.uniform(0, 900, (B, 2)), rng.uniform(0, 6, B), rng.uniform(0, 900, (B, 2))
    obs = np.column_stack([rng.uniform(0, 900, (B * 5, 2)), rng.uniform(5, 40, B * 5)]).reshape(B, 5, 3)
    padded = np.concatenate([obs, np.full((B, 2, 3), np.nan)], axis=1)
    codes = encode_states(box, ang, goal, padded, R)
    assert codes.tolist() == [encode_state(box[i], ang[i], goal[i], obs[i], R) for i in range(B)]
    assert codes.min() >= 0 and codes.max() < 8192
