"""Tests of boxpush.figures.world: the figures of the world (Sec. IV)."""

from matplotlib.figure import Figure

from boxpush import Config, fig6_map
from boxpush import figures as F

CFG = Config()


def test_world_figures_and_push_table():
    """The Sec. IV figures return Figures; one robot moves nothing, two at a short face move the box."""
    d = F.push_displacements(CFG, [[0], [0, 0]], steps=5)
    assert d.loc[0, ["forward", "sideways", "turn_deg"]].abs().max() < 1e-9
    assert d.loc[1, "forward"] > 0.5
    figs = [F.state_code(CFG, fig6_map()), F.action_layout(CFG), F.reward_terms(CFG), F.push_table(d),
            F.scene_map(fig6_map(), CFG)]
    assert all(isinstance(f, Figure) for f in figs)
