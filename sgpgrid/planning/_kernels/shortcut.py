"""Greedy shortcuts along a chain of poses, every motion checked. Arrays and scalars only.

From each waypoint, the farthest chain pose that a valid straight motion reaches becomes the
next waypoint: exponential search (1, 2, 4 ... steps ahead), then binary search between the
last reachable and the first unreachable index. The motion check is
:func:`~sgpgrid.planning._kernels.motion.edge_check` (the cell walk stays in the component, the
certified rule holds along the motion). In a kernel rather than in Python because a guided
first path makes tens of such short checks, and Python's call overhead would be most of their
cost.
"""

from __future__ import annotations

import numpy as np

from sgpgrid._jit import serial
from sgpgrid.model._kernels.certify import new_scratch
from sgpgrid.planning._kernels.motion import edge_check


@serial
def _reaches(chain, i, j, geometry, weights, rule, scratch):
    return edge_check(chain[i], chain[j], geometry, weights, rule, scratch)[0] < np.inf


@serial
def shortcut_chain(chain, geometry, weights, rule, out):
    """Indices of the shortcut waypoints of ``chain`` (m x 6) into ``out``; their count, or
    ``-(i + 1)`` if even the step ``i -> i + 1`` fails the motion check."""
    scratch = new_scratch(rule[5])
    last = chain.shape[0] - 1
    out[0] = 0
    count = 1
    i = 0
    check = (geometry, weights, rule, scratch)
    while i < last:
        if not _reaches(chain, i, i + 1, *check):
            return -(i + 1)
        step = 1
        while i + 2 * step <= last and _reaches(chain, i, i + 2 * step, *check):
            step *= 2
        good, bad = i + step, min(i + 2 * step, last + 1)
        while bad - good > 1:  # the largest reachable index in [good, bad)
            mid = (good + bad) // 2
            if _reaches(chain, i, mid, *check):
                good = mid
            else:
                bad = mid
        out[count] = good
        count += 1
        i = good
    return count
