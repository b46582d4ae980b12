"""A first path from the component's cell graph: A* over face neighbours, then shortcuts.

Uniformly sampled roadmaps find narrow passages slowly, but a component is face-connected by
construction, so a lattice path between the start's and the goal's cells always exists. It
is found by a jitted A* whose every step is a valid (certified) motion between cell nodes
(checked as the search relaxes it); then, from each waypoint, the farthest cell of the
lattice path that a valid straight motion reaches becomes the next waypoint (exponential
then binary search, every motion checked by the space's motion validator). The waypoints
are cells of the component: the roadmap takes them as nodes.
"""

from __future__ import annotations

import numpy as np

from sgpgrid.planning._kernels.cellset import find_cell
from sgpgrid.planning._kernels.lattice import lattice_search
from sgpgrid.planning._kernels.shortcut import shortcut_chain

HEURISTIC_WEIGHT = 8  # weighted A*: far fewer cells expanded; the shortcuts straighten it
# (weights 8 and 3 compared: docs/benchmarks.md, path planning)
ATTEMPTS = 4  # lattice searches, each blocking the step that failed the last one: a safety
# net only, since the search checks its steps


def guide_waypoints(space, start: np.ndarray, goal: np.ndarray, scratch=None):
    """Waypoints start, cell centres ..., goal joined by valid motions, and the positions of
    the interior waypoints' cells in the component; None if no such path was found.

    ``scratch`` is the component's :class:`GuideScratch`, kept by the caller between
    searches (a new one if None).
    """
    c = space.component
    ends = []
    for pose in (start, goal):
        flat = np.ravel_multi_index(
            tuple(np.floor(space.to_index(pose) + 0.5).astype(np.int64)), tuple(c.shape)
        )
        ends.append(find_cell(c.cells, np.int64(flat)))
    if min(ends) < 0:
        return None
    if scratch is None or scratch.size != c.cells.size:
        scratch = GuideScratch(c.cells.size)
    out = scratch.out
    n = np.int64(c.cells.size)
    blocked: list[int] = []
    rule = space.motion_rule
    for attempt in range(ATTEMPTS + 1):
        # first an unchecked search: its path's steps are checked by the shortcut anyway, and
        # almost always hold (a checked search spends a step check per cell it closes); if
        # one fails, the searches that follow check every step they take
        keys = np.array(sorted(blocked), np.int64)
        length = lattice_search(
            c.cells, c.shape, ends[0], ends[1], HEURISTIC_WEIGHT, keys, out,
            c.lower, c.spacing, rule, attempt > 0, *scratch.next(),
        )  # fmt: skip
        if length < 0:
            return None
        chain = np.vstack([start[None], space.cell_poses(out[:length]), goal[None]])
        picked, failed = _shortcut(space, chain)
        if picked is not None:
            return chain[picked], out[np.array(picked[1:-1], np.int64) - 1]
        if failed == 0 or failed == length:
            return None  # the step out of the start's or into the goal's cell fails
        if attempt:
            a, b = out[failed - 1], out[failed]  # chain index k is lattice position k - 1
            blocked.append(int(min(a, b) * n + max(a, b)))
    return None


class GuideScratch:
    """The lattice search's per-cell arrays of one component, kept between searches (the
    arrays are as long as the component, so allocating them per query would cost more than
    the search)."""

    def __init__(self, size: int):
        self.size = int(size)
        self.g = np.empty(size, np.int32)
        self.parent = np.empty(size, np.int32)
        self.stamp = np.zeros(size, np.int32)
        self.out = np.empty(size, np.int32)
        self.generation = 0

    def next(self) -> tuple:
        """``(g, parent, stamp, generation)`` for a new search."""
        if self.generation == np.iinfo(np.int32).max:
            self.stamp[:] = 0
            self.generation = 0
        self.generation += 1
        return self.g, self.parent, self.stamp, self.generation


def _shortcut(space, chain: np.ndarray):
    """Indices of greedy farthest-reachable shortcuts along ``chain``, and None; or None and
    the index ``i`` of the first step ``i -> i + 1`` that fails the motion check."""
    out = np.empty(chain.shape[0], np.int64)
    count = shortcut_chain(np.ascontiguousarray(chain), *space.motion_check_arguments(), out)
    if count < 0:
        return None, -count - 1
    return out[:count].tolist(), None
