"""Tests of boxpush.engine.reward: eqs. (2)-(5) with worked numbers."""

import numpy as np
import pytest

from boxpush import Config, r_distance, r_obstacle, r_rotation, reward, rewards
from boxpush.engine.reward import obstacle_angle


def test_distance_term_eq_2():
    """R_distance = (Dist_old - Dist_new)·c_d: 10 units closer with c_d = 0.5 gives 5."""
    assert r_distance(100.0, 90.0, 0.5) == 5.0
    assert r_distance(90.0, 100.0, 0.5) == -5.0


def test_rotation_term_eq_3():
    """R_rotation = cos(Δα) - 0.9: 0.1 for no turn, -0.9 for a quarter turn, 0 at 25.84°."""
    assert r_rotation(0.0, 0.0) == pytest.approx(0.1)
    assert r_rotation(0.3, 0.3 + np.pi / 2) == pytest.approx(-0.9)
    assert r_rotation(0.0, np.arccos(0.9)) == pytest.approx(0.0, abs=1e-12)
    assert np.degrees(np.arccos(0.9)) == pytest.approx(25.84, abs=0.01)


def test_obstacle_term_eq_4():
    """R_obstacle = 1 without obstacle, 1.5(sin(ψ/2) - 0.3) otherwise."""
    assert r_obstacle(np.nan) == 1.0
    assert r_obstacle(np.pi) == pytest.approx(1.05)
    assert r_obstacle(0.0) == pytest.approx(-0.45)
    assert r_obstacle(np.pi / 3) == pytest.approx(0.3)


def test_total_reward_eq_5_worked_number():
    """2 units closer, no turn, no obstacle: 0.7·1 + 0.05·0.1 + 0.25·1 = 0.955."""
    assert reward(100.0, 98.0, 0.0, 0.0, None) == pytest.approx(0.955)
    assert reward(100.0, 98.0, 0.0, 0.0, 0.0) == pytest.approx(0.7 + 0.005 - 0.25 * 0.45)


def test_batched_rewards_match_scalar():
    """rewards() over arrays equals reward() element by element, NaN meaning no obstacle."""
    c = Config()
    psi = np.array([np.nan, 0.5, 2.0])
    got = rewards(np.array([10.0, 20, 30]), np.array([9.0, 21, 30]), np.zeros(3), np.array([0, 0.1, -0.2]), psi, c)
    want = [reward(10, 9, 0, 0, None, c), reward(20, 21, 0, 0.1, 0.5, c), reward(30, 30, 0, -0.2, 2.0, c)]
    assert got == pytest.approx(want)


def test_psi_is_angle_to_nearest_detected_obstacle_direction():
    """ψ is the smallest angle between the net force and a detected obstacle's direction."""
    force = np.array([[1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [-1.0, 0.0]])
    dirs = np.array([[np.pi / 2, -np.pi / 4], [0.0, 1.0], [0.0, 0.0], [0.1, 0.0]])
    hit = np.array([[True, True], [True, False], [False, False], [True, False]])
    psi = obstacle_angle(force, dirs, hit)
    assert psi[0] == pytest.approx(np.pi / 4)
    assert psi[1] == pytest.approx(np.pi / 2)  # zero net force
    assert np.isnan(psi[2])  # nothing detected
    assert psi[3] == pytest.approx(np.pi - 0.1)
