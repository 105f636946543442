"""The rounds of Sec. V over a batch of worlds: `run_rounds`, the engine of training, testing
and the renderer, with the Worlds it runs in (`worlds_for`), its log (`empty_log`) and the
choice of its loop (`fused_loop`: the compiled one of `engine.fused`, or step by step).

A round ends when the box centre comes within `goal_tolerance` of the goal (a termination)
or after `max_steps` steps (a truncation); a world whose round ends starts its next one at
once, on a scene drawn anew from its scene stream (`world.random_map`) unless a map is fixed.

What crosses: `run_rounds` and `worlds_for` (a `training.Trainer` runs one `run_rounds` a
chunk, in Worlds it keeps and resets; `evaluation` and the renderer run their rounds with
it), `empty_log` and `fused_loop`; `training` re-exports all four, where the package's
callers import them from. Tests and benchmarks that switch the fused loop off or take the
check of the actions out patch `fused_loop` and `checked_actions` here, where `run_rounds`
looks them up.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from .config import Config, Map
from .engine import chipmunk, kernels
from .engine.dynamic import Turnover, turnover_stream
from .engine.fused import FusedLoop
from .engine.step import observe, step
from .engine.world import Worlds, random_map
from .learners import checked_actions


def run_rounds(
    config: Config,
    learner,
    keys: Sequence,
    scene_rngs: list[np.random.Generator],
    rounds: int,
    *,
    fixed_map: Map | None = None,
    learn: bool = True,
    trace_state: int | None = None,
    on_round: Callable[[int], None] | None = None,
    on_step: Callable | None = None,
    first_round: int = 0,
    frame: bool = True,
    worlds: Worlds | None = None,
) -> tuple[pd.DataFrame | dict[str, np.ndarray], pd.DataFrame | None]:
    """Run `rounds` rounds in each of the learner's worlds; the engine of train, evaluate and
    the renderer.

    Worlds run in lock-step; a world whose round ends starts its next one at once, and a
    world that has done all its rounds rests until the others finish. Returns the per-round
    log (world, round, steps, success, return, final_distance; with ``frame=False`` those
    columns as numpy arrays, what a `Trainer` keeps) and, if `trace_state` is given, the
    per-step trace. `on_step(worlds, actions, steps, ended)` is called before the first push
    (actions None) and after every push, before ended rounds restart (the renderer draws its
    frames there).

    In the dynamic world (`Config.obstacle_turnover` > 0, `engine.dynamic`) obstacles turn
    over after every push, each world's round from child ``first_round`` + its round of its
    scene stream (`dynamic.turnover_stream`; a `Trainer` chunk passes the rounds done before
    it); the fused loop (`fused_loop`) then replaces an obstacle as the step-by-step loop does.

    `worlds`, when given, are the Worlds to run in, new or just reset (`worlds_for`): a
    `Trainer` keeps its own from chunk to chunk.
    """
    n_worlds = len(keys)
    scene_for = (lambda k: fixed_map) if fixed_map is not None else (lambda k: random_map(scene_rngs[k], config))
    worlds = worlds_for(config, n_worlds, fixed_map) if worlds is None else worlds
    max_obs = worlds.max_obstacles
    turnover = Turnover(config, n_worlds, max_obs) if config.obstacle_turnover > 0 else None

    def place(k: int, round_index: int) -> None:
        worlds.place(k, scene_for(k))
        if turnover is not None:
            turnover.start_round(worlds, k, turnover_stream(scene_rngs[k], first_round + round_index))

    for k in range(n_worlds):
        place(k, 0)
    learner.new_round(np.ones(n_worlds, bool))
    done_rounds = np.zeros(n_worlds, np.int64)
    steps = np.zeros(n_worlds, np.int64)
    ret = np.zeros(n_worlds)
    active = np.ones(n_worlds, bool)
    ended = np.zeros(n_worlds, bool)
    # every world runs exactly `rounds` rounds: round r of world k is row k·rounds + r, so the
    # log is filled in place, already in (world, round) order (a DataFrame of tuples, sorted,
    # cost ~0.9 ms a chunk: at batch 1 and one round a chunk, a quarter of the round)
    log = empty_log(n_worlds, rounds)
    trace_rows: list[dict] = []
    n_active = n_worlds
    if on_step is not None:
        on_step(worlds, None, steps, ended)
    loop = fused_loop(learner, worlds, learn, steps, ret, ended, trace_state, on_step, turnover)
    # what the robots see first: state codes (Figs. 2-3, eq. 1) and the obstacle geometry ψ needs
    if loop is not None:
        loop.observe()
    else:
        seen = observe(worlds)
    while n_active:
        if loop is not None:  # many pushes in one compiled call, up to the next round's end
            n_ended = loop.advance(active)
            goal, dist2 = loop.goal, loop.distance2
        else:
            s = seen.state
            a = checked_actions(learner, learner.act(s, active), n_worlds, config.n_robots)
            out = step(worlds, a, active, seen, config, turnover)
            r, goal, s2, dist2 = out.reward, out.goal, out.next.state, out.next.distance
            if learn:
                learner.update(s, a, r, s2, goal, active)
            n_ended = kernels.tally(active, goal, r, steps, ret, config.max_steps, ended)
            if trace_state is not None:
                qs = learner.q_of_state(trace_state)
                for k in np.flatnonzero(active):
                    trace_rows.append({"world": int(k), "round": int(done_rounds[k]), "step": int(steps[k]),
                                       "x": worlds.box_xy[k, 0], "y": worlds.box_xy[k, 1],
                                       "angle": worlds.box_angle[k], "reward": r[k], "state": int(s[k]),
                                       "q": qs[k].copy()})
            seen = out.next
            if on_step is not None:
                on_step(worlds, a, steps, ended)
        if n_ended:
            if loop is not None and on_step is not None:
                on_step.rounds_ended(ended)
            ks = np.flatnonzero(ended)
            rows = ks * rounds + done_rounds[ks]
            log["steps"][rows], log["success"][rows] = steps[ks], goal[ks]
            log["return"][rows], log["final_distance"][rows] = ret[ks], dist2[ks]
            done_rounds[ks] += 1
            steps[ks] = 0
            ret[ks] = 0.0
            for k in ks:  # in world order: in one Space (version 1) the order of placing counts
                if done_rounds[k] < rounds:
                    place(k, int(done_rounds[k]))
                else:
                    active[k] = False
                    n_active -= 1
                    worlds.retire(k)  # it rests until the others finish: out of the physics
            learner.new_round(ended & active)
            if loop is not None:
                loop.observe()
            else:
                seen = observe(worlds)  # worlds that did not restart observe what they did
            if on_round is not None:
                on_round(n_ended)
    trace = pd.DataFrame(trace_rows) if trace_state is not None else None
    return (pd.DataFrame(log) if frame else log), trace


def worlds_for(config: Config, n_worlds: int, fixed_map: Map | None, reuse: Worlds | None = None) -> Worlds:
    """Worlds for `run_rounds`: with as many obstacle slots as `fixed_map` has obstacles (else
    the most a training scene has); `reuse` reset (`Worlds.reset`, the same to the bit as new
    ones, at half the cost) when it has that shape, else new ones."""
    max_obs = len(fixed_map.obstacles) if fixed_map is not None else config.n_obstacles_train[1]
    if reuse is not None and reuse.config is config and (reuse.n, reuse.max_obstacles) == (n_worlds, max_obs):
        reuse.reset()
        return reuse
    return Worlds(config, n_worlds, max_obstacles=max_obs)


def empty_log(n_worlds: int, rounds: int) -> dict[str, np.ndarray]:
    """The log of `rounds` rounds in each of n_worlds worlds as numpy columns (`run_rounds`'
    columns), round r of world k in row k·rounds + r: world and round filled in, the outcomes
    zero until the rounds end."""
    n = n_worlds * rounds
    return {"world": np.repeat(np.arange(n_worlds), rounds), "round": np.tile(np.arange(rounds), n_worlds),
            "steps": np.zeros(n, np.int64), "success": np.zeros(n, bool), "return": np.zeros(n),
            "final_distance": np.zeros(n)}


def fused_loop(learner, worlds, learn, steps, ret, ended, trace_state, on_step,
               turnover: Turnover | None = None) -> FusedLoop | None:
    """The fused loop (`fused`) when it computes what the step-by-step one would: the learner
    has a fused form, no trace is asked for, and the only per-step hook is a contact
    counter that the fused loop can keep (``fused_counts``); never with ``BOXPUSH_FUSED=0``
    (`chipmunk.FUSED`: pymunk's public API only). In the dynamic world it gets the run's
    `turnover`. `run_rounds` asks it once per run; it is public so that tests can check which
    runs go fused and benchmarks can switch it off."""
    form = getattr(learner, "fused_step", None) if chipmunk.FUSED else None
    form = form() if form is not None else None
    if form is None or trace_state is not None:
        return None
    contacts = None
    if on_step is not None:
        if not hasattr(on_step, "fused_counts"):
            return None
        contacts = on_step.fused_counts()
    kernels_, arrays = form
    if not all(_own_loop(getattr(kernels_, part, None)) for part in ("act", "learn")):
        return None
    return FusedLoop(worlds, learner, kernels_, arrays, learn=learn, steps=steps, ret=ret, ended=ended,
                     contacts=contacts, check=lambda a: checked_actions(learner, a, worlds.n, worlds.config.n_robots),
                     turnover=turnover)


def _own_loop(kernel) -> bool:
    """Whether a fused kernel is one of the package's own (`learners`): only those are run, since
    the actions a compiled kernel computes reach the kernels unchecked (`checked_actions`); a
    user learner's fused form gives way to the step-by-step loop, which computes the same."""
    module = getattr(getattr(kernel, "py_func", kernel), "__module__", None) or ""
    return module.startswith(__name__.rsplit(".", 1)[0] + ".learners.")
