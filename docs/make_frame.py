"""Regenerate ``docs/frame.png``: one frame of the Fig. 6 map, drawn by `boxpush.figures.rendering`.

The robots follow a fixed script (no learning, no randomness): 40 steps sideways (a3, a4,
a3 push the box towards +y without turning it), then 120 steps forward (a1, a1, a1).
Run from the repository root: ``python docs/make_frame.py``.

It also draws ``docs/trained.png``, the README's picture: the last frame of the round that
``make demo`` animates (the shipped single-agent Q tables, team 0, held-out map 0, test
round 0 with seed 0), the box at the goal and its path behind it.
"""

from pathlib import Path

import boxpush
from boxpush.env import BoxPushingEnv
from boxpush.figures.rendering import save_png

SCRIPT = [((2, 3, 2), 40), ((0, 0, 0), 120)]  # (actions of robot_0..2, steps)
OUT = Path(__file__).resolve().parent / "frame.png"
TRAINED = OUT.with_name("trained.png")


def main() -> Path:
    env = BoxPushingEnv(render_mode="rgb_array", map=boxpush.fig6_map())
    env.reset(seed=0)
    for actions, steps in SCRIPT:
        for _ in range(steps):
            env.step(dict(zip(env.possible_agents, actions)))
    return save_png(env.render(), OUT)


def trained() -> Path:
    """The last frame of `make demo`'s round (module docstring), as a PNG."""
    import tempfile

    from PIL import Image

    from boxpush.cli.demo import DEMO_EVERY
    from boxpush.study.maps import HELDOUT

    scene = boxpush.test_maps()[HELDOUT][0]
    with tempfile.TemporaryDirectory() as tmp:
        gif = Path(tmp) / "round.gif"
        boxpush.render_round(boxpush.pretrained("single"), scene, path=gif, every=DEMO_EVERY)
        with Image.open(gif) as film:
            film.seek(film.n_frames - 1)
            film.convert("RGB").save(TRAINED, optimize=True)
    return TRAINED


if __name__ == "__main__":
    print(main())
    print(trained())
