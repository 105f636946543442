"""Tests of boxpush.study.planner: a scripted team shows the fixed maps can be solved at all."""

from boxpush import Config, Map, fig6_map
from boxpush.study.planner import follow, plan


def test_fig6_map_is_solvable_by_a_scripted_team_within_the_step_limit():
    """A configuration-space plan followed with the six pushes reaches the fig6 goal in < 5,000 steps."""
    path = plan(fig6_map())
    assert path is not None
    out = follow(path, fig6_map())
    assert out["success"] and out["steps"] < Config().max_steps


def test_a_walled_off_goal_has_no_plan():
    """When obstacles close the way completely, plan() finds no path."""
    wall = tuple((600.0, y, 40.0) for y in range(40, 700, 80))
    scene = Map(box_xy=(150, 350), box_angle=0.0, goal_xy=(850, 350), obstacles=wall)
    assert plan(scene) is None
