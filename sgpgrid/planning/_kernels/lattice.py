"""A* over the face-adjacency graph of a component's cells. Arrays and scalars only.

Cells are positions in the component's sorted flat indices; the neighbours of a cell are its
2 d face neighbours that are in the component (found by binary search). Steps cost 1 and the
heuristic is ``weight`` times the L1 distance in cells: with ``weight = 1`` it is admissible
and the path is a shortest lattice path; a larger weight expands far fewer cells and finds a
path at most ``weight`` times longer (the caller shortcuts it anyway). Steps listed in
``blocked`` (keys ``low * n + high`` of two positions, sorted) are never taken.

Steps are checked as they are relaxed: with ``check`` a step is taken only if the straight
motion between the two cell nodes satisfies the motion rule (certified, or sampled with
``certify=False``: :func:`~sgpgrid.planning._kernels.motion.rule_holds`; its cell walk is the
two cells, both in the component). Two face neighbours of one component may still be split by a
thin singular sheet between their nodes; without the check the search returns such steps and
the caller had to block them one search at a time. Written once for any number of dimensions.
"""

from __future__ import annotations

import numpy as np

from sgpgrid._jit import serial
from sgpgrid.model._kernels.certify import new_scratch
from sgpgrid.planning._kernels.cellset import find_cell
from sgpgrid.planning._kernels.motion import rule_holds

MAX_HEAP = 8_000_000  # open-list entries (128 MB): bounds memory on large components
INITIAL_HEAP = 4096


@serial
def _coords(flat, shape, out):
    for i in range(shape.shape[0] - 1, -1, -1):
        out[i] = flat % shape[i]
        flat //= shape[i]


@serial
def _l1(flat, goal_coords, shape, scratch):
    _coords(flat, shape, scratch)
    total = 0
    for i in range(shape.shape[0]):
        total += abs(scratch[i] - goal_coords[i])
    return total


@serial
def _push(heap_key, heap_item, size, key, item):
    i = size
    heap_key[i], heap_item[i] = key, item
    while i > 0:
        parent = (i - 1) >> 1
        if heap_key[parent] <= heap_key[i]:
            break
        heap_key[i], heap_key[parent] = heap_key[parent], heap_key[i]
        heap_item[i], heap_item[parent] = heap_item[parent], heap_item[i]
        i = parent
    return size + 1


@serial
def _pop(heap_key, heap_item, size):
    item = heap_item[0]
    size -= 1
    heap_key[0], heap_item[0] = heap_key[size], heap_item[size]
    i = 0
    while True:
        left, best = 2 * i + 1, i
        if left < size and heap_key[left] < heap_key[best]:
            best = left
        if left + 1 < size and heap_key[left + 1] < heap_key[best]:
            best = left + 1
        if best == i:
            return item, size
        heap_key[i], heap_key[best] = heap_key[best], heap_key[i]
        heap_item[i], heap_item[best] = heap_item[best], heap_item[i]
        i = best


@serial
def _grown(heap, size):
    bigger = np.empty(min(2 * heap.shape[0], MAX_HEAP), heap.dtype)
    bigger[:size] = heap[:size]
    return bigger


@serial
def _expand(pos, search, cells, shape, strides, goal_coords, weight, blocked, heap, size):
    """Push every step from the closed cell ``pos`` to a face neighbour not yet closed; the
    new heap size, or -1 if the heap is full."""
    g, _, stamp, generation, here, scratch = search
    heap_key, heap_item = heap
    n, d = cells.shape[0], shape.shape[0]
    flat = cells[pos]
    _coords(flat, shape, here)
    for axis in range(d):
        for direction in (2 * axis, 2 * axis + 1):
            step = 2 * (direction % 2) - 1
            k = here[axis] + step
            if k < 0 or k >= shape[axis]:
                continue
            other = find_cell(cells, flat + step * strides[axis])
            if other < 0 or stamp[other] == generation:
                continue
            if blocked.shape[0] and _is_blocked(blocked, pos, other, n):
                continue
            if size == heap_key.shape[0]:
                return -1
            key = g[pos] + 1 + weight * _l1(cells[other], goal_coords, shape, scratch)
            size = _push(heap_key, heap_item, size, key, (other * n + pos) * 2 * d + direction)
    return size


@serial
def _is_blocked(blocked, a, b, n):
    key = min(a, b) * n + max(a, b)
    i = np.searchsorted(blocked, key)
    return i < blocked.shape[0] and blocked[i] == key


@serial
def _step_valid(here, axis, step, lower, spacing, rule, scratch, a, b):
    """The motion rule along the motion from the node ``here`` to its neighbour on ``axis``."""
    for i in range(here.shape[0]):
        a[i] = lower[i] + here[i] * spacing[i]  # as Validity.cell_poses computes nodes
        b[i] = a[i]
    b[axis] = lower[axis] + (here[axis] + step) * spacing[axis]
    return rule_holds(a, b, spacing, rule, scratch)[0]


@serial
def lattice_path(cells, shape, start, goal, weight, blocked, out, lower, spacing, rule, check):
    """:func:`lattice_search` with fresh scratch arrays (one search; O(n) to allocate)."""
    n = cells.shape[0]
    g = np.empty(n, np.int32)
    parent = np.empty(n, np.int32)
    stamp = np.zeros(n, np.int32)
    return lattice_search(
        cells,
        shape,
        start,
        goal,
        weight,
        blocked,
        out,
        lower,
        spacing,
        rule,
        check,
        g,
        parent,
        stamp,
        1,
    )


@serial
def lattice_search(
    cells,
    shape,
    start,
    goal,
    weight,
    blocked,
    out,
    lower,
    spacing,
    rule,
    check,
    g,
    parent,
    stamp,
    generation,
):
    """Shortest face-connected path of cell positions ``start -> goal``; its length, or -1 if
    none (-2 if the open list outgrew :data:`MAX_HEAP` entries).

    ``cells`` are the component's sorted flat indices, ``start``/``goal`` positions in it;
    ``out`` (length ``cells.size``) receives the positions from start to goal. ``lower`` and
    ``spacing`` place the cell nodes, and ``rule`` (:mod:`sgpgrid.planning._kernels.motion`)
    is the motion rule each step is checked against if ``check``.

    ``g``, ``parent`` and ``stamp`` (int32, one per cell) are scratch kept by the caller
    between searches: a cell is closed in this search iff ``stamp == generation``, so the
    arrays need no reset (filling two arrays of a 391 k cell component took longer than
    most searches). ``generation`` must differ from every value in ``stamp`` when called.

    Lazy (as lazy weighted A*): the open list holds steps, and a step is checked only when it
    is popped, i.e. once per cell closed instead of once per neighbour seen.
    """
    n = cells.shape[0]
    d = shape.shape[0]
    strides = np.ones(d, np.int64)
    for i in range(d - 2, -1, -1):
        strides[i] = strides[i + 1] * shape[i + 1]
    # grown by doubling: most searches close a few hundred cells, and a 64 MB heap
    # allocated per search cost more than the search
    heap_key = np.empty(min(INITIAL_HEAP, MAX_HEAP), np.int64)
    heap_item = np.empty(heap_key.shape[0], np.int64)  # (target * n + source) * 2 d + dir
    goal_coords = np.empty(d, np.int64)
    here = np.empty(d, np.int64)
    search = (g, parent, stamp, generation, here, np.empty(d, np.int64))
    pose_a = np.empty(d)
    pose_b = np.empty(d)
    scratch = new_scratch(rule[5] if check else 1)
    _coords(cells[goal], shape, goal_coords)
    g[start], parent[start], stamp[start] = 0, -1, generation
    size = 0
    pos = start
    while pos != goal:
        if size + 2 * d > heap_key.shape[0] and heap_key.shape[0] < MAX_HEAP:
            heap_key, heap_item = _grown(heap_key, size), _grown(heap_item, size)
        heap = (heap_key, heap_item)
        size = _expand(pos, search, cells, shape, strides, goal_coords, weight, blocked, heap, size)
        if size < 0:
            return -2  # the open list outgrew its bound: give up (the caller samples)
        pos = -1
        while size > 0 and pos < 0:
            item, size = _pop(heap_key, heap_item, size)
            direction = item % (2 * d)
            source = (item // (2 * d)) % n
            target = item // (2 * d) // n
            if stamp[target] == generation:
                continue  # closed already, by a cheaper step
            _coords(cells[source], shape, here)
            axis, step = direction // 2, 2 * (direction % 2) - 1
            if check and not _step_valid(
                here, axis, step, lower, spacing, rule, scratch, pose_a, pose_b
            ):
                continue
            g[target], parent[target], pos = g[source] + 1, source, target
            stamp[target] = generation
        if pos < 0:
            break
    if stamp[goal] != generation:
        return -1
    length = g[goal] + 1
    pos = goal
    for i in range(length - 1, -1, -1):
        out[i] = pos
        pos = parent[pos]
    return length
