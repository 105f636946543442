"""The world's part of one fused step (`fused`): push, observe, reward, tally, on the arrays
of one record.

`Env` holds the arrays a fused step reads and writes (the Worlds' own, the observation the
robots act on and the next one, the outcome and the round tallies), `Params` its numbers;
the fused loop (`fused.TEMPLATE`) passes both to these functions every step. They are
compiled without numba's reference counting (`jitcache.unrefcounted`): they only read and
write arrays the loop holds, and counted, the record (then 34 arrays) cost an atomic
increment and decrement of each at every call and more at every use of a field
(tests/engine/test_envstep.py pins how few are left). So they allocate nothing: copies go
element by element.

They compute exactly what the step-by-step loop of `rounds.run_rounds` computes (the same
kernels of `kernels`, in the same order, on the same arrays: `world.Worlds.push`, then
`step.step`'s observation and reward).
"""

from __future__ import annotations

from collections import namedtuple

from . import kernels
from .chipmunk import IO_MAIN, IO_SLOTS, push_in_c, rotations
from .jitcache import unrefcounted
from .layout import to_slots, unpack

Env = namedtuple("Env", "ptrs bodies rotation records force torque slot_records world_at poses slot_poses offsets slot "
                        "box_xy box_angle goal_xy obstacles wrench_force wrench_torque angle_old push "
                        "code hit directions distance code2 hit2 directions2 distance2 "
                        "reward psi terms goal steps ret ended contacts")
"""The arrays one fused step reads and writes: the Worlds' own (the C pointers of its calls
and boxes, the boxes' rotations, poses, records, scene), the observation the robots act on
(code, hit, directions, distance) and the next one (…2), the outcome (reward, psi, terms,
goal) and the round tallies."""

Params = namedtuple("Params", "n_in per_world dt radius c_d w1 w2 w3 offset goal_tolerance max_steps half_l half_w "
                              "contact_tolerance off_a off_p count_contacts")
"""The numbers of a fused step: worlds still in the Space, one Space per world or not, the
Config's constants, the pose fields' offsets in a batch read, whether contacts are counted."""


@unrefcounted
def push(env, p, actions, active):
    """`world.Worlds.push`: the robots' net push into the batch records, the records into
    pymunk, two ``cpSpaceStep`` of Δt (of each world's Space, one Space per world), the poses
    back (world-local); the world-frame force into env.push and the pose before the push
    into env.angle_old."""
    rotations(env.ptrs, env.bodies, env.rotation)  # cos and sin of env.box_angle, as Chipmunk has them
    kernels.rotated_push_forces(actions, active, env.rotation, env.wrench_force, env.wrench_torque, env.force,
                                env.torque)
    n = env.box_xy.shape[0]
    poses = env.poses
    if p.per_world:  # one Space per world: each world still in the physics, on its own
        for b in range(n):
            if env.slot[b] >= 0:
                push_in_c(env.ptrs, b, IO_MAIN, p.dt)
    else:
        io = IO_MAIN
        if p.n_in < n:  # some worlds retired: the records go in the Space's body order
            io, poses = IO_SLOTS, env.slot_poses
            to_slots(env.records, env.world_at, p.n_in, env.slot_records)
        push_in_c(env.ptrs, 0, io, p.dt)
    for b in range(n):
        env.angle_old[b] = env.box_angle[b]
    # in place: a retired world's pose is its own old pose
    unpack(poses, p.off_a, p.off_p, env.offsets, env.slot, env.force, env.box_xy, env.box_angle, env.box_xy,
            env.box_angle, env.push)


@unrefcounted
def env_step(env, p, actions, active):
    """`step.step` on the fused arrays: push, then `observe_step`. Returns the number of
    non-finite worlds."""
    push(env, p, actions, active)
    return observe_step(env, p)


@unrefcounted
def observe_step(env, p):
    """The rest of `step.step` after the push: observe into the …2 arrays, eq. (5) with ψ from
    the observation acted on, goal flags. Returns the number of non-finite worlds (then the
    caller stops at once, as `kernels.observe_worlds` does)."""
    bad = kernels.observe(env.box_xy, env.box_angle, env.goal_xy, env.obstacles, p.radius, env.slot,
                          env.code2, env.hit2, env.directions2)
    if bad:
        return bad
    kernels.goal_distance(env.box_xy, env.goal_xy, env.distance2)
    kernels.psi_and_reward(env.push, env.directions, env.hit, env.distance, env.distance2, env.angle_old,
                           env.box_angle, p.c_d, p.w1, p.w2, p.w3, p.offset, env.reward, env.psi, env.terms)
    for b in range(env.goal.shape[0]):
        env.goal[b] = env.distance2[b] <= p.goal_tolerance
    return 0


@unrefcounted
def after_learning(env, p, active):
    """The step's tally (`kernels.tally`), the contact count of an evaluation, and the next
    observation becomes the one acted on. Returns how many rounds ended."""
    n_ended = kernels.tally(active, env.goal, env.reward, env.steps, env.ret, p.max_steps, env.ended)
    if p.count_contacts:
        kernels.count_contacts(env.box_xy, env.box_angle, env.obstacles, p.half_l, p.half_w, p.contact_tolerance,
                               env.steps, env.contacts)
    for b in range(env.code.shape[0]):
        env.code[b] = env.code2[b]
        env.distance[b] = env.distance2[b]
        for j in range(env.hit.shape[1]):
            env.hit[b, j] = env.hit2[b, j]
            env.directions[b, j] = env.directions2[b, j]
    return n_ended
