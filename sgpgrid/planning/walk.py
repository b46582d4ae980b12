"""Typed public wrapper of the segment cell walk (see :mod:`sgpgrid.planning._kernels.walk`).

Validates and converts inputs, allocates outputs (retrying when a caller-supplied buffer
is too small) and returns N-D cell indices, shape ``(k, d)``, for users; the kernels work
on flat C-order indices, which these functions also return on request (``flat=True``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sgpgrid.errors import InputError
from sgpgrid.planning._kernels import cellset as wsk
from sgpgrid.planning._kernels import walk as wk
from sgpgrid.planning._kernels import walk_batch as wbk

MAX_CELLS = 2**62  # flat indices must fit in int64


def as_shape(shape: ArrayLike) -> NDArray[np.int64]:
    """Grid shape as a validated int64 array (every side >= 1, flat indices fit int64)."""
    s = np.asarray(shape, dtype=np.int64).reshape(-1)
    if s.size < 1 or np.any(s < 1):
        raise InputError(f"shape must have >= 1 axes, all >= 1; got {shape!r}")
    if float(np.prod(s.astype(float))) >= MAX_CELLS:
        raise InputError(f"grid {shape!r} has too many cells for int64 flat indices")
    return s


def _points(p: ArrayLike, d: int, name: str, batch: bool = False) -> NDArray[np.float64]:
    """Contiguous float64 point(s) with d coordinates, shape (d,) or (m, d)."""
    q = np.ascontiguousarray(p, dtype=np.float64)
    want = 2 if batch else 1
    if q.ndim != want or q.shape[-1] != d:
        raise InputError(f"{name} must have shape {'(m, d)' if batch else '(d,)'} with d={d}")
    return q


def _check(code: int, a: NDArray, b: NDArray) -> None:
    if code == wk.OUTSIDE:
        raise InputError(f"segment {a} -> {b} leaves the grid (or has NaN coordinates)")
    if code < 0:
        raise InputError(f"walk failed with code {code}")


def _unflatten(flat: NDArray[np.int64], shape: NDArray[np.int64]) -> NDArray[np.int64]:
    return np.stack(np.unravel_index(flat, tuple(shape)), axis=-1).astype(np.int64)


def walk_cells(
    a: ArrayLike,
    b: ArrayLike,
    shape: ArrayLike,
    *,
    flat: bool = False,
    return_t: bool = False,
    out: NDArray[np.int64] | None = None,
):
    """Cells crossed by the segment ``a -> b``, in order, face-connected.

    Parameters
    ----------
    a, b : array_like, shape (d,)
        Endpoints in index coordinates (node ``k`` at ``k``, cell ``floor(u + 0.5)``).
    shape : array_like of int, shape (d,)
        Grid shape.
    flat : bool
        Return flat C-order indices ``(k,)`` instead of N-D indices ``(k, d)``.
    return_t : bool
        Also return ``(t_enter, t_exit)``, each ``(k,)``: the parameter interval of the
        segment ``a + t (b - a)`` inside each cell (zero-length for corner-touched cells).
    out : ndarray of int64, optional
        Reusable buffer for the flat walk; replaced by an exact-size one if too small.

    Returns
    -------
    cells : ndarray of int64
        ``(k, d)`` or ``(k,)``; ``k = 1 + sum_i |cell(b)_i - cell(a)_i|``.
    (t_enter, t_exit) : tuple of ndarray of float64
        Only if ``return_t``.

    Raises
    ------
    InputError
        If the inputs are malformed or the segment leaves the grid (a ``ValueError``).
    """
    s = as_shape(shape)
    a_, b_ = _points(a, s.size, "a"), _points(b, s.size, "b")
    buf = np.empty(0, np.int64) if out is None else out
    while True:
        t = np.empty(buf.size + 1) if return_t else None
        n = wk.walk_cells_t(a_, b_, s, buf, t) if return_t else wk.walk_cells(a_, b_, s, buf)
        if n != wk.TOO_SMALL:
            break
        # The exact count is cheap (O(d)), so one retry always suffices.
        buf = np.empty(wk.walk_count(a_, b_, s), np.int64)
    _check(n, a_, b_)
    cells = buf[:n].copy() if flat else _unflatten(buf[:n], s)
    if return_t:
        return cells, (t[:n].copy(), t[1 : n + 1].copy())
    return cells


def walk_cells_batch(A: ArrayLike, B: ArrayLike, shape: ArrayLike, *, flat: bool = True):
    """Walks of many segments ``A[k] -> B[k]``, concatenated (two-pass, parallel).

    Parameters
    ----------
    A, B : array_like, shape (m, d)
        Segment endpoints.
    shape : array_like of int, shape (d,)
        Grid shape.
    flat : bool
        Return flat indices ``(total,)`` (default) or N-D indices ``(total, d)``.

    Returns
    -------
    offsets : ndarray of int64, shape (m + 1,)
        Segment ``k`` owns ``cells[offsets[k]:offsets[k + 1]]``.
    cells : ndarray of int64
        The concatenated walks.
    inside : ndarray of bool, shape (m,)
        False for segments that leave the grid (they own no cells).
    """
    s = as_shape(shape)
    A_, B_ = _points(A, s.size, "A", batch=True), _points(B, s.size, "B", batch=True)
    if A_.shape != B_.shape:
        raise InputError("A and B must have the same shape")
    counts = np.empty(A_.shape[0], np.int64)
    wbk.walk_counts(A_, B_, s, counts)
    offsets = np.empty(A_.shape[0] + 1, np.int64)
    cells = np.empty(wbk.counts_to_offsets(counts, offsets), np.int64)
    if wbk.walk_cells_batch(A_, B_, s, offsets, cells) != 0:
        raise RuntimeError("walk count mismatch (kernel bug)")
    return offsets, (cells if flat else _unflatten(cells, s)), counts > 0


def make_cell_set(cells: ArrayLike, shape: ArrayLike, values: ArrayLike | None = None):
    """Sorted unique flat cell indices (and aligned values) for the set kernels.

    Parameters
    ----------
    cells : array_like of int
        N-D indices ``(m, d)`` or flat indices ``(m,)``; must lie in the grid.
    shape : array_like of int, shape (d,)
        Grid shape.
    values : array_like of float, shape (m,), optional
        Per-cell weights; for duplicate cells the first occurrence wins.

    Returns
    -------
    sorted_cells : ndarray of int64
    sorted_values : ndarray of float64 or None
    """
    s = as_shape(shape)
    c = np.asarray(cells, dtype=np.int64)
    if c.ndim == 2:
        c = np.ravel_multi_index(tuple(c.T), tuple(s))
    elif c.ndim != 1 or np.any((c < 0) | (c >= np.prod(s))):
        raise InputError("cells must be (m, d) indices or (m,) flat indices in the grid")
    uniq, first = np.unique(c, return_index=True)
    if values is None:
        return uniq.astype(np.int64), None
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    if v.size != c.size or not np.all(np.isfinite(v)):
        raise InputError("values must be finite, one per cell")
    return uniq.astype(np.int64), np.ascontiguousarray(v[first])


def _sorted(cells: ArrayLike) -> NDArray[np.int64]:
    c = np.ascontiguousarray(cells, dtype=np.int64)
    if c.ndim != 1 or (c.size > 1 and np.any(c[1:] <= c[:-1])):
        raise InputError("sorted_cells must be strictly increasing and 1-D (make_cell_set)")
    return c


def segment_in_set(a: ArrayLike, b: ArrayLike, shape: ArrayLike, sorted_cells) -> bool:
    """True if every cell of the walk ``a -> b`` is in ``sorted_cells`` (False if outside)."""
    s = as_shape(shape)
    a_, b_ = _points(a, s.size, "a"), _points(b, s.size, "b")
    return bool(wsk.segment_in_set(a_, b_, s, _sorted(sorted_cells)))


def segment_cost(a, b, shape, sorted_cells, cell_values) -> float:
    """Integral of the per-cell weight along ``a -> b``; ``inf`` if it leaves the set.

    See :func:`sgpgrid.planning._kernels.cellset.segment_cost`; ``sorted_cells`` and
    ``cell_values`` come from :func:`make_cell_set`.
    """
    s = as_shape(shape)
    a_, b_ = _points(a, s.size, "a"), _points(b, s.size, "b")
    c, v = _sorted(sorted_cells), np.ascontiguousarray(cell_values, dtype=np.float64)
    if v.shape != c.shape:
        raise InputError("cell_values must align with sorted_cells")
    return float(wsk.segment_cost(a_, b_, s, c, v))


def segments_in_set(A: ArrayLike, B: ArrayLike, shape: ArrayLike, sorted_cells):
    """:func:`segment_in_set` for many segments (parallel); bool array ``(m,)``."""
    s = as_shape(shape)
    A_, B_ = _points(A, s.size, "A", batch=True), _points(B, s.size, "B", batch=True)
    out = np.empty(A_.shape[0], np.bool_)
    wbk.segments_in_set(A_, B_, s, _sorted(sorted_cells), out)
    return out


def segment_samples(a: ArrayLike, b: ArrayLike, per_cell: float = 10.0) -> int:
    """Sample count for a dense check: ``max(2, ceil(per_cell * max_i |b_i - a_i|) + 1)``."""
    a_ = np.ascontiguousarray(a, dtype=np.float64).reshape(-1)
    b_ = _points(b, a_.size, "b")
    if not per_cell > 0:
        raise InputError("per_cell must be positive")
    return int(wk.segment_samples(a_, b_, float(per_cell)))


def segments_cost(A: ArrayLike, B: ArrayLike, shape: ArrayLike, sorted_cells, cell_values):
    """:func:`segment_cost` for many segments (parallel); float array ``(m,)``."""
    s = as_shape(shape)
    A_, B_ = _points(A, s.size, "A", batch=True), _points(B, s.size, "B", batch=True)
    c, v = _sorted(sorted_cells), np.ascontiguousarray(cell_values, dtype=np.float64)
    if v.shape != c.shape:
        raise InputError("cell_values must align with sorted_cells")
    out = np.empty(A_.shape[0])
    wbk.segments_cost(A_, B_, s, c, v, out)
    return out
