"""Batch (many segments) versions of the walk kernels, embarrassingly parallel.

Two-pass design for the walk itself: :func:`walk_counts` gives every segment's exact cell count
in O(d) (no walking, see :func:`sgpgrid.planning._kernels.walk.walk_count`), the caller turns
the counts into offsets (a prefix sum) and allocates once, then :func:`walk_cells_batch` fills
each segment's slice. Every segment reads only its own inputs and writes only its own outputs,
so results are identical for any number of threads.

Each kernel body is compiled twice from the same Python function: ``*_serial`` with the
serial decorator (``prange`` runs as ``range``; for callers that already run one kernel per
thread) and the unsuffixed name with the parallel decorator.
"""

import numba

from sgpgrid._jit import parallel, serial
from sgpgrid.planning._kernels.cellset import segment_cost, segment_in_set
from sgpgrid.planning._kernels.walk import walk_cells, walk_count


def _walk_counts(A, B, shape, counts):
    """Cell count of each segment ``A[k] -> B[k]`` (or a negative code) into ``counts``.

    Parameters
    ----------
    A, B : ndarray of float64, shape (m, d)
        Segment endpoints in index coordinates.
    shape : ndarray of int64, shape (d,)
        Grid shape.
    counts : ndarray of int64, shape (m,)
        Receives :func:`sgpgrid.planning._kernels.walk.walk_count` of each segment.
    """
    for k in numba.prange(A.shape[0]):
        counts[k] = walk_count(A[k], B[k], shape)


def _walk_cells_batch(A, B, shape, offsets, cells_out):
    """Walk every segment into ``cells_out[offsets[k]:offsets[k + 1]]``.

    Parameters
    ----------
    A, B, shape
        As for :func:`walk_counts`.
    offsets : ndarray of int64, shape (m + 1,)
        Prefix sum of the counts, with segments outside the grid given zero cells.
    cells_out : ndarray of int64, shape (offsets[-1],)
        Receives the flat cell indices.

    Returns
    -------
    int
        Number of segments whose slice length did not match their walk (0 when the
        offsets come from :func:`walk_counts`; segments with empty slices are skipped).
    """
    bad = 0
    for k in numba.prange(A.shape[0]):
        lo = offsets[k]
        hi = offsets[k + 1]
        if hi > lo and walk_cells(A[k], B[k], shape, cells_out[lo:hi]) != hi - lo:
            bad += 1
    return bad


def _segments_in_set(A, B, shape, sorted_cells, out):
    """:func:`~sgpgrid.planning._kernels.cellset.segment_in_set` for every segment, into
    ``out`` (bool)."""
    for k in numba.prange(A.shape[0]):
        out[k] = segment_in_set(A[k], B[k], shape, sorted_cells)


def _segments_cost(A, B, shape, sorted_cells, cell_values, out):
    """:func:`~sgpgrid.planning._kernels.cellset.segment_cost` for every segment, into
    ``out`` (float64)."""
    for k in numba.prange(A.shape[0]):
        out[k] = segment_cost(A[k], B[k], shape, sorted_cells, cell_values)


def _offsets(counts, offsets):
    """Prefix sum of ``max(count, 0)`` into ``offsets`` (m + 1; errors are negative): total."""
    offsets[0] = 0
    for k in range(counts.shape[0]):
        offsets[k + 1] = offsets[k] + max(counts[k], 0)
    return offsets[counts.shape[0]]


walk_counts = parallel(_walk_counts)
walk_cells_batch = parallel(_walk_cells_batch)
segments_in_set = parallel(_segments_in_set)
segments_cost = parallel(_segments_cost)
walk_counts_serial = serial(_walk_counts)
walk_cells_batch_serial = serial(_walk_cells_batch)
segments_in_set_serial = serial(_segments_in_set)
segments_cost_serial = serial(_segments_cost)
counts_to_offsets = serial(_offsets)
