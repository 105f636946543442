"""The fused loop's code: what a learner gives it (`Kernels`, `kernel`) and the compiled loop
made from them (`loop`, from `TEMPLATE` or `DYNAMIC_TEMPLATE`).

The loop is written once (`TEMPLATE`): act → `envstep.env_step` (the world's part,
compiled without reference counting) → learn → `envstep.after_learning`, step after step.
A learner opts in with ``fused_step(self) -> (Kernels, arrays) | None``: its act and learn
kernels (numba njit functions, `Kernels` says their signatures) and the arrays they read
after the step's own (its tables and exploration state, numbers too, by the names the
kernels give them; every built-in learner has one). `loop` makes the compiled loop of a
pair of kernels: numba's cache (``cache=True``) cannot keep a function that closes over
other compiled functions, nor one that takes them as arguments (a dispatcher pickles with a
per-process id, so the cache key would change every run), so the template's text is
written, per pair of kernels and number of arrays, to a module file in this version's cache
folder (`jitcache.folder`), whose name hashes its text (the template filled in with the
kernels' names and the digest of their source files); numba caches it like any other file,
and a changed kernel or template is a new file. The file is read only when it holds that
text (`generated_module`), so an edited or cut one is written again. The built-in kernels
are inlined into it (`kernel`). Kernels that are not module-level names (a class made in a
function) get the same loop, compiled without the cache.

`fused` runs these loops (`fused.FusedLoop`) and re-exports every public name of this module,
where the learners import them from. What crosses: `Kernels`, `kernel` and `loop` (the
compiled ``advance`` of `TEMPLATE`'s signature); nothing of the loop's state.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import inspect
import os
import sys
import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from . import jitcache
from .dynamic import age
from .envstep import after_learning, env_step, observe_step, push
from .jitcache import njit

kernel = njit(inline="always")
"""The decorator of a learner's act and learn kernels (`Kernels`): compiled into the loop at
numba's level (``inline="always"``), so a step pays no call into them (a call each cost
~2% of single-agent Q's fused loop at batch 10). An inlined kernel takes every one of the
arrays by name (numba's inliner takes no ``*rest``); a plain njit function works too."""

@dataclass(frozen=True)
class Kernels:
    """A learner's part of the fused loop: two numba njit functions and how many columns of
    draws its learning reads a step.

    ``act(s, active, u, out, *arrays)``: every robot's action at the state codes s (B,) into
    out (B, n), from the step's column of draws u (B, n + extra streams), as the learner's
    `act` does. ``learn(s, a, r, s2, terminal, active, u, *arrays)``: the learner's `update`
    of the executed actions a (B, n); u is the next column of draws when `learn_draws` is 1
    (Lenient Q's lenience test), else the act's column again. `arrays` are the arrays (and
    numbers) the learner's `fused_step` gives, the same for both: a mapping by the names the
    kernels give them (`array_names`), or a tuple in their order. Decorate them with `kernel`
    (inlined into the loop: they then name every array); a plain njit function works too,
    and may end with ``*rest`` to ignore the arrays it does not read (its arrays then go by
    position, unless the other kernel names them all).
    """

    act: Callable
    learn: Callable
    learn_draws: int = 0

    def __post_init__(self):
        for role in ("act", "learn"):
            if not hasattr(getattr(self, role), "py_func"):
                raise TypeError(f"Kernels.{role} = {getattr(self, role)!r} is not a numba njit function")
        if self.learn_draws not in (0, 1):
            raise ValueError(f"Kernels.learn_draws = {self.learn_draws!r} is invalid: must be 0 or 1")
        named = [n for n in (_array_names(self.act, 4), _array_names(self.learn, 7)) if n is not None]
        if len(named) == 2 and named[0] != named[1]:
            raise TypeError(f"Kernels: act names its arrays {named[0]}, learn {named[1]}: they must be the same")

    @property
    def array_names(self) -> tuple[str, ...] | None:
        """The names of the arrays after the step's own, as the kernels' parameters give them;
        None where both end with ``*rest``."""
        return _array_names(self.act, 4) or _array_names(self.learn, 7)

    def ordered(self, arrays) -> tuple:
        """The learner's arrays as the loop passes them: a tuple as it is, a mapping in the
        order of `array_names` (TypeError naming what is missing or unknown)."""
        if not isinstance(arrays, Mapping):
            return tuple(arrays)
        names = self.array_names
        if names is None:
            raise TypeError("arrays given by name need kernels that name them (not only *rest): give a tuple")
        missing, unknown = [n for n in names if n not in arrays], [n for n in arrays if n not in names]
        if missing or unknown:
            raise TypeError(f"the fused arrays do not match the kernels' parameters: missing {missing}, "
                            f"unknown {unknown}")
        return tuple(arrays[n] for n in names)


@functools.cache  # a FusedLoop is made every chunk; inspecting the kernels cost ~0.15 ms each time
def _array_names(f, fixed: int) -> tuple[str, ...] | None:
    """The parameters of kernel f after its `fixed` step arguments; None where it takes ``*rest``."""
    params = list(inspect.signature(f.py_func).parameters.values())
    if any(p.kind is p.VAR_POSITIONAL for p in params):
        return None
    return tuple(p.name for p in params[fixed:])


TEMPLATE = '''\
"""The fused loop of {act} and {learn}.

Written by boxpush.engine.loops from its TEMPLATE (do not edit): act, learn, env_step,
after_learning and jit are put into this module's namespace before it runs.
Kernel sources: {digest}
"""


@jit
def advance(env, p, active, actions, u, pos, learn_on, {arrays}):
    """act, the world's step, learn and the tally, step after step: until a round ends,
    fewer columns of draws are left than a step reads, or a pose is not finite. Returns
    (next column, rounds ended, non-finite worlds)."""
    while pos + {reads} <= u.shape[2]:
        ui = u[:, :, pos]
        act(env.code, active, ui, actions, {arrays})
        pos += 1
        bad = env_step(env, p, actions, active)
        if bad:
            return pos, 0, bad
        if learn_on:
            learn(env.code, actions, env.reward, env.code2, env.goal, active, {learn_u},
                  {arrays}){learn_advance}
        n_ended = after_learning(env, p, active)
        if n_ended:
            return pos, n_ended, 0
    return pos, 0, 0
'''
"""The fused loop of the static world; `loop` fills in the kernels' names, the source digest
and what the learn kernel reads."""

DYNAMIC_TEMPLATE = '''\
"""The fused loop of {act} and {learn} in the dynamic world.

Written by boxpush.engine.loops from its DYNAMIC_TEMPLATE (do not edit): act, learn, push,
observe_step, age, after_learning and jit are put into this module's namespace before it runs.
Kernel sources: {digest}
"""


@jit
def advance(env, p, active, actions, u, pos, learn_on, resume, life, expired, {arrays}):
    """The fused loop, which also returns after a push that ended obstacles' lifetimes, before
    the robots observe (turned: how many, listed in expired): the caller replaces them and
    calls again with resume, which finishes that step and goes on. Returns (next column,
    rounds ended, non-finite worlds, turned)."""
    while resume or pos + {reads} <= u.shape[2]:
        if not resume:
            act(env.code, active, u[:, :, pos], actions, {arrays})
            pos += 1
            push(env, p, actions, active)
            turned = age(life, active, expired)
            if turned:
                return pos, 0, 0, turned
        resume = False
        bad = observe_step(env, p)
        if bad:
            return pos, 0, bad, 0
        if learn_on:
            learn(env.code, actions, env.reward, env.code2, env.goal, active, {learn_u},
                  {arrays}){learn_advance}
        n_ended = after_learning(env, p, active)
        if n_ended:
            return pos, n_ended, 0, 0
    return pos, 0, 0, 0
'''
"""The fused loop of the dynamic world (`Config.obstacle_turnover` > 0): `TEMPLATE`'s step
cut after the push, where the obstacles age (`dynamic.age`), so that Python can replace
those whose lifetime ended. A template of its own, so that the static world's loop stays
the text (and the compiled code) it was."""

_LOOPS: dict = {}
_MAKING = threading.Lock()  # threads of a sweep may ask for the same loop at once


def _name(f) -> str:
    return f"{f.__module__}.{f.__qualname__}"


def _module_level(f) -> bool:
    """Whether `f` is what its module's name for it holds (so a later process finds the same)."""
    found = sys.modules.get(f.__module__)
    for part in f.__qualname__.split("."):
        found = getattr(found, part, None)
    return found is f


def _source(k: Kernels, n_arrays: int, dynamic: bool = False) -> tuple[str, str]:
    """The loop's module text (`TEMPLATE`, or `DYNAMIC_TEMPLATE` for the dynamic world) and a
    file name that changes with it and with the kernels' sources."""
    h = hashlib.sha256()
    for f in (k.act, k.learn):
        h.update(_name(f).encode() + b"\0")
        try:
            h.update(open(inspect.getfile(f.py_func), "rb").read())  # numba's own cache checks this file
        except (OSError, TypeError):
            h.update(f.py_func.__code__.co_code)
    digest = h.hexdigest()[:16]
    one_column = "u[:, :, pos - 1]" if dynamic else "ui"  # the act's column (pos has moved past it)
    text = (DYNAMIC_TEMPLATE if dynamic else TEMPLATE).format(
        act=_name(k.act), learn=_name(k.learn), digest=digest, arrays=", ".join(f"a{i}" for i in range(n_arrays)),
        reads="1" if k.learn_draws == 0 else "(2 if learn_on else 1)",
        learn_u=one_column if k.learn_draws == 0 else "u[:, :, pos]",
        learn_advance="" if k.learn_draws == 0 else "\n            pos += 1")
    return text, "loop_" + hashlib.sha256(text.encode()).hexdigest()[:20]


loop_source = _source
"""`_source` by a public name: tests check that the file name follows the kernels' sources."""


def generated_module(name: str, text: str):
    """The path of the loop's module file `name` in this version's cache folder, holding
    `text`; None where it cannot be written (no writable cache folder: `jitcache.folder` is
    None, the loop compiles uncached). A file there is used only when it holds exactly
    `text` (whose digest names it): one edited (a loop that never learns would run
    silently) or cut (a SyntaxError at import) is written again, after one warning line on
    stderr naming it. Written atomically: worker processes may write it at the same time."""
    if jitcache.folder() is None:
        return None
    folder = jitcache.folder() / "loops"
    path = folder / f"{name}.py"
    try:
        found = path.read_bytes() if path.exists() else None
        if found != text.encode():
            if found is not None:
                print(f"boxpush: warning: the generated loop {path} is not what boxpush writes (edited or cut); "
                      f"writing it again", file=sys.stderr)
            folder.mkdir(parents=True, exist_ok=True)
            tmp = folder / f".{name}.{os.getpid()}.tmp"
            tmp.write_bytes(text.encode())
            os.replace(tmp, path)
    except OSError:
        return None
    return path


def loop(k: Kernels, n_arrays: int, dynamic: bool = False) -> Callable:
    """The compiled fused loop (`TEMPLATE`; `DYNAMIC_TEMPLATE` with `dynamic`) of the kernels
    k passing them `n_arrays` arrays, one per pair of kernels, from numba's cache where the
    kernels are module-level names."""
    key = (k.act, k.learn, k.learn_draws, n_arrays, dynamic)
    with _MAKING:
        if key not in _LOOPS:
            _LOOPS[key] = _make(k, n_arrays, dynamic)
    return _LOOPS[key]


def _make(k: Kernels, n_arrays: int, dynamic: bool) -> Callable:
    """Write (or find) the loop's module file and load it; compile in memory where it cannot be cached."""
    text, name = _source(k, n_arrays, dynamic)
    given = dict(act=k.act, learn=k.learn, env_step=env_step, after_learning=after_learning, push=push,
                 observe_step=observe_step, age=age)
    path = generated_module(name, text) if _module_level(k.act) and _module_level(k.learn) else None
    if path is None:
        import numba

        namespace = dict(given, jit=numba.njit(nogil=True), __name__=f"boxpush_fused_{name}")
        exec(compile(text, f"<boxpush fused {name}>", "exec"), namespace)  # noqa: S102 - our own template
        return namespace["advance"]
    spec = importlib.util.spec_from_file_location(f"boxpush_fused_{name}", path)
    module = importlib.util.module_from_spec(spec)
    module.__dict__.update(given, jit=njit)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module.advance
