"""A deterministic, order-free sample of one component's cells (docs/sweeps.md).

A cell is taken when a mixing hash of its global flat index falls in one residue class, so
the sample is the same whichever way the grid is cut into chunks or walked.
"""

from __future__ import annotations

import numpy as np

from sgpgrid._jit import inlined, serial

_MIX = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing's multiplier (2^64 / golden ratio)


@inlined
def taken(flat, stride):
    """Whether the cell at global flat index ``flat`` is in the sample of spacing ``stride``."""
    h = np.uint64(flat) * _MIX
    h ^= h >> np.uint64(29)
    return h % np.uint64(stride) == np.uint64(0)


@serial
def sample_cells(labels, rows, length, wanted, stride, grid_index, out):
    """Global flat indices of the sampled cells labelled ``wanted``, in C order, into ``out``.

    Parameters
    ----------
    labels : int32[:] or int64[:]
        A block's labels, flattened in C order.
    rows : int64[:]
        Its nonempty rows (along the last axis, ``length`` cells each).
    length : int
        Cells per row.
    wanted : int
        The label to sample.
    stride : int
        A cell is taken with probability about 1 / ``stride``.
    grid_index : int64[:]
        The global flat index of each row's first cell (``rows.size`` entries).
    out : int64[:]
        Receives the indices; its size is the most taken.

    Returns
    -------
    int
        The number of indices written.
    """
    count = 0
    for r in range(rows.shape[0]):
        start = rows[r] * length
        for j in range(length):
            if labels[start + j] == wanted:
                flat = grid_index[r] + j
                if taken(flat, stride):
                    if count == out.shape[0]:
                        return count
                    out[count] = flat
                    count += 1
    return count
