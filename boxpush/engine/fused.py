"""The fused step loop: many pushes of every world in one compiled call, until a round ends.

Why: a push of a batch of 10 worlds cost ~33 µs, of which pymunk's two ``cpSpaceStep``
calls took ~9: the rest was ten compiled calls and their Python glue, every step
(benchmarks/bench.py; the README's Speed section). Here `advance` runs act → push →
observe → reward → learn → tally for every world, step after step, inside one compiled
call, and returns to Python only when a round ends somewhere (its log row, its next scene),
when the robots' buffered uniforms run out (`learners.RobotStreams` refills them), when a
pose leaves the finite numbers or, in the dynamic world, when an obstacle's lifetime ends.

It computes exactly what the step-by-step loop of `rounds.run_rounds` computes: the same
kernels of `kernels` in the same order on the same arrays, and the same C calls of pymunk
(``cpSpaceEachBody`` with pymunk.batch's own iterators, then ``cpSpaceStep`` twice) made
from compiled code through their addresses (`chipmunk.push_in_c`, behind the one door to
pymunk's internals; ``BOXPUSH_FUSED=0`` turns the fused loop off). tests/engine/test_fused.py runs
both loops side by side for every learner that has a fused form, and the golden battery
pins the results.

The loop's code is `loops`' (`loops.TEMPLATE`, `Kernels`, `loop`: how a learner's act and
learn kernels become one compiled loop, cached across processes); this module re-exports its
public names and holds the loop's state over one run (`FusedLoop`). The engine imports no
learner: `rounds` hands it the learner's form (``fused_step``) and the check of the actions
of the steps the learner's own `act` makes. A loop whose learn reads a column of draws too
(Lenient Q, ``learn_draws=1``) stops when fewer are left than a step reads; `FusedLoop` then
makes that one step with the learner's own `act` and `update`, which refill the buffer
mid-step as they always do. A learner without a fused form, a trace, or an `on_step` hook
other than a contact counter (``fused_counts``) runs the step-by-step loop; so does a learner
whose fused loop is not one of the package's own (`rounds.fused_loop`: its actions would
reach the kernels unchecked).

The dynamic world (`Config.obstacle_turnover` > 0, `engine.dynamic`) has a loop of its own,
`DYNAMIC_TEMPLATE`: after every push it ages the obstacles in compiled code (`dynamic.age`:
lifetimes are drawn when an obstacle appears, so a push that ends none needs no draw), and
it returns to Python, before the robots observe, only after a push that ended a lifetime;
`Turnover.replace` then draws and moves the new obstacles (`Worlds.move_obstacle`) as the
step-by-step loop does, and the loop finishes that step and goes on. Why the replacement
stays in Python: its draws come from a numpy Generator (uniforms by rejection against the
box's pose of that moment, then a geometric lifetime through numpy's ziggurat exponential,
which numba's Generator support does not promise to match bit for bit) and its tests use
`math.dist`, whose rounding a compiled distance need not share. One code path for both loops
makes them bit-identical by construction (the same draws in the same order, the same circles
reindexed in the same order), and a turnover (11λ per world-step at 11 obstacles) is rare
beside the pushes between them. Worlds are stepped in lock-step, so a return for one world
stops the batch; under results version 2 that changes no world's arithmetic.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import kernels
from .dynamic import Turnover
from .envstep import Env, Params, after_learning, observe_step, push
from .loops import DYNAMIC_TEMPLATE as DYNAMIC_TEMPLATE  # re-exported: the learners import them from here
from .loops import TEMPLATE as TEMPLATE
from .loops import Kernels as Kernels
from .loops import generated_module as generated_module
from .loops import kernel as kernel
from .loops import loop as loop
from .loops import loop_source as loop_source
from .world import CONTACT_TOLERANCE


class FusedLoop:
    """The state of `run_rounds`' fused loop over one `Worlds` and one learner.

    It owns the observation the robots act on (`code`, `hit`, `directions`, `distance`) and
    the outcome of the last step (`reward`, `goal`, `distance2`); `advance` moves every
    world on until a round ends somewhere. `check` vets the actions of a step the learner's
    own `act` makes (`rounds` gives `learners.checked_actions`: the engine, below the
    learners, imports none of them). With a `turnover` (the dynamic world) the loop is
    `DYNAMIC_TEMPLATE`'s, and `advance` replaces the obstacles whose lifetime ends.
    """

    def __init__(self, worlds, learner, kernels: Kernels, arrays, *, learn: bool, steps, ret, ended,
                 contacts: np.ndarray | None, check: Callable[[np.ndarray], np.ndarray],
                 turnover: Turnover | None = None):
        if not isinstance(kernels, Kernels):
            raise TypeError(f"{type(learner).__name__}.fused_step() must give (fused.Kernels, arrays), "
                            f"not ({type(kernels).__name__}, ...)")
        self.worlds, self.learner, self.learn = worlds, learner, learn
        self.arrays = kernels.ordered(arrays)
        self.check = check
        self.turnover = turnover
        self._advance = loop(kernels, len(self.arrays), dynamic=turnover is not None)
        c = worlds.config
        n, m = worlds.n, worlds.max_obstacles
        self.n_robots = c.n_robots
        self._contacts = contacts if contacts is not None else np.zeros(n, np.int64)
        self._count = contacts is not None
        self._steps, self._ret, self._ended = steps, ret, ended
        self.actions = np.zeros((n, c.n_robots), np.int64)
        self.code, self.code2 = np.zeros(n, np.int64), np.zeros(n, np.int64)
        self.hit, self.hit2 = np.zeros((n, m), bool), np.zeros((n, m), bool)
        self.directions, self.directions2 = np.zeros((n, m)), np.zeros((n, m))
        self.distance, self.distance2 = np.zeros(n), np.zeros(n)
        self.reward, self.psi, self.terms = np.zeros(n), np.zeros(n), np.zeros((n, 3))
        self.goal = np.zeros(n, bool)
        self._angle_old, self._push = np.zeros(n), np.zeros((n, 2))

    def observe(self) -> None:
        """Observe every world now (after scenes were placed), as `step.observe`."""
        w = self.worlds
        self.code[:] = kernels.observe_worlds(w, self.hit, self.directions)
        kernels.goal_distance(w.box_xy, w.goal_xy, self.distance)

    def _env_and_params(self) -> tuple[Env, Params]:
        w, c = self.worlds, self.worlds.config
        arrays, numbers = w.fused_arrays()
        env = Env(**arrays, angle_old=self._angle_old, push=self._push, code=self.code, hit=self.hit,
                  directions=self.directions, distance=self.distance, code2=self.code2, hit2=self.hit2,
                  directions2=self.directions2, distance2=self.distance2, reward=self.reward, psi=self.psi,
                  terms=self.terms, goal=self.goal, steps=self._steps, ret=self._ret, ended=self._ended,
                  contacts=self._contacts)
        params = Params(numbers["n_in"], bool(numbers["per_world"]), float(c.dt), float(c.detection_radius),
                        float(c.c_d), float(c.w1), float(c.w2), float(c.w3), float(c.reward_offset),
                        float(c.goal_tolerance), int(c.max_steps), c.box_size[0] / 2, c.box_size[1] / 2,
                        CONTACT_TOLERANCE, numbers["off_a"], numbers["off_p"], self._count)
        return env, params

    def advance(self, active: np.ndarray) -> int:
        """Step every active world until a round ends somewhere (returns how many ended) or the
        buffered uniforms run out (returns 0); raises `kernels.SimulationError` when a pose
        leaves the finite numbers."""
        streams = self.learner.streams
        u = streams.fill()
        start = streams.position
        env, params = self._env_and_params()
        if self.turnover is None:
            pos, n_ended, bad = self._advance(env, params, active, self.actions, u, start, self.learn, *self.arrays)
        else:
            pos, n_ended, bad = self._advance_dynamic(env, params, active, u, start)
        streams.position = pos
        if pos == start and not bad:  # a step reads more draws than are left: one step as the slow loop does it
            n_ended, bad = self.plain_step(env, params, active)
        if bad:
            w = self.worlds
            kernels.raise_not_finite(w.box_xy, w.box_angle, w.goal_xy)
        return n_ended

    def _advance_dynamic(self, env, params, active, u, pos) -> tuple[int, int, int]:
        """`DYNAMIC_TEMPLATE`'s loop, from column `pos` of the draws u: each time it stops after
        a push that ended lifetimes, those obstacles are replaced (`Turnover.replace`) and it
        goes on with the step it stopped in (the same draws: u is not refilled meanwhile)."""
        t, resume = self.turnover, False
        while True:
            pos, n_ended, bad, turned = self._advance(env, params, active, self.actions, u, pos, self.learn, resume,
                                                      t.life, t.expired, *self.arrays)
            if not turned:
                return pos, n_ended, bad
            t.replace(self.worlds, turned)
            resume = True

    def plain_step(self, env, params, active) -> tuple[int, int]:
        """One step with the learner's own `act` (its actions checked by `check`) and `update`,
        which refill the draws when they run out mid-step (Lenient Q reads two columns a step).
        Public so that tests can count the steps taken this way."""
        self.actions[:] = self.check(self.learner.act(self.code, active))
        push(env, params, self.actions, active)
        if self.turnover is not None:
            self.turnover.after_push(self.worlds, active)
        bad = observe_step(env, params)
        if bad:
            return 0, bad
        if self.learn:
            self.learner.update(self.code, self.actions, self.reward, self.code2, self.goal, active)
        return after_learning(env, params, active), 0
