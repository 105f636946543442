"""The engine: the simulated worlds and everything compiled.

`world` (the batched pymunk worlds; `layout`: what they are made of, their boxes and batch
buffers), `chipmunk` (the one door to pymunk's private API), `kernels` (the compiled form of
the world's step), `fused` (the one fused training loop over a run; `loops`: its code,
generated from one template around the act and learn kernels a learner gives it), `step`
(observe, act, reward, one step), `state` (the 13-bit state code), `reward` (eqs. 2-5) and
`jitcache` (where numba caches boxpush's compiled functions) and `version` (the results
version, ``BOXPUSH_RESULTS_VERSION``: `RESULTS_VERSION`). Nothing here knows a learner
or a file format: the learning rules and their kernels live in `boxpush.learners`, which
sits above the engine and imports it, never the other way.
"""

from .version import RESULTS_VERSION

__all__ = ["RESULTS_VERSION"]
