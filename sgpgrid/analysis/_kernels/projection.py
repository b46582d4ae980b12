"""Projection of a chunk onto position space (paper section 3.4), one pass per chunk."""

from __future__ import annotations

from sgpgrid._jit import serial


@serial
def project_block(state, labels, orientations, largest_positive, largest_negative, out):
    """OR a chunk's cells into position masks.

    The chunk is C-ordered with the position axes first, so cell ``p * orientations + o``
    is position ``p`` with orientation ``o``: one loop serves 3-D and 6-D grids alike.

    Parameters
    ----------
    state : int8[:]
        The chunk's states, flattened.
    labels : int32[:] or int64[:]
        Its component ids (same layout); ignored when ``largest_*`` are both 0.
    orientations : int
        Cells per position in the chunk (product of the orientation axes' extents; 1 for a
        fixed-orientation grid).
    largest_positive, largest_negative : int
        Ids of the largest component of each aspect (0 = none).
    out : uint8[4, positions]
        Rows: any positive, any negative, any in the largest positive component, any in
        the largest negative component. Set to 1 where true; never cleared.
    """
    positions = state.size // orientations
    use_labels = largest_positive != 0 or largest_negative != 0
    for p in range(positions):
        start = p * orientations
        for o in range(orientations):
            v = state[start + o]
            if v == 0:
                continue
            if v > 0:
                out[0, p] = 1
                if use_labels and labels[start + o] == largest_positive:
                    out[2, p] = 1
            else:
                out[1, p] = 1
                if use_labels and labels[start + o] == largest_negative:
                    out[3, p] = 1
