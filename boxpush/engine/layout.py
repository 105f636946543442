"""What a `world.Worlds` is made of in pymunk: each world's box with its friction joints
(`new_box`), the buffers of the pymunk.batch records and reads (`batch_buffers`), and the
compiled helpers that put the records in a Space's body order (`to_slots`) and unpack the
reads into world-local poses (`unpack`).

Planar friction with the floor uses pymunk's top-down idiom: a `PivotJoint` and a `GearJoint`
from the static body to the box with ``max_bias = 0``; their ``max_force`` is the sliding
friction c_f·m·g and the spin friction c_t·m·g·r (`Config.friction_force`,
`Config.friction_torque`).

What crosses: `world` builds and resets its Worlds with `new_box` and `batch_buffers` (the
order of adding, removing and placing, which the physics depends on, stays there), and
re-exports `unpack` and `to_slots`, which `Worlds.push` and the fused step (`envstep`) call.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pymunk
import pymunk.batch as pb

from ..config import Config
from . import chipmunk
from .jitcache import njit


def new_box(config: Config, space: pymunk.Space, position: tuple[float, float]) -> tuple:
    """A new box for `space` at `position`, at rest: (body, shape, pivot, gear), not yet added."""
    bw, bh = config.box_size
    body = pymunk.Body(config.box_mass, pymunk.moment_for_box(config.box_mass, (bw, bh)))
    body.position = position
    shape = pymunk.Poly.create_box(body, (bw, bh))
    pivot = pymunk.PivotJoint(space.static_body, body, (0, 0), (0, 0))
    pivot.max_bias = 0  # friction only, no positional correction
    pivot.max_force = config.friction_force
    gear = pymunk.GearJoint(space.static_body, body, 0.0, 1.0)
    gear.max_bias = 0
    gear.max_force = config.friction_torque
    # preStep clamps the bias 1 - pow(error_bias, dt) scales to max_bias = 0, so no number
    # changes (docs/speed.md); at 0 glibc's pow returns at once: 4 pows a world-step less
    pivot.error_bias = gear.error_bias = 0.0
    return body, shape, pivot, gear


class BatchBuffers(NamedTuple):
    """The pymunk.batch buffers of a Worlds (`batch_buffers`): the records of the pushes written
    (velocity, angular velocity, force, torque), the array the pose reads (angle, position)
    land in, each Space's I/O (`chipmunk.body_io`), the two field sets and the offsets of the
    force, torque, angle and position in a record."""

    records: np.ndarray
    poses: np.ndarray
    ios: list
    set_fields: pb.BodyFields
    get_fields: pb.BodyFields
    off_force: int
    off_torque: int
    off_angle: int
    off_pos: int


def batch_buffers(spaces: list[pymunk.Space], n: int, per_world: bool) -> BatchBuffers:
    """The buffers of n worlds in `spaces` (one, or one per world with `per_world`).

    pymunk.batch walks a Space's dynamic bodies (the boxes, in the order added) and then
    its static body, so a Space's records hold one record more than it has boxes. One
    Space: rows 0..B-1 are the boxes, row B the static body. One Space per world: row b
    holds world b's two records (its box's, then its static body's) side by side, and
    its pose reads land in row b of one array, so both are indexed by world."""
    set_fields = pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY | pb.BodyFields.FORCE | pb.BodyFields.TORQUE
    lay = pb.get_body_layout(set_fields)
    stride = lay.float_stride
    off_force, off_torque = lay[pb.BodyFields.FORCE][0], lay[pb.BodyFields.TORQUE][0]
    get_fields = pb.BodyFields.ANGLE | pb.BodyFields.POSITION
    lay = pb.get_body_layout(get_fields)
    off_angle, off_pos = lay[pb.BodyFields.ANGLE][0], lay[pb.BodyFields.POSITION][0]
    if per_world:
        get_stride = lay.float_stride
        records = np.zeros((n, 2 * stride))
        poses = np.zeros((n, 3 * get_stride))  # each world's 2 records and pymunk's spare one
        ios = [chipmunk.body_io(space, set_fields, records[k], get_fields, 2, poses[k].reshape(3, get_stride))
               for k, space in enumerate(spaces)]
    else:
        records = np.zeros((n + 1, stride))
        ios = [chipmunk.body_io(spaces[0], set_fields, records, get_fields, n + 1)]
        poses = ios[0].poses
    return BatchBuffers(records, poses, ios, set_fields, get_fields, off_force, off_torque, off_angle, off_pos)


@njit
def unpack(poses, off_angle, off_pos, offsets, slot, records_force, old_xy, old_angle, box_xy, box_angle, force):
    """World-local poses from the batch read, and a copy of the pushes: into box_xy (B, 2),
    box_angle (B,) and force (B, 2). World b's pose is row slot[b] of the read; a retired
    world (slot -1) keeps its pose (old_xy, old_angle)."""
    for b in range(box_xy.shape[0]):
        s = slot[b]
        if s >= 0:
            box_angle[b] = poses[s, off_angle]
            box_xy[b, 0] = poses[s, off_pos] - offsets[b, 0]
            box_xy[b, 1] = poses[s, off_pos + 1] - offsets[b, 1]
        else:
            box_angle[b] = old_angle[b]
            box_xy[b, 0] = old_xy[b, 0]
            box_xy[b, 1] = old_xy[b, 1]
        force[b, 0] = records_force[b, 0]
        force[b, 1] = records_force[b, 1]


@njit
def to_slots(records, world_at, n_in, out):
    """out[i] = records[world_at[i]] for the first n_in rows: the pushes in the Space's body order."""
    for i in range(n_in):
        out[i, :] = records[world_at[i], :]
