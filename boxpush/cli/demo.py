"""``python -m boxpush demo``: trained teams on a map they never saw, in seconds, from the
shipped tables (`boxpush.pretrained`, the paper-scale trainings of the verdict): the success
rate of every team over a few test rounds on one map of the held-out family, and one of
those rounds as an animated GIF (`make demo` runs it, installing first what boxpush needs)."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from ..io.runfolder import locked_file, output_file
from .support import CliError, one_line, progress_bar, say

DEMO_GIF = "build/demo/{algo}-heldout-{map}.gif"
"""Where the animation goes by default, from the repository's root."""
DEMO_EVERY = 40
"""Steps per frame of the animation: drawing a frame costs far more than a step, so a sparser
film than `render`'s (every 10th step) keeps the demo within seconds."""


def cmd_demo(args, argv: Sequence[str], prog: str) -> int:
    """``demo``: see the module docstring."""
    from ..evaluation import evaluate
    from ..study.maps import HELDOUT, test_maps
    from ..study.pretrained import pretrained

    heldout = test_maps()[HELDOUT]
    if args.map >= len(heldout):
        raise CliError(f"--map {args.map}: the held-out family has maps 0 to {len(heldout) - 1}")
    scene = heldout[args.map]
    default = Path(DEMO_GIF.format(algo=args.algo, map=args.map))
    if args.out is None:
        default.parent.mkdir(parents=True, exist_ok=True)
    out = output_file(args.out or str(default), args.force)
    print(f"{prog}: the shipped {args.algo} tables (10 teams trained 10,000 rounds each on random scenes), "
          f"on held-out map {args.map} ({scene.name!r})", file=sys.stderr)
    tables = pretrained(args.algo)
    teams = len(tables.q)
    learn = "" if args.no_learn else " (the robots go on learning during each test round, as in the paper)"
    with progress_bar(teams * args.rounds, "round", f"test ({teams} teams x {args.rounds} rounds)") as bar:
        ev = evaluate(tables, scene, rounds=args.rounds, learn=not args.no_learn, on_round=bar.update)
    try:
        from ..figures.rendering import render_round
    except ImportError as e:
        raise CliError(f"the animation is unavailable: {one_line(e)}", status=1) from None
    with locked_file(out):
        with progress_bar(tables.config.max_steps, "step", "animation of team 0's first round") as bar:
            info = render_round(tables, scene, path=out, learn=not args.no_learn, every=DEMO_EVERY,
                                on_step=lambda step: bar.update(step - bar.n))
    say(f"{args.algo} on held-out map {args.map}: {ev.success.mean():.0%} of {len(ev)} test rounds reach the goal, "
        f"mean steps {ev.steps.mean():.0f} of at most {tables.config.max_steps}{learn}.\n"
        f"animation: {out} ({info['steps']} steps, {'goal reached' if info['success'] else 'goal not reached'}); "
        "open it in a browser or an image viewer")
    return 0
