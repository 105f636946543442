"""Which version of the numbers the engine computes: the results-version switch.

``BOXPUSH_RESULTS_VERSION`` in the environment, read once when the engine is first imported:

* ``2`` (or unset, the default): one Space per world, at the origin, so that a seed's result
  is a function of its seed and its config alone, never of the batch it ran in
  (docs/decisions.md, "Engine"; tests/test_batch_free.py). The committed results, the cache
  and the shipped tables are of this version.
* ``1``: every world of a batch in one pymunk Space, 2,048 units apart
  (`world.WORLD_SPACING`), the companion's first results; still computed bit for bit (the
  golden battery pins both), and its answer kept for comparison in ``data/results_v1``
  (`boxpush.study.versions`).

`boxpush.io.cache` keys every result by it, so the two versions never share a cache entry.
"""

from __future__ import annotations

import os

SWITCH = "BOXPUSH_RESULTS_VERSION"
VERSIONS = (1, 2)


def read_version(environ=os.environ) -> int:
    """The results version ``BOXPUSH_RESULTS_VERSION`` asks for: 2 when unset; anything but
    1 or 2 is refused by name (ValueError, one line)."""
    value = environ.get(SWITCH, "2").strip()
    if value not in ("1", "2"):
        raise ValueError(f"{SWITCH} = {value!r} is invalid: must be 2 (the default: one Space per world) or 1 "
                         "(every world of a batch in one Space)")
    return int(value)


RESULTS_VERSION = read_version()
"""Read once, at import: the version of the numbers this process computes."""

ONE_SPACE_PER_WORLD = RESULTS_VERSION >= 2
"""Whether each world has a pymunk Space of its own (version 2 on)."""
