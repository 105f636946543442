"""The registered prediction of what results version 2 moves (docs/decisions.md, "Results
version 2: what is expected to move"), computed from version 1's co-primary table.

    python -m boxpush verdict | python docs/provenance/v2_prediction.py

run at commit 060a712 (results version 1). Each estimate is shifted by d ~ N(0, s²), s = √2 ×
the standard error of its seeds-only interval (half-width / 1.96): the change expected from
retraining the same design on new seeds. For an improvement claim, P(moves) is the weight of
the shifts that change the rule's outcome; for C2 (the level rule) it is the chance that the
judged metric's bound crosses the 0.1 margin.
"""

import math
import re
import sys
from statistics import NormalDist

import numpy as np

NUM = r"([+-]\d\.\d+)"
ROW = re.compile(NUM + r" \[" + NUM + ", " + NUM + r"\] " + NUM + r" \[" + NUM + ", " + NUM + r"\]\s+(\d\.\d+)")


def outcome(lo: float, hi: float, m: float) -> str:
    """Version 2's outcome of an improvement claim with margin m (docs/decisions.md)."""
    if lo >= m:
        return "reproduced"
    if lo > 0 and hi < m:
        return "smaller than claimed"
    if 0 < lo < m <= hi:
        return "size unresolved"
    if lo <= 0 and hi < m:
        return "not reproduced"
    return "inconclusive"


def p_moves(claim: str, lo: float, hi: float, m: float, s: float) -> float:
    if claim.startswith("C2"):
        bound = hi if hi < 0.1 else lo
        return 1 - NormalDist().cdf(abs(0.1 - bound) / s)
    d = np.linspace(-8 * s, 8 * s, 20001)
    w = np.exp(-0.5 * (d / s) ** 2)
    w /= w.sum()
    same = np.array([outcome(lo + x, hi + x, m) == outcome(lo, hi, m) for x in d])
    return float(w[~same].sum())


def main() -> None:
    table = sys.stdin.read().split("exploratory dashboard")[0]
    for block in table.split("co-primary comparisons, test rounds with learning ")[1:]:
        protocol = block.split(" ")[0]
        for line in block.splitlines()[2:]:
            found = ROW.search(line)
            if not found:
                continue
            est, lo, hi, slo, shi, m = (float(x) for i, x in enumerate(found.groups()) if i != 3)
            claim, reading = line[:22].strip(), line[22:32].split()[0]
            s = math.sqrt(2) * (shi - slo) / 2 / 1.96
            print(f"{protocol:4s} {claim:20s} {reading:3s} {est:+.3f} [{lo:+.3f}, {hi:+.3f}] margin {m} "
                  f"s {s:.3f} P(moves) {p_moves(claim, lo, hi, m, s):.2f}")


if __name__ == "__main__":
    main()
