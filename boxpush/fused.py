"""The fused step loop: many pushes of every world in one compiled call, until a round ends.

Why: a push of a batch of 10 worlds cost ~33 µs, of which pymunk's two ``cpSpaceStep``
calls took ~9: the rest was ten compiled calls and their Python glue, every step
(benchmarks/bench.py; the README's Speed section). Here `advance` runs act → push →
observe → reward → learn → tally for every world, step after step, inside one compiled
call, and returns to Python only when a round ends somewhere (its log row, its next scene),
when the robots' buffered uniforms run out (`learners.RobotStreams` refills them) or when a
pose leaves the finite numbers.

It computes exactly what the step-by-step loop of `training.run_rounds` computes: the same
kernels of `kernels` in the same order on the same arrays, and the same C calls of pymunk
(``cpSpaceEachBody`` with pymunk.batch's own iterators, then ``cpSpaceStep`` twice) made
from compiled code through their addresses (`_call_p_d`, `_call_ppp`). tests/test_fused.py
runs both loops side by side for every learner that has a fused form, and the golden
battery pins the results.

A learner opts in with ``fused_step(self) -> (advance, arrays) | None``: `advance` is its own
compiled loop, ``advance(env, params, active, actions, u, pos, learn, *arrays) -> (next pos,
rounds ended, non-finite worlds)``, which draws its uniforms from u[:, :, pos] on, one
column per step, and builds each step from `env_step` (the world's part), its own act and
learn kernels, and `after_learning`; the arrays are its tables and exploration state
(every built-in learner). A loop that reads more than one column a step (Lenient Q) stops
when fewer are left than a step reads; `FusedLoop` then makes that one step with the
learner's own `act` and `update`, which refill the buffer mid-step as they always do. A
learner without a fused form, a trace, or an `on_step` hook other than a contact counter
(``fused_counts``) runs the step-by-step loop; so does a learner whose fused loop is not one
of the package's own (`training._own_loop`: its actions would reach the kernels unchecked).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from . import kernels
from .jitcache import njit as _jit
from .world import CONTACT_TOLERANCE, _to_slots, _unpack


@intrinsic
def _call_p_d(typingctx, fn, p, d):
    """Call the C function at address fn as ``void fn(void *p, double d)`` (cpSpaceStep)."""
    sig = types.void(types.uint64, types.uint64, types.float64)

    def codegen(context, builder, signature, args):
        ptr = ir.IntType(8).as_pointer()
        f = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), [ptr, ir.DoubleType()]).as_pointer())
        builder.call(f, [builder.inttoptr(args[1], ptr), args[2]])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_ppp(typingctx, fn, a, b, c):
    """Call the C function at address fn as ``void fn(void *a, void *b, void *c)`` (cpSpaceEachBody)."""
    sig = types.void(types.uint64, types.uint64, types.uint64, types.uint64)

    def codegen(context, builder, signature, args):
        ptr = ir.IntType(8).as_pointer()
        f = builder.inttoptr(args[0], ir.FunctionType(ir.VoidType(), [ptr, ptr, ptr]).as_pointer())
        builder.call(f, [builder.inttoptr(x, ptr) for x in args[1:]])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _store_int(typingctx, address, value):
    """``*(int *)address = value``: the ``num`` field of a pymunk.batch array."""
    sig = types.void(types.uint64, types.int64)

    def codegen(context, builder, signature, args):
        where = builder.inttoptr(args[0], ir.IntType(32).as_pointer())
        builder.store(builder.trunc(args[1], ir.IntType(32)), where)
        return context.get_dummy_value()

    return sig, codegen


# Rows of the pointer table `Worlds.c_calls` gives (uint64 addresses).
SPACE, STEP, EACH_BODY, SET_ITER, GET_ITER = 0, 1, 2, 3, 4
IO_MAIN, IO_SLOTS = 5, 10  # then set data, set num, set length, get data, get num
"""Two sets of batch I/O records: in world order, and in the Space's body order once a world
has retired (`world.Worlds.retire`)."""

Env = namedtuple("Env", "ptrs records force torque slot_records world_at poses slot_poses offsets slot "
                        "box_xy box_angle goal_xy obstacles wrench_force wrench_torque angle_old push "
                        "code hit directions distance code2 hit2 directions2 distance2 "
                        "reward psi terms goal steps ret ended contacts")
"""The arrays one fused step reads and writes: the Worlds' own (poses, records, scene),
the observation the robots act on (code, hit, directions, distance) and the next one
(…2), the outcome (reward, psi, terms, goal) and the round tallies."""

Params = namedtuple("Params", "n_in dt radius c_d w1 w2 w3 goal_tolerance max_steps half_l half_w "
                              "contact_tolerance off_a off_p count_contacts")


@_jit
def _push(env, p, actions, active):
    """`world.Worlds.push`: the robots' net push into the batch records, the records into
    pymunk, two ``cpSpaceStep`` of Δt, the poses back (world-local); the world-frame force
    into env.push and the pose before the push into env.angle_old."""
    kernels.push_forces(actions, active, env.box_angle, env.wrench_force, env.wrench_torque, env.force, env.torque)
    n = env.box_xy.shape[0]
    io, poses = IO_MAIN, env.poses
    if p.n_in < n:  # some worlds retired: the records go in the Space's body order
        io, poses = IO_SLOTS, env.slot_poses
        _to_slots(env.records, env.world_at, p.n_in, env.slot_records)
    ptrs = env.ptrs
    _store_int(ptrs[io + 1], 0)  # the set iterator reads from slot 0 on
    _call_ppp(ptrs[EACH_BODY], ptrs[SPACE], ptrs[SET_ITER], ptrs[io])
    _store_int(ptrs[io + 1], np.int64(ptrs[io + 2]))
    _call_p_d(ptrs[STEP], ptrs[SPACE], p.dt)
    _call_p_d(ptrs[STEP], ptrs[SPACE], p.dt)
    _store_int(ptrs[io + 4], 0)
    _call_ppp(ptrs[EACH_BODY], ptrs[SPACE], ptrs[GET_ITER], ptrs[io + 3])
    env.angle_old[:] = env.box_angle
    # in place: a retired world's pose is its own old pose
    _unpack(poses, p.off_a, p.off_p, env.offsets, env.slot, env.force, env.box_xy, env.box_angle, env.box_xy,
            env.box_angle, env.push)


@_jit
def env_step(env, p, actions, active):
    """`step.step` on the fused arrays: push, observe into the …2 arrays, eq. (5) with ψ from
    the observation acted on, goal flags. Returns the number of non-finite worlds (then the
    caller stops at once, as `kernels.observe_worlds` does)."""
    _push(env, p, actions, active)
    bad = kernels.observe(env.box_xy, env.box_angle, env.goal_xy, env.obstacles, p.radius, env.slot,
                          env.code2, env.hit2, env.directions2)
    if bad:
        return bad
    kernels.goal_distance(env.box_xy, env.goal_xy, env.distance2)
    kernels.psi_and_reward(env.push, env.directions, env.hit, env.distance, env.distance2, env.angle_old,
                           env.box_angle, p.c_d, p.w1, p.w2, p.w3, env.reward, env.psi, env.terms)
    for b in range(env.goal.shape[0]):
        env.goal[b] = env.distance2[b] <= p.goal_tolerance
    return 0


@_jit
def after_learning(env, p, active):
    """The step's tally (`kernels.tally`), the contact count of an evaluation, and the next
    observation becomes the one acted on. Returns how many rounds ended."""
    n_ended = kernels.tally(active, env.goal, env.reward, env.steps, env.ret, p.max_steps, env.ended)
    if p.count_contacts:
        kernels.count_contacts(env.box_xy, env.box_angle, env.obstacles, p.half_l, p.half_w, p.contact_tolerance,
                               env.steps, env.contacts)
    env.code[:] = env.code2
    env.hit[:, :] = env.hit2
    env.directions[:, :] = env.directions2
    env.distance[:] = env.distance2
    return n_ended


class FusedLoop:
    """The state of `run_rounds`' fused loop over one `Worlds` and one learner.

    It owns the observation the robots act on (`code`, `hit`, `directions`, `distance`) and
    the outcome of the last step (`reward`, `goal`, `distance2`); `advance` moves every
    world on until a round ends somewhere.
    """

    def __init__(self, worlds, learner, advance, arrays: tuple, *, learn: bool, steps, ret, ended,
                 contacts: np.ndarray | None):
        self.worlds, self.learner, self.arrays, self.learn = worlds, learner, arrays, learn
        self._advance = advance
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
        params = Params(numbers["n_in"], float(c.dt), float(c.detection_radius), float(c.c_d), float(c.w1),
                        float(c.w2), float(c.w3), float(c.goal_tolerance), int(c.max_steps), c.box_size[0] / 2,
                        c.box_size[1] / 2, CONTACT_TOLERANCE, numbers["off_a"], numbers["off_p"], self._count)
        return env, params

    def advance(self, active: np.ndarray) -> int:
        """Step every active world until a round ends somewhere (returns how many ended) or the
        buffered uniforms run out (returns 0); raises `kernels.SimulationError` when a pose
        leaves the finite numbers."""
        streams = self.learner.streams
        u = streams.fill()
        start = streams.position
        env, params = self._env_and_params()
        pos, n_ended, bad = self._advance(env, params, active, self.actions, u, start, self.learn, *self.arrays)
        streams.position = pos
        if pos == start and not bad:  # a step reads more draws than are left: one step as the slow loop does it
            n_ended, bad = self._plain_step(env, params, active)
        if bad:
            w = self.worlds
            kernels.raise_not_finite(w.box_xy, w.box_angle, w.goal_xy)
        return n_ended

    def _plain_step(self, env, params, active) -> tuple[int, int]:
        """One step with the learner's own `act` and `update`, which refill the draws when
        they run out mid-step (Lenient Q reads two columns a step)."""
        from .learners.base import checked_actions  # here: the learners import this module

        self.actions[:] = checked_actions(self.learner, self.learner.act(self.code, active), *self.actions.shape)
        bad = env_step(env, params, self.actions, active)
        if bad:
            return 0, bad
        if self.learn:
            self.learner.update(self.code, self.actions, self.reward, self.code2, self.goal, active)
        return after_learning(env, params, active), 0
