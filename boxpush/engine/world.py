"""The box-pushing world (Sec. IV-V) on pymunk, batched: many independent worlds in one Space.

Physics (decisions, see ``DECISIONS.md``):

* The box is a 120×80 pymunk body, held by planar friction with the floor: a pivot and a
  gear joint to the static body (`layout.new_box`).
* Robots are contact points (drawn as circles of radius 2). Action a_k of a robot is a push
  of `push_force` along the inward normal of a face at a fixed contact point; the sum of
  the pushes is applied to the box as a force at its centre and a torque (`actions`, whose
  names this module re-exports, as it does `randommap.random_map`).
* One paper step is one push of duration Δt (`Config.dt`). Pushes are quasi-static: the
  box starts each push at rest. A push is two pymunk steps of Δt: in the first the robots'
  force, less what friction holds, becomes velocity; in the second the box moves with it
  (and collides) while friction brings it back towards rest.
* Walls and obstacles (static circles) stop the box through pymunk's collisions.

Results version 1 (the default): worlds sit side by side in one `pymunk.Space`,
``WORLD_SPACING`` apart along x, and are driven with `pymunk.batch` (one call sets the
pushes of all boxes, one call reads all poses), which is what makes stepping hundreds of
worlds cheap. Results version 2 (``BOXPUSH_RESULTS_VERSION=2``, `version`): each world in a
Space of its own, at the origin, driven with the same calls once per world, so that no world
touches another's arithmetic or contact order and a seed's results do not depend on its
batch (docs/decisions.md, "Engine").

Fixed cost per step (docs/speed.md): the batch reads and writes call pymunk.batch's own C
iterators with buffers and call records made once, and ``cpSpaceStep`` is called without
`pymunk.Space.step`'s Python wrapper (its locking and deferred adds serve callbacks, which
these worlds do not use). Those calls are pymunk's private API, and all of it is behind one
door, `boxpush.engine.chipmunk`; with ``BOXPUSH_FUSED=0`` the Worlds use pymunk's public API
instead (`pymunk.batch`, `Space.step`), which makes the same C calls in the same order, so
neither changes what the physics computes. Training and test rounds make these same calls
from compiled code (`boxpush.engine.fused`, `Worlds.c_calls`); `push` is the step-by-step form,
which the renderer, traces and the env use.

The batched world, its scenes, its reset and its observation share the layout of the pymunk
Space(s) (slots, offsets, bodies, batch records) under both results versions, so they stay
together; what a world is made of (its box and joints, the batch buffers and the compiled
unpacking of the reads: `layout`, whose `unpack` and `to_slots` this module re-exports), the
actions' geometry (`actions`), the random scenes (`randommap`) and the private pymunk calls
(`engine.chipmunk`) are modules of their own.
"""

from __future__ import annotations

import numpy as np
import pymunk

from ..config import Config, Map
from . import chipmunk, kernels, layout
from .actions import ACTION_LAYOUT as ACTION_LAYOUT  # re-exported: imported from here across the package
from .actions import ACTION_NAMES as ACTION_NAMES
from .actions import N_ACTIONS as N_ACTIONS
from .actions import action_geometry as action_geometry
from .actions import action_wrenches
from .actions import push_wrench as push_wrench
from .actions import rotate as rotate
from .layout import to_slots as to_slots
from .layout import unpack as unpack
from .randommap import MAX_START_GOAL_TRIES as MAX_START_GOAL_TRIES
from .randommap import random_map as random_map
from .version import ONE_SPACE_PER_WORLD

WORLD_SPACING = 2048.0  # arena units between the origins of neighbouring worlds
CONTACT_TOLERANCE = 0.5
"""A box closer than this to an obstacle disc is in contact with it (arena units): pymunk
leaves a resting contact at a gap of a fraction of a unit (measured in tests/engine/test_world.py)."""
_PARK_Y = -4096.0  # unused obstacle slots are parked here, far outside every arena


class Worlds:
    """`n_worlds` independent box-pushing worlds: in one pymunk Space (results version 1) or
    each in a Space of its own (version 2, `version.ONE_SPACE_PER_WORLD`).

    Poses are kept in world-local coordinates (origin at each arena's lower-left corner):
    ``box_xy`` (B, 2), ``box_angle`` (B,), ``goal_xy`` (B, 2), ``obstacles`` (B, M, 3) with
    NaN rows for unused obstacle slots. ``spaces`` are the pymunk Spaces (one, or one per
    world); ``space`` is the one Space of version 1 (None in version 2).
    """

    def __init__(self, config: Config, n_worlds: int, max_obstacles: int | None = None,
                 one_space_per_world: bool = ONE_SPACE_PER_WORLD):
        self.config = config
        self.n = n_worlds
        if max_obstacles is None:
            max_obstacles = max(config.n_obstacles_train[1], len(config.map.obstacles) if config.map else 0)
        self.max_obstacles = max_obstacles
        self.per_world = one_space_per_world
        self.offsets = np.zeros((n_worlds, 2))
        if not self.per_world:
            self.offsets[:, 0] = np.arange(n_worlds) * WORLD_SPACING
        # One Space, or one per world; each world's static shapes (walls, then its obstacle
        # slots) are made once, its box (body, shape, friction joints) anew by `_fill`
        self.spaces: list[pymunk.Space] = []
        self._walls: list[list[pymunk.Segment]] = []
        self.obstacle_shapes: list[list[pymunk.Circle]] = []
        w, h = config.arena_size
        for k in range(n_worlds):
            if self.per_world or k == 0:
                self.spaces.append(pymunk.Space())
                self.spaces[-1].iterations = 10
            static, ox = self.spaces[-1].static_body, float(self.offsets[k, 0])
            corners = [(ox, 0), (ox + w, 0), (ox + w, h), (ox, h)]
            self._walls.append([pymunk.Segment(static, a, b, 1.0) for a, b in zip(corners, corners[1:] + corners[:1])])
            self.obstacle_shapes.append([pymunk.Circle(static, 1.0, self._parked(k, j)) for j in range(max_obstacles)])
        self._fill()
        self.space = None if self.per_world else self.spaces[0]
        rows = [[row] for row in self.obstacle_shapes] if self.per_world else [self.obstacle_shapes]
        self._calls = [chipmunk.space_calls(space, r) for space, r in zip(self.spaces, rows)]
        self.box_xy = np.zeros((n_worlds, 2))
        self.box_angle = np.zeros(n_worlds)
        self.goal_xy = np.zeros((n_worlds, 2))
        self.obstacles = np.full((n_worlds, max_obstacles, 3), np.nan)
        self._batch_io()
        self._wrenches = action_wrenches(config)
        self._all = np.ones(n_worlds, bool)
        # which row of the batch records and reads holds each world's box (-1: retired), and
        # which world each row holds; in one Space rows follow its body array (`retire`)
        self._slot = np.arange(n_worlds)
        self._world_at = np.arange(n_worlds)
        self._n_in = n_worlds
        self._slot_records = self._slot_io = None
        self._c_calls = self._bodies = None

    def _parked(self, k: int, j: int) -> tuple[float, float]:
        """Where obstacle slot j of world k waits while unused: far below its arena."""
        return float(self.offsets[k, 0]) + self.config.arena_size[0] / 2 + 4 * j, _PARK_Y

    def _fill(self) -> None:
        """Add every world's walls, a new box and its obstacle slots to its Space.

        One `space.add` per Space for everything: it adds the bodies first (the boxes, in
        world order), then shapes and joints in list order, so the shapes' ids and their
        order in the spatial indexes are those of adding them one by one."""
        config = self.config
        w, h = config.arena_size
        self.boxes: list[pymunk.Body] = []
        self._parts: list[tuple] = []
        objects: list = []
        for k in range(self.n):
            space = self.spaces[self._home(k)[0]]
            body, shape, pivot, gear = layout.new_box(config, space, (float(self.offsets[k, 0]) + w / 2, h / 2))
            self.boxes.append(body)
            self._parts.append((shape, gear, pivot, body))  # the order `retire` removes them in
            objects += self._walls[k] + [body, shape, pivot, gear] + self.obstacle_shapes[k]
            if self.per_world or k == self.n - 1:
                space.add(*objects)
                objects = []

    def reset(self) -> None:
        """Make these Worlds what new ones would be, to the bit, keeping their Spaces and static
        shapes (building them was most of a one-round chunk's cost at batch 1).

        Chipmunk keeps state from step to step: cached contacts (arbiters) and their
        impulses, the joints' accumulated impulses, each body's bias velocity, and the
        spatial indexes, whose trees and pair caches depend on the order shapes were added
        and moved in. So everything leaves the Space, which drops the arbiters and empties
        the indexes; the obstacle slots are parked again; and every world gets a new box
        and new joints, added with its walls and slots in the order of a Space built anew
        (`_fill`), which rebuilds the indexes as they were. What is left differs from a new
        Space only in numbers no step reads as a value: the step and shape-id counters (which
        stamps and hash keys are compared or looked up with, never computed with) and the
        previous time step (which scales cached impulses, here all zero).
        tests/engine/test_world.py compares a reset Worlds with new ones step by step."""
        for k in range(self.n):
            for j, circle in enumerate(self.obstacle_shapes[k]):
                circle.unsafe_set_offset(self._parked(k, j))
                circle.unsafe_set_radius(1.0)
        for space in self.spaces:
            space.remove(*space.shapes, *space.constraints, *space.bodies)
            chipmunk.forget_removed(space)
        self._fill()
        for a in (self.box_xy, self.box_angle, self.goal_xy, self._records, self._poses):
            a.fill(0.0)
        self.obstacles.fill(np.nan)
        self._slot[:] = self._world_at[:] = np.arange(self.n)
        self._n_in = self.n
        if self._slot_io is not None:  # the pointer table names the body-order I/O, which goes
            self._c_calls = None
        self._slot_records = self._slot_io = None
        self._bodies = None  # new boxes: `c_calls` reads their pointers again

    def _batch_io(self) -> None:
        """The pymunk.batch buffers: the pushes we write (`_records`) and the poses we read, both
        indexed by world (`layout.batch_buffers`)."""
        n = self.n
        io = layout.batch_buffers(self.spaces, n, self.per_world)
        self._records, self._poses, self._ios = io.records, io.poses, io.ios
        self._set_fields, self._get_fields = io.set_fields, io.get_fields
        self._off_f, self._off_t, self._off_a, self._off_p = io.off_force, io.off_torque, io.off_angle, io.off_pos
        self._force = self._records[:n, self._off_f:self._off_f + 2]  # views the kernel fills
        self._torque = self._records[:n, self._off_t]

    def _home(self, k: int) -> tuple[int, int]:
        """(Space, row of its SpaceCalls' circles) of world k."""
        return (k, 0) if self.per_world else (0, k)

    def retire(self, k: int) -> None:
        """Take world k's box out of the physics for good: a world that has done all its rounds
        then costs nothing while the others finish (its pose stays as it was).

        One Space per world: its Space is no longer stepped. One Space: its box, shape and
        joints are removed, and the other worlds compute exactly what they would have
        (tests/engine/test_world.py and the golden battery pin it): worlds share only the static
        body, which no impulse moves; each box's contacts are found and solved in the same
        relative order; and the gear joint goes before the pivot, so that Chipmunk's
        swap-with-last removal keeps every other world's (pivot, gear) pair in its order.
        Chipmunk's body array also swaps its last body into the freed place, which
        `_world_at` and `_slot` follow.
        """
        s = int(self._slot[k])
        if s < 0:
            return
        if self.per_world:
            self._slot[k] = -1
            self._n_in -= 1
            return
        for part in self._parts[k]:
            self.space.remove(part)
        last = self._n_in - 1
        moved = int(self._world_at[last])
        self._world_at[s], self._slot[moved], self._slot[k] = moved, s, -1
        self._n_in = last
        if self._slot_io is None:
            self._slot_records = np.zeros_like(self._records)
            self._slot_io = chipmunk.body_io(self.space, self._set_fields, self._slot_records, self._get_fields,
                                             self.n + 1)
        self._slot_records[last] = 0.0  # the static body's record, which pymunk.batch walks last

    def c_calls(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What `fused` needs to make `push`'s C calls from compiled code (`chipmunk.push_in_c`):
        the pointer tables `chipmunk.c_calls`, one row per Space (S, 16), and the pose buffers
        of the world-order and body-order reads. Valid while these Worlds live; only with the
        compiled loop on (`chipmunk.FUSED`). The table outlives a `reset` (the Spaces and
        their I/O stay), unless it named the body-order I/O, which a reset drops; the boxes'
        pointers are read anew after one."""
        if self._c_calls is None or (self._slot_io is not None and not self._c_calls[0][0, chipmunk.IO_SLOTS]):
            slot_io = self._slot_io
            ptrs = np.stack([chipmunk.c_calls(calls, io, slot_io) for calls, io in zip(self._calls, self._ios)])
            poses = self._poses if self.per_world else self._ios[0].buffer
            self._c_calls = (ptrs, poses, slot_io.buffer if slot_io is not None else poses)
        if self._bodies is None:
            self._bodies, self._rotation = chipmunk.body_addresses(self.boxes), np.zeros((self.n, 2))
        return self._c_calls

    def fused_arrays(self) -> tuple[dict, dict]:
        """The Worlds' own arrays a fused step reads and writes (`envstep.Env`'s first fields),
        with `c_calls`' addresses and pose buffers, the boxes' C pointers and a row per box for
        their rotations (`chipmunk.rotations`), and the numbers it needs (`envstep.Params`:
        worlds still in the Space, one Space per world or not, the pose fields' offsets in a
        batch read)."""
        ptrs, poses, slot_poses = self.c_calls()
        slot_records = self._slot_records if self._slot_records is not None else self._records
        return dict(ptrs=ptrs, bodies=self._bodies, rotation=self._rotation, records=self._records,
                    force=self._force, torque=self._torque, slot_records=slot_records, world_at=self._world_at,
                    poses=poses, slot_poses=slot_poses,
                    offsets=self.offsets, slot=self._slot, box_xy=self.box_xy, box_angle=self.box_angle,
                    goal_xy=self.goal_xy, obstacles=self.obstacles, wrench_force=self._wrenches[0],
                    wrench_torque=self._wrenches[1]), dict(n_in=self._n_in, per_world=self.per_world,
                                                           off_a=self._off_a, off_p=self._off_p)

    def batch_io(self) -> dict:
        """What `push` exchanges with pymunk.batch, for tests that check it against pymunk.batch:
        the I/O of each Space (`chipmunk.body_io`: one, or one per world under results version
        2), the records, their torque column (a view) and the body fields it sets and gets."""
        return dict(ios=self._ios, records=self._records, torque=self._torque, set_fields=self._set_fields,
                    get_fields=self._get_fields)

    @property
    def retired(self) -> np.ndarray:
        """(B,) whether each world's box has been taken out of the physics (`retire`)."""
        return self._slot < 0

    @property
    def slots(self) -> np.ndarray:
        """(B,) each world's row in the batch records, negative once retired. The Worlds' own
        array, read every step (a read-only view would cost a microsecond a step): do not write."""
        return self._slot

    def place(self, k: int, scene: Map) -> None:
        """Put world k into a scene: box pose, goal and obstacles (unused slots parked)."""
        if len(scene.obstacles) > self.max_obstacles:
            raise ValueError(f"scene has {len(scene.obstacles)} obstacles; world holds {self.max_obstacles}")
        ox, oy = float(self.offsets[k, 0]), float(self.offsets[k, 1])
        if self._slot[k] < 0:
            raise ValueError(f"world {k} is retired: it has left the Space")
        space, row = self._home(k)
        body = self.boxes[k]
        body.position = (ox + scene.box_xy[0], oy + scene.box_xy[1])
        body.angle = scene.box_angle
        body.velocity = (0, 0)
        body.angular_velocity = 0
        self.spaces[space].reindex_shapes_for_body(body)
        n_obs = len(scene.obstacles)
        self.obstacles[k] = np.nan
        if n_obs:
            self.obstacles[k, :n_obs] = scene.obstacles
        # Circle.unsafe_set_offset / unsafe_set_radius / Space.reindex_shape (their C calls:
        # `chipmunk`); every slot is reindexed, in order, as always (the static index's stamps
        # count reindexes, and the next step reads them)
        move = self._calls[space].move_circle
        for j in range(self.max_obstacles):
            if j < n_obs:
                x, y, r = scene.obstacles[j]
                move(row, j, (ox + x, oy + y), r)
            else:
                move(row, j, self._parked(k, j), 1.0)
        self.box_xy[k] = scene.box_xy
        self.box_angle[k] = scene.box_angle
        self.goal_xy[k] = scene.goal_xy

    def move_obstacle(self, k: int, j: int, obstacle: tuple[float, float, float]) -> None:
        """Put obstacle j of world k at (x, y, r), world-local, without rebuilding the Space:
        the dynamic world's turnover (`engine.dynamic`). Its slot's circle is moved and
        reindexed (`chipmunk.SpaceCalls.move_circle`), and the kernels' ``obstacles`` row follows."""
        space, row = self._home(k)
        x, y, r = obstacle
        self._calls[space].move_circle(row, j, (float(self.offsets[k, 0]) + x, float(self.offsets[k, 1]) + y), r)
        self.obstacles[k, j] = obstacle

    def push(self, actions: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """One step: every robot pushes for Δt. actions (B, n) ints; inactive worlds rest.

        Returns the net force in the world frame (B, 2), which ψ of eq. (4) needs.
        """
        # the robots' net push, written straight into the pymunk.batch records; their
        # velocity fields stay zero from __init__ (quasi-static: each push starts from rest)
        kernels.push_forces(actions, self._all if active is None else active, self.box_angle,
                            self._wrenches[0], self._wrenches[1], self._force, self._torque)
        # pymunk moves bodies with the velocity of the previous step before it applies forces,
        # so a push is two steps: the first turns the force (less friction) into velocity,
        # the second, with the robots' forces cleared, moves the box and lets friction act.
        dt = self.config.dt
        if self.per_world:  # each world still in the physics: its records in, two steps, its poses out
            for k in np.flatnonzero(self._slot >= 0):
                io, calls = self._ios[k], self._calls[k]
                io.write()
                calls.step(dt)
                calls.step(dt)
                io.read()
            poses = self._poses
        else:
            io = self._ios[0]
            if self._n_in < self.n:  # some worlds retired: the records go in the Space's body order
                io = self._slot_io
                to_slots(self._records, self._world_at, self._n_in, self._slot_records)
            io.write()
            self._calls[0].step(dt)
            self._calls[0].step(dt)
            poses = io.read()
        # new arrays each push: callers keep the pose from before the push (ψ, eq. 3)
        old_xy, old_angle = self.box_xy, self.box_angle
        self.box_xy, self.box_angle = np.empty((self.n, 2)), np.empty(self.n)
        force = np.empty((self.n, 2))
        unpack(poses, self._off_a, self._off_p, self.offsets, self._slot, self._force, old_xy, old_angle,
                self.box_xy, self.box_angle, force)
        return force

    def goal_distance(self) -> np.ndarray:
        """Distance from each box centre to its goal (B,)."""
        out = np.empty(self.n)
        kernels.goal_distance(self.box_xy, self.goal_xy, out)
        return out

    def in_contact(self, tolerance: float = CONTACT_TOLERANCE) -> np.ndarray:
        """Whether each box touches an obstacle now (B,) bool: its gap to some obstacle disc
        is at most `tolerance` (pymunk resolves a collision to a gap of about zero)."""
        out = np.empty(self.n, bool)
        kernels.box_contacts(self.box_xy, self.box_angle, self.obstacles, self.config.box_size[0] / 2,
                             self.config.box_size[1] / 2, float(tolerance), out)
        return out

    def count_contacts(self, steps: np.ndarray, count: np.ndarray, tolerance: float = CONTACT_TOLERANCE) -> None:
        """count += `in_contact()` where steps > 0, in place, in one compiled call."""
        kernels.count_contacts(self.box_xy, self.box_angle, self.obstacles, self.config.box_size[0] / 2,
                               self.config.box_size[1] / 2, float(tolerance), steps, count)

    def box_corners(self) -> np.ndarray:
        """Corners of every box in world-local coordinates (B, 4, 2), for tests and drawing."""
        hx, hy = self.config.box_size[0] / 2, self.config.box_size[1] / 2
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        c, s = np.cos(self.box_angle)[:, None], np.sin(self.box_angle)[:, None]
        x = c * local[None, :, 0] - s * local[None, :, 1]
        y = s * local[None, :, 0] + c * local[None, :, 1]
        return np.stack([x, y], axis=-1) + self.box_xy[:, None, :]
