"""Jitted N-D segment cell traversal (a voxel walk), written once for any dimension.

The algorithm is Amanatides & Woo (1987), "A fast voxel traversal algorithm for ray
tracing", Eurographics '87, pp. 3-10, with three changes that make it exact for a
planner's validity check:

* The number of steps along each axis is fixed up front from the integer cells of the
  endpoints, ``|cell(b)_i - cell(a)_i|``. Floating point can then only affect the *order*
  of the steps, never their number: no cell can be skipped, the walk starts in
  ``cell(a)``, ends in ``cell(b)`` and has exactly ``1 + sum_i |cell(b)_i - cell(a)_i|``
  cells.
* The crossing parameter of every boundary is computed directly,
  ``t = (boundary - a_i) / (b_i - a_i)`` (one correctly rounded division), instead of
  accumulating ``t_max += t_delta``, so errors do not grow along the walk. For endpoints
  on nodes or cell boundaries (integers and half-integers) these divisions are exact
  enough that exact ties compare equal.
* Ties (several axes crossing at the same ``t``: the segment goes exactly through a cell
  edge or corner) are stepped one axis at a time in a fixed order: axes stepping upward
  first, then axes stepping downward, lowest axis first within each group. Cells are
  half-open, so the tie point itself lies in the cell where the upward axes have stepped
  and the downward ones not yet; this order passes through that cell, so the walk holds
  every cell that any point of the segment lies in. (Plain lowest-axis-first can miss it:
  (0, 1) -> (1, 0) passes (0.5, 0.5), which lies in cell (1, 1).) Crossings within
  ``TIE_TOL`` of the earliest one count as tied, so ties perturbed by rounding of the
  inputs resolve the same way. The inserted cells have a zero-length parameter interval;
  apart from the tie point's cell they touch the segment only at a corner (for a near-tie:
  pass within ``TIE_TOL * |b - a|`` of it). Keeping them is the conservative choice: a
  validity check over the walk is stricter, never looser, and the walk stays
  face-connected (consecutive cells differ by 1 in exactly one axis).

Conventions: index coordinates; node ``k`` of an axis sits at ``k`` and owns the cell
``[k - 0.5, k + 0.5)``; a point ``u`` lies in cell ``floor(u + 0.5)`` (evaluated in
float64, so the kernels agree with any other code using the same expression; in a grid
that rule differs from exact arithmetic only at u = 0.5 - 2**-54, which rounds up into cell
1: such an endpoint behaves as if it were on the boundary 0.5). Interior crossings use the
exact boundaries ``k + 0.5``. Cells are returned as C-order flat indices. ``shape`` is an
int64 array.

Return codes of the walk kernels: ``count >= 1`` on success, ``TOO_SMALL`` (-1) if the
output buffer is too short (nothing useful written; retry with ``walk_count`` cells),
``OUTSIDE`` (-2) if an endpoint is outside the grid (or NaN), ``BAD_INPUT`` (-3) if the
lengths of ``a``, ``b`` and ``shape`` differ. The grid is a box and a segment is convex, so
the segment stays in the grid exactly when both endpoints do.
"""

import numpy as np

from sgpgrid._jit import serial

TOO_SMALL = -1
OUTSIDE = -2
BAD_INPUT = -3
# Crossings closer than this (in the segment parameter t in [0, 1]) are treated as tied.
# Well above rounding noise (~1e-15) and far below any gap between distinct crossings of
# segments whose endpoints are nodes or boundaries of grids up to ~1e5 cells per side.
TIE_TOL = 1e-12


@serial
def _cell(u, n):
    """Cell index of coordinate ``u`` on an axis of ``n`` cells, or -1 if outside/NaN."""
    f = np.floor(u + 0.5)
    # Compare as floats before converting: NaN and huge values fail here safely.
    if f >= 0.0 and f <= n - 1.0:
        return np.int64(f)
    return np.int64(-1)


@serial
def walk_count(a, b, shape):
    """Number of cells of the walk from ``a`` to ``b`` (O(d), no walking).

    Parameters
    ----------
    a, b : ndarray of float64, shape (d,)
        Endpoints in index coordinates.
    shape : ndarray of int64, shape (d,)
        Grid shape.

    Returns
    -------
    int
        ``1 + sum_i |cell(b)_i - cell(a)_i|``, or ``OUTSIDE`` / ``BAD_INPUT``.
    """
    d = shape.shape[0]
    if a.shape[0] != d or b.shape[0] != d:
        return BAD_INPUT
    count = 1
    for i in range(d):
        ca = _cell(a[i], shape[i])
        cb = _cell(b[i], shape[i])
        if ca < 0 or cb < 0:
            return OUTSIDE
        count += abs(cb - ca)
    return count


@serial
def _start(a, b, shape, fs, ist):
    """Initialise the walk state; return ``(count, flat index of cell(a))``.

    State per axis ``i``: ``fs[0, i]`` = b_i - a_i, ``fs[1, i]`` = next boundary to cross,
    ``fs[2, i]`` = its crossing parameter t; ``ist[0, i]`` = steps left, ``ist[1, i]`` =
    signed flat stride of one step.
    """
    count = walk_count(a, b, shape)
    if count < 0:
        return count, np.int64(0)
    flat = np.int64(0)
    stride = np.int64(1)
    for i in range(shape.shape[0] - 1, -1, -1):
        ca = _cell(a[i], shape[i])
        cb = _cell(b[i], shape[i])
        step = np.int64(1) if cb > ca else np.int64(-1)
        delta = b[i] - a[i]
        fs[0, i] = delta
        ist[0, i] = abs(cb - ca)
        ist[1, i] = step * stride
        fs[2, i] = np.inf
        if cb != ca:
            # cell(b) != cell(a) implies b != a, so delta != 0 has the sign of step.
            # Leaving cell c upward happens at c + 0.5, downward below c - 0.5 (a point
            # exactly on c - 0.5 still belongs to c, so that crossing may be at t = 0).
            fs[1, i] = ca + 0.5 * step
            fs[2, i] = (fs[1, i] - a[i]) / delta
        flat += ca * stride
        stride *= shape[i]
    return count, flat


@serial
def _step(a, fs, ist):
    """Take the next step; return ``(flat index change, raw crossing t)``.

    Among the axes with steps left, the earliest crossing wins. Crossings within
    ``TIE_TOL`` of it are ties, ordered upward steps first, then lowest axis: cells are
    half-open, so at the tie point the upward axes have already entered their new cells and
    the downward ones have not yet left theirs. This order passes through the cell holding
    the tie point itself (a zero-length visit); the other inserted cells touch the segment
    only at the corner.
    """
    d = a.shape[0]
    tmin = fs[2, 0]  # exhausted axes hold t = inf, so no "steps left" test is needed
    for i in range(1, d):
        tmin = min(tmin, fs[2, i])
    lim = tmin + TIE_TOL
    k = -1
    k_down = -1
    for i in range(d):
        if fs[2, i] <= lim:
            if ist[1, i] > 0:
                k = i
                break
            if k_down < 0:
                k_down = i
    if k < 0:
        k = k_down
    t = fs[2, k]
    ist[0, k] -= 1
    if ist[0, k] == 0:
        fs[2, k] = np.inf
    else:
        fs[1, k] += 1.0 if ist[1, k] > 0 else -1.0
        # Direct division per boundary: no accumulated drift (see module docstring).
        fs[2, k] = (fs[1, k] - a[k]) / fs[0, k]
    return ist[1, k], t


@serial
def _scratch(d):
    return np.empty((3, d), np.float64), np.empty((2, d), np.int64)


@serial
def walk_cells(a, b, shape, out):
    """Write the ordered, face-connected cells crossed by segment ``a -> b`` into ``out``.

    Parameters
    ----------
    a, b : ndarray of float64, shape (d,)
        Endpoints in index coordinates.
    shape : ndarray of int64, shape (d,)
        Grid shape.
    out : ndarray of int64
        Receives the flat C-order cell indices; needs ``walk_count(a, b, shape)`` entries.

    Returns
    -------
    int
        Number of cells written, or ``TOO_SMALL`` / ``OUTSIDE`` / ``BAD_INPUT``.
    """
    fs, ist = _scratch(shape.shape[0])
    count, flat = _start(a, b, shape, fs, ist)
    if count < 0:
        return count
    if out.shape[0] < count:
        return TOO_SMALL
    out[0] = flat
    for j in range(1, count):
        df, _ = _step(a, fs, ist)
        flat += df
        out[j] = flat
    return count


@serial
def walk_cells_t(a, b, shape, out, t_out):
    """As :func:`walk_cells`, also writing the parameter interval of each cell.

    Parameters
    ----------
    a, b, shape, out
        As for :func:`walk_cells`.
    t_out : ndarray of float64
        Receives ``count + 1`` breakpoints: cell ``j`` spans ``[t_out[j], t_out[j + 1]]``
        of the segment ``a + t (b - a)``; ``t_out[0] = 0`` and ``t_out[count] = 1``.
        Breakpoints are non-decreasing (clamped to [0, 1]); corner-touched cells inserted
        at ties have a zero-length interval.

    Returns
    -------
    int
        As for :func:`walk_cells`; ``TOO_SMALL`` also if ``t_out`` is too short.
    """
    fs, ist = _scratch(shape.shape[0])
    count, flat = _start(a, b, shape, fs, ist)
    if count < 0:
        return count
    if out.shape[0] < count or t_out.shape[0] < count + 1:
        return TOO_SMALL
    out[0] = flat
    t_prev = 0.0
    t_out[0] = 0.0
    for j in range(1, count):
        df, t = _step(a, fs, ist)
        # Clamp: tolerance-ties and float-rule endpoints may give t a hair outside order.
        t_prev = min(max(t, t_prev), 1.0)
        flat += df
        out[j] = flat
        t_out[j] = t_prev
    t_out[count] = 1.0
    return count


@serial
def segment_samples(a, b, per_cell):
    """Number of samples for a dense (sampled) check of segment ``a -> b``.

    Uses the L-infinity length in cells, ``L = max_i |b_i - a_i|``: with
    ``n = ceil(per_cell * L) + 1`` evenly spaced samples (t = 0 and t = 1 included), every
    axis advances at most ``1 / per_cell`` cell widths between samples, which is what
    matters for axis-aligned cells. (The Euclidean length would oversample diagonals by up
    to sqrt(d).)

    Parameters
    ----------
    a, b : ndarray of float64, shape (d,)
        Endpoints in index coordinates.
    per_cell : float
        Samples per cell width crossed (the library default is 10).

    Returns
    -------
    int
        ``max(2, ceil(per_cell * L) + 1)``.
    """
    span = 0.0
    for i in range(a.shape[0]):
        span = max(span, abs(b[i] - a[i]))
    return max(np.int64(2), np.int64(np.ceil(per_cell * span)) + 1)
