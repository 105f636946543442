"""pymunk's internals behind one door: every private pymunk or Chipmunk access of boxpush.

Why: a step's calls into pymunk cost more in pymunk's Python wrappers than in the physics
(docs/speed.md), so the engine calls Chipmunk's C functions itself: `BodyIO` drives
pymunk.batch's own C iterators with call records made once (``Buffer._float_arr``,
``pmBatchedData``), `SpaceCalls` calls ``cpSpaceStep`` and the circle setters on the Space's
C pointer (``Space._space``, ``Shape._shape``), and `push_in_c` makes the same calls from
compiled code through their addresses (numba cannot call a cffi function that takes an
opaque struct pointer, so `_call_p_d` and `_call_ppp` call an address directly); `rotations`
reads each box's rotation from Chipmunk (``cpBodyGetRotation`` on ``Body._body``), the cos
and sin of its angle that Chipmunk computed when it last moved it, so that the fused step
does not compute them again. Nothing of
this is pymunk's documented API: it was written against pymunk 7.4 (the pin in
pyproject.toml), and `check_layout` refuses, with a clear error, a pymunk whose C layout
differs from what the compiled loop writes.

The switch: ``BOXPUSH_FUSED=0`` in the environment (read once, when this module is first
imported) turns all of it off. The engine then uses pymunk's public API only
(`PublicBodyIO`: `pymunk.batch.set_space_bodies` / `get_space_bodies`; `PublicSpaceCalls`:
`Space.step`, `Circle.unsafe_set_offset` / `unsafe_set_radius`, `Space.reindex_shape`) and
the step-by-step loop of `rounds.run_rounds`, and never imports ``pymunk._chipmunk_cffi``.
The C functions called are the same, in the same order, so the numbers are the same to the
bit (tests/engine/test_chipmunk.py runs every built-in learner both ways); it is just slower.
``BOXPUSH_FUSED=1`` (or unset) is the default. Under either results version
(`version`): with one Space per world, the same calls are made on each world's Space.
"""

from __future__ import annotations

import os

import numpy as np
import pymunk
import pymunk.batch as pb
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from .jitcache import njit

SWITCH = "BOXPUSH_FUSED"


class PymunkMismatch(ImportError):
    """The installed pymunk's C layout is not the one boxpush's compiled loop was written for."""


def read_switch(environ=os.environ) -> bool:
    """Whether the compiled loop may call Chipmunk directly: ``BOXPUSH_FUSED`` "1" or unset
    (yes), "0" (no, pymunk's public API only); anything else is refused by name."""
    value = environ.get(SWITCH, "1").strip()
    if value not in ("0", "1"):
        raise ValueError(f"{SWITCH} = {value!r} is invalid: must be 0 (pymunk's public API) or 1 (the default)")
    return value == "1"


FUSED = read_switch()
"""Read once, at import: the compiled loop and the direct C calls are on."""


def check_layout(ffi, lib) -> None:
    """Refuse a pymunk whose C side is not what this module relies on (pymunk 7.4): the
    batch iterators, the call record's fields, and a 4-byte ``num`` in ``pmFloatArray``
    (`_store_int` writes a C int there). A real check (never an ``assert``, which
    ``python -O`` drops): `PymunkMismatch` names what differs."""
    found = f"pymunk {pymunk.version}"
    advice = f"boxpush is tested with pymunk 7.4; install it, or set {SWITCH}=0 to use pymunk's public API only"
    try:
        for name in ("pmSpaceBodySetIteratorFuncBatched", "pmSpaceBodyGetIteratorFuncBatched", "cpSpaceStep",
                     "cpSpaceEachBody", "cpBodyGetRotation"):
            ffi.addressof(lib, name)
        fields = dict(ffi.typeof("pmFloatArray").fields)
        call = {name for name, _ in ffi.typeof("pmBatchedData").fields}
        num = ffi.sizeof(fields["num"].type)
    except (AttributeError, KeyError, TypeError, ffi.error) as e:
        raise PymunkMismatch(f"{found} lacks a C symbol or field boxpush calls ({e}); {advice}") from None
    if num != 4:
        raise PymunkMismatch(f"{found}: pmFloatArray.num is {num} bytes, not the 4-byte int boxpush's compiled "
                             f"loop writes; {advice}")
    if not {"fields", "floatArray", "intArray"} <= call:
        raise PymunkMismatch(f"{found}: pmBatchedData has fields {sorted(call)}, not fields, floatArray and "
                             f"intArray; {advice}")


if FUSED:
    from pymunk._chipmunk_cffi import ffi, lib

    check_layout(ffi, lib)
    _SET_BODIES = ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched")
    _GET_BODIES = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
    _NUM = ffi.offsetof("pmFloatArray", "num")
else:
    ffi = lib = None


def _borrow(pointer):
    """A plain C pointer to what a pymunk object owns, which does not keep it alive.

    pymunk frees a Space's C objects when its Python objects die, in an order that it
    relies on. An extra owning reference from here changes that order: the C space could
    outlive its shapes' Python objects, and the garbage collector, run by another thread,
    could then free a shape while the space removes it (removed twice: chipmunk aborts;
    seen in the thread-pool sweep tests). The Worlds own the pymunk objects, so these
    pointers are valid whenever the Worlds use them.
    """
    return ffi.cast(ffi.typeof(pointer), pointer)


def _address(pointer) -> int:
    """The address a cffi pointer holds, as an int (for compiled code: `push_in_c`)."""
    return int(ffi.cast("uintptr_t", pointer))


class BodyIO:
    """`pymunk.batch.set_space_bodies` and `get_space_bodies` on fixed numpy buffers.

    pymunk.batch allocates a call record on every call and reads into its own growing
    array, which `np.frombuffer` then has to wrap; at batch 10 that was ~10 µs a step. Here
    the call records are made once and the poses land in `poses`, a numpy array. pymunk's
    array reallocates when fewer than three slots are left after a push, so `poses` has one
    spare record: with the space's body count fixed (the boxes and the static body), it
    never reallocates our memory. `poses` may be given: a C-contiguous (n_bodies + 1, stride)
    view of a larger array (one Space per world: each world's reads land in its row).
    """

    def __init__(self, space: pymunk.Space, set_fields, set_records: np.ndarray, get_fields, n_bodies: int,
                 poses: np.ndarray | None = None):
        self._space = _borrow(space._space)
        self._set_buf = pb.Buffer()
        self._set_buf.set_float_buf(set_records.reshape(-1))
        self._set_array, self._set_len = self._set_buf._float_arr, set_records.size
        self._set_call = self._call(set_fields, self._set_buf)
        self._poses = _pose_buffer(get_fields, n_bodies + 1, poses)
        self.poses = self._poses[:n_bodies]
        self._get_buf = pb.Buffer()
        self._get_buf.set_float_buf(self._poses.reshape(-1))
        self._get_array = self._get_buf._float_arr
        self._get_call = self._call(get_fields, self._get_buf)

    def addresses(self) -> list[int]:
        """For `push_in_c`: set call record, the set array's ``num``, its length, get call
        record, the get array's ``num``."""
        return [_address(self._set_call), _address(self._set_array) + _NUM, self._set_len,
                _address(self._get_call), _address(self._get_array) + _NUM]

    @property
    def buffer(self) -> np.ndarray:
        """The array the reads land in (one spare record: `fused` reads its rows)."""
        return self._poses

    @staticmethod
    def _call(fields, buf):
        data = ffi.new("pmBatchedData *")
        data.fields = fields.value
        data.floatArray = buf._float_arr
        data.intArray = buf._int_arr
        return data

    def write(self) -> None:
        """Set every body's fields from the records (as `pymunk.batch.set_space_bodies`)."""
        self._set_array.num = 0  # the set iterator reads from slot 0 on
        lib.cpSpaceEachBody(self._space, _SET_BODIES, self._set_call)
        self._set_array.num = self._set_len

    def read(self) -> np.ndarray:
        """Every body's fields (n_bodies, stride), read into `poses` (as `get_space_bodies`)."""
        self._get_array.num = 0
        lib.cpSpaceEachBody(self._space, _GET_BODIES, self._get_call)
        return self.poses


def _pose_buffer(get_fields, n_records: int, poses: np.ndarray | None) -> np.ndarray:
    """The (n_records, stride) array the reads land in: `poses` checked, or a new one."""
    shape = (n_records, pb.get_body_layout(get_fields).float_stride)
    if poses is None:
        return np.zeros(shape)
    if poses.shape != shape or poses.dtype != np.float64 or not poses.flags.c_contiguous:
        raise ValueError(f"pose buffer {poses.shape} {poses.dtype}: must be C-contiguous float64 {shape}")
    return poses


class PublicBodyIO:
    """`BodyIO` on pymunk's public batch API: `pymunk.batch.set_space_bodies` from the
    records, `get_space_bodies` into a pymunk buffer, copied into `poses`."""

    def __init__(self, space: pymunk.Space, set_fields, set_records: np.ndarray, get_fields, n_bodies: int,
                 poses: np.ndarray | None = None):
        self._space, self._set_fields, self._get_fields = space, set_fields, get_fields
        self._set_buf = pb.Buffer()
        self._set_buf.set_float_buf(set_records.reshape(-1))  # kept, not copied: writes to the records reach it
        self.poses = _pose_buffer(get_fields, n_bodies + 1, poses)[:n_bodies]
        self._get_buf = pb.Buffer()

    def write(self) -> None:
        """Set every body's fields from the records."""
        pb.set_space_bodies(self._space, self._set_fields, self._set_buf)

    def read(self) -> np.ndarray:
        """Every body's fields (n_bodies, stride), copied into `poses`."""
        self._get_buf.clear()
        pb.get_space_bodies(self._space, self._get_fields, self._get_buf)
        self.poses[:] = np.frombuffer(self._get_buf.float_buf(), dtype=np.float64).reshape(self.poses.shape)
        return self.poses


class SpaceCalls:
    """``cpSpaceStep`` and the C calls of scene placement on one Space, without pymunk's
    Python wrappers (`Space.step`'s locking and deferred adds serve callbacks, which these
    worlds do not use)."""

    def __init__(self, space: pymunk.Space, circles: list[list[pymunk.Circle]]):
        self._cp_space = _borrow(space._space)
        self._circles = [[_borrow(c._shape) for c in row] for row in circles]

    def step(self, dt: float) -> None:
        lib.cpSpaceStep(self._cp_space, dt)

    def move_circle(self, k: int, j: int, offset: tuple[float, float], radius: float) -> None:
        """The C calls of `Circle.unsafe_set_offset`, `unsafe_set_radius` and `Space.reindex_shape`
        on circle j of world k."""
        c = self._circles[k][j]
        lib.cpCircleShapeSetOffset(c, offset)
        lib.cpCircleShapeSetRadius(c, radius)
        lib.cpSpaceReindexShape(self._cp_space, c)

    def addresses(self) -> list[int]:
        """For `push_in_c`: the space, cpSpaceStep, cpSpaceEachBody, the set and get iterators."""
        return [_address(self._cp_space), _address(ffi.addressof(lib, "cpSpaceStep")),
                _address(ffi.addressof(lib, "cpSpaceEachBody")), _address(_SET_BODIES), _address(_GET_BODIES)]


class PublicSpaceCalls:
    """`SpaceCalls` on pymunk's public API."""

    def __init__(self, space: pymunk.Space, circles: list[list[pymunk.Circle]]):
        self._space, self._circles = space, circles

    def step(self, dt: float) -> None:
        self._space.step(dt)

    def move_circle(self, k: int, j: int, offset: tuple[float, float], radius: float) -> None:
        c = self._circles[k][j]
        c.unsafe_set_offset(offset)
        c.unsafe_set_radius(radius)
        self._space.reindex_shape(c)


def forget_removed(space: pymunk.Space) -> None:
    """Let go of the shapes removed from `space` (``Space._removed_shapes``). pymunk keeps them
    alive until its next `Space.step`, for that step's collision callbacks; the engine steps
    with ``cpSpaceStep`` (`SpaceCalls`) and has no callbacks, so without this a Space that
    `world.Worlds.reset` empties would keep every box it ever had."""
    space._removed_shapes.clear()


def body_io(*args) -> BodyIO | PublicBodyIO:
    """The batch I/O of the switch's side (`FUSED`)."""
    return (BodyIO if FUSED else PublicBodyIO)(*args)


def space_calls(*args) -> SpaceCalls | PublicSpaceCalls:
    """The Space's C calls of the switch's side (`FUSED`)."""
    return (SpaceCalls if FUSED else PublicSpaceCalls)(*args)


def c_calls(calls: SpaceCalls, io: BodyIO, slot_io: BodyIO | None) -> np.ndarray:
    """The pointer table `push_in_c` and `rotations` read (uint64): `SpaceCalls.addresses`,
    `BodyIO.addresses` of the world-order I/O and of the body-order one (zeros while there
    is none), then ``cpBodyGetRotation``. Valid while the objects behind them live."""
    if not FUSED:
        raise RuntimeError(f"{SWITCH}=0: the compiled loop, which calls Chipmunk directly, is off")
    ptrs = calls.addresses() + io.addresses() + (slot_io.addresses() if slot_io is not None else [0] * 5)
    return np.array(ptrs + [_address(ffi.addressof(lib, "cpBodyGetRotation"))], np.uint64)


def body_addresses(bodies: list[pymunk.Body]) -> np.ndarray:
    """The C pointers of `bodies` (uint64), for `rotations`; valid while the bodies live."""
    return np.array([_address(_borrow(b._body)) for b in bodies], np.uint64)


# Rows of the pointer table `c_calls` gives.
SPACE, STEP, EACH_BODY, SET_ITER, GET_ITER = 0, 1, 2, 3, 4
IO_MAIN, IO_SLOTS = 5, 10  # then set data, set num, set length, get data, get num
"""Two sets of batch I/O records: in world order, and in the Space's body order once a world
has retired (`world.Worlds.retire`)."""
ROTATION = 15
"""cpBodyGetRotation (`rotations`)."""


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
    """``*(int *)address = value``: the ``num`` field of a pymunk.batch array (`check_layout`)."""
    sig = types.void(types.uint64, types.int64)

    def codegen(context, builder, signature, args):
        where = builder.inttoptr(args[0], ir.IntType(32).as_pointer())
        builder.store(builder.trunc(args[1], ir.IntType(32)), where)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_vect(typingctx, fn, p):
    """Call the C function at address fn as ``cpVect fn(void *p)`` (cpBodyGetRotation): the
    vector's two doubles, as the C ABI returns a struct of two doubles."""
    sig = types.UniTuple(types.float64, 2)(types.uint64, types.uint64)

    def codegen(context, builder, signature, args):
        ptr = ir.IntType(8).as_pointer()
        vect = ir.LiteralStructType([ir.DoubleType(), ir.DoubleType()])
        f = builder.inttoptr(args[0], ir.FunctionType(vect, [ptr]).as_pointer())
        v = builder.call(f, [builder.inttoptr(args[1], ptr)])
        return context.make_tuple(builder, signature.return_type,
                                  [builder.extract_value(v, 0), builder.extract_value(v, 1)])

    return sig, codegen


store_int = _store_int
"""`_store_int` by a public name, for the test that it writes 4 bytes and no more."""


@njit
def push_in_c(ptrs, row, io, dt):
    """`BodyIO.write`, two `SpaceCalls.step` of dt and `BodyIO.read`, from compiled code, on the
    Space of row `row` of the pointer tables (S, 16): the records of I/O set `io` (`IO_MAIN` or
    `IO_SLOTS`) into the Space, the poses out. A row index, not a row: a view would cost an
    atomic reference count up and down per world and step."""
    _store_int(ptrs[row, io + 1], 0)  # the set iterator reads from slot 0 on
    _call_ppp(ptrs[row, EACH_BODY], ptrs[row, SPACE], ptrs[row, SET_ITER], ptrs[row, io])
    _store_int(ptrs[row, io + 1], np.int64(ptrs[row, io + 2]))
    _call_p_d(ptrs[row, STEP], ptrs[row, SPACE], dt)
    _call_p_d(ptrs[row, STEP], ptrs[row, SPACE], dt)
    _store_int(ptrs[row, io + 4], 0)
    _call_ppp(ptrs[row, EACH_BODY], ptrs[row, SPACE], ptrs[row, GET_ITER], ptrs[row, io + 3])


@njit
def rotations(ptrs, bodies, out):
    """Each body's rotation (cos, sin of its angle) as Chipmunk holds it (``cpBodyGetRotation``,
    the transform it computed when it last moved the body, with libm's sincos), into out (B, 2):
    the values the kernels would compute from the angle they read back, without computing them
    again (tests/engine/test_chipmunk.py checks they are the same bits)."""
    for b in range(bodies.shape[0]):
        out[b, 0], out[b, 1] = _call_vect(ptrs[0, ROTATION], bodies[b])
