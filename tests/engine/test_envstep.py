"""Tests of boxpush.engine.envstep: the world's part of a fused step counts no references, and a fused
step of a batch counts few (numba's atomic reference counts, counted with NUMBA_DEBUG_NRT, which prints
each one: a count of operations, not a time)."""

import json

from tests.scripts import ROOT, run_python

COUNT = """
import ctypes, json, os, sys
import numpy as np
from boxpush import Config, train
from boxpush.engine import envstep
from boxpush.engine.fused import FusedLoop

libc = ctypes.CDLL(None)


def mark(note):
    # numba prints each count with C's printf: flush it before the mark, so the mark falls between
    libc.fflush(None)
    sys.stdout.flush()
    os.write(1, f"MARK {note}\\n".encode())


config = Config(max_steps=60, sync_rounds=100)
captured = []
real = FusedLoop._env_and_params
FusedLoop._env_and_params = lambda self: captured.append((self, real(self))) or captured[-1][1]
train("single", range(4), 1, config)  # compiles everything (the cache is off) and gives an Env
loop, (env, params) = captured[-1]
active = np.ones(4, bool)
envstep.env_step(env, params, loop.actions, active)  # compiled already; its first call
mark("env")
for _ in range(50):
    envstep.env_step(env, params, loop.actions, active)
    envstep.after_learning(env, params, active)
for batch in (1, 8):
    mark(f"short {batch}")
    short = int(train("single", range(batch), 2, config).log.steps.sum())
    mark(f"long {batch}")
    long = int(train("single", range(batch), 4, config).log.steps.sum())
    mark(json.dumps([batch, short, long]))
"""


def _counts() -> tuple[int, dict[int, float]]:
    """The reference counts of 50 direct calls of env_step and after_learning, and those of a batched fused
    step of single-agent Q at batch 1 and 8: the difference of a 4- and a 2-round training, which cancels what
    a training counts outside its steps, per world-step, times the batch."""
    # (bounds checks off, as a run compiles: NUMBA_BOUNDSCHECK=1 adds counts of its own)
    out = run_python("-c", COUNT, cwd=ROOT, env={"NUMBA_DEBUG_NRT": "1", "BOXPUSH_JIT_CACHE": "off",
                                                 "NUMBA_BOUNDSCHECK": "0"})
    assert out.returncode == 0, out.stderr[-2000:]
    counts, part, per_step = {}, None, {}
    for line in out.stdout.splitlines():
        if line.startswith("MARK "):
            part = line[5:]
            counts[part] = 0
            if part.startswith("["):
                batch, short, long = json.loads(part)
                per_step[batch] = (counts[f"long {batch}"] - counts[f"short {batch}"]) * batch / (long - short)
        elif part is not None and line.startswith(("*** NRT_Incref", "*** NRT_Decref")):
            counts[part] += 1
    return counts["env"], per_step


def test_the_worlds_part_of_a_fused_step_counts_no_references_and_a_batched_step_few():
    """env_step and after_learning count no reference (they counted each of the record's arrays up and down at
    every call); a batched fused step of single-agent Q counts under 100, the same at batch 1 and 8 (67 when
    this was written; about 550 at batch 10 before)."""
    direct, per_step = _counts()
    assert direct == 0
    assert sorted(per_step) == [1, 8] and max(per_step.values()) < 100, per_step
