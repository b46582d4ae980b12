"""Jitted walk-fused set membership and per-cell cost integration.

Both walk the segment exactly as :func:`sgpgrid.planning._kernels.walk.walk_cells` does
(Amanatides & Woo (1987), "A fast voxel traversal algorithm for ray tracing") and look every
cell up in a sorted array of *unique* flat indices by binary search, stopping at the first
missing cell.

Consecutive cells of the walk differ by one signed stride ``s`` in flat index, and a sorted
array of distinct integers holds fewer than ``|s|`` values strictly between them, so after
a hit at position ``p`` the next cell can only be at ``p +- |s|``: the search is limited to
that window (1-2 probes, same cache line, for steps along the last axis; a full search only
for the first cell and for steps along axis 0).
"""

import numpy as np

from sgpgrid._jit import serial
from sgpgrid.planning._kernels.walk import _scratch, _start, _step


@serial
def _find(sorted_cells, flat, lo, hi):
    """Position of ``flat`` in ``sorted_cells[lo:hi]`` (binary search), or -1."""
    while lo < hi:
        mid = (lo + hi) >> 1
        if sorted_cells[mid] < flat:
            lo = mid + 1
        else:
            hi = mid
    if lo < sorted_cells.shape[0] and sorted_cells[lo] == flat:
        return lo
    return -1


@serial
def _find_next(sorted_cells, flat, pos, reach):
    """Position of ``flat``, one step of flat size ``reach`` after a hit at ``pos``."""
    lo = max(0, pos - reach)
    return _find(sorted_cells, flat, lo, min(sorted_cells.shape[0], pos + reach + 1))


@serial
def segment_in_set(a, b, shape, sorted_cells):
    """True if every cell of the walk ``a -> b`` is in ``sorted_cells`` (early exit).

    Parameters
    ----------
    a, b, shape
        As for :func:`sgpgrid.planning._kernels.walk.walk_cells`.
    sorted_cells : ndarray of int64
        Strictly increasing flat cell indices (sorted, unique).

    Returns
    -------
    bool
        False as soon as a cell is missing, or if the segment leaves the grid.
    """
    fs, ist = _scratch(shape.shape[0])
    count, flat = _start(a, b, shape, fs, ist)
    if count < 0:
        return False
    pos = _find(sorted_cells, flat, 0, sorted_cells.shape[0])
    if pos < 0:
        return False
    for _ in range(1, count):
        df, _t = _step(a, fs, ist)
        flat += df
        pos = _find_next(sorted_cells, flat, pos, abs(df))
        if pos < 0:
            return False
    return True


@serial
def segment_cost(a, b, shape, sorted_cells, cell_values):
    """Integral of a per-cell weight along the segment, ``sum_cells w(cell) * length``.

    Parameters
    ----------
    a, b, shape
        As for :func:`sgpgrid.planning._kernels.walk.walk_cells`.
    sorted_cells : ndarray of int64
        Strictly increasing flat cell indices: the admissible cells.
    cell_values : ndarray of float64
        Finite weight of ``sorted_cells[k]`` (0 * inf would give NaN at corner cells).

    Returns
    -------
    float
        Sum over the walk of ``w * (Euclidean index-space length inside the cell)``; with
        ``w = 1`` this is ``|b - a|``. ``inf`` if the segment leaves the set or the grid
        (corner-touched cells must be in the set too, as in :func:`segment_in_set`).
    """
    fs, ist = _scratch(shape.shape[0])
    count, flat = _start(a, b, shape, fs, ist)
    pos = _find(sorted_cells, flat, 0, sorted_cells.shape[0]) if count > 0 else -1
    if pos < 0:
        return np.inf
    w = cell_values[pos]
    t_prev = 0.0
    total = 0.0
    for _ in range(1, count):
        df, t = _step(a, fs, ist)
        # Same clamping as walk_cells_t: breakpoints non-decreasing within [0, 1].
        t = min(max(t, t_prev), 1.0)
        total += (t - t_prev) * w
        t_prev = t
        flat += df
        pos = _find_next(sorted_cells, flat, pos, abs(df))
        if pos < 0:
            return np.inf
        w = cell_values[pos]
    total += (1.0 - t_prev) * w
    return total * np.sqrt(np.sum((b - a) ** 2))


@serial
def find_cell(sorted_cells, flat):
    """Position of ``flat`` in ``sorted_cells`` (binary search), or -1 if absent."""
    return _find(sorted_cells, flat, 0, sorted_cells.shape[0])


@serial
def _missing_allowed(pos, t_enter, t_exit, length, touch):
    """A cell outside the set is allowed when the segment only touches it (a corner)."""
    return pos >= 0 or (t_exit - t_enter) * length <= touch


@serial
def segment_closed_cost(a, b, shape, sorted_cells, cell_values, touch):
    """:func:`segment_cost` over the closed union of the set's cells.

    The walk lists every cell the segment touches, also those it meets only at a corner or
    within rounding of one (ties). Here a cell outside the set is allowed when the segment
    runs inside it for at most ``touch`` (index-space length): such a point lies on the
    boundary of cells of the set as well. Returns inf if the segment leaves the closed union
    (or the grid); missing cells contribute no length, so nothing is lost from the cost.
    """
    fs, ist = _scratch(shape.shape[0])
    count, flat = _start(a, b, shape, fs, ist)
    if count <= 0:
        return np.inf
    length = np.sqrt(np.sum((b - a) ** 2))
    pos = _find(sorted_cells, flat, 0, sorted_cells.shape[0])
    t_enter = 0.0
    total = 0.0
    for _ in range(1, count):
        df, t = _step(a, fs, ist)
        t = min(max(t, t_enter), 1.0)
        if not _missing_allowed(pos, t_enter, t, length, touch):
            return np.inf
        if pos >= 0:
            total += (t - t_enter) * cell_values[pos]
        flat += df
        # after a missing cell the window search has no anchor: search all
        pos = (
            _find_next(sorted_cells, flat, pos, abs(df))
            if pos >= 0
            else _find(sorted_cells, flat, 0, sorted_cells.shape[0])
        )
        t_enter = t
    if not _missing_allowed(pos, t_enter, 1.0, length, touch):
        return np.inf
    if pos >= 0:
        total += (1.0 - t_enter) * cell_values[pos]
    return total * length
