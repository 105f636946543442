"""The one step of the engine (boxpush.engine.step) and the import structure around it."""


import numpy as np

from boxpush import Config, Map, Worlds
from boxpush.engine.reward import obstacle_angle, rewards
from boxpush.engine.step import observe, step

SCENE = Map(box_xy=(300.0, 300.0), box_angle=0.0, goal_xy=(700.0, 300.0),
            obstacles=((400.0, 390.0, 30.0), (800.0, 600.0, 20.0)), name="step")


def test_step_returns_reward_terms_psi_and_goal_as_the_equations_give():
    """R is w1·R_distance + w2·R_rotation + w3·R_obstacle, ψ is reward.obstacle_angle of the pushed force."""
    c = Config()
    worlds = Worlds(c, 2, max_obstacles=2)
    worlds.place(0, SCENE)
    worlds.place(1, Map(box_xy=(300.0, 300.0), box_angle=0.5, goal_xy=(330.0, 300.0), name="near"))
    seen = observe(worlds)
    assert seen.detected.tolist() == [True, False]
    angle = worlds.box_angle.copy()
    out = step(worlds, np.zeros((2, 3), np.int64), None, seen, c)
    w = np.array([c.w1, c.w2, c.w3])
    np.testing.assert_allclose(out.reward, out.terms @ w, rtol=1e-12)
    assert np.isnan(out.psi[1]) and out.r_obstacle[1] == 1.0 and 0 <= out.psi[0] <= np.pi
    np.testing.assert_allclose(out.reward, rewards(seen.distance, out.next.distance, angle, worlds.box_angle,
                                                   out.psi, c), rtol=1e-12)
    assert out.goal.tolist() == [False, True]  # the second box starts 30 from its goal (tolerance 40)
    force = np.array([[np.cos(angle[0]), np.sin(angle[0])]]) * 30.0  # three a1 pushes: along the long axis
    np.testing.assert_allclose(out.psi[:1], obstacle_angle(force, seen.directions[:1], seen.hit[:1]), atol=1e-9)
