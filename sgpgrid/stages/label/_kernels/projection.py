"""Projection of a chunk onto position space (paper section 3.4), its nonempty rows only."""

from __future__ import annotations

from sgpgrid._jit import serial


@serial
def project_rows(
    state, labels, length, rows, orientations, largest_positive, largest_negative, out
):
    """OR a chunk's cells into position masks.

    The chunk is C-ordered with the position axes first, so cell ``p * orientations + o``
    is position ``p`` with orientation ``o``: one loop serves 3-D and 6-D grids alike.

    Parameters
    ----------
    state : int8[:]
        The chunk's states, flattened.
    labels : int[:]
        Its component ids (same layout); not read when ``largest_*`` are both 0.
    orientations : int
        Cells per position in the chunk (product of the orientation axes' extents; 1 for a
        fixed-orientation grid).
    length : int
        The chunk's last extent (cells per row).
    rows : int64[:]
        :func:`~sgpgrid.stages.label._kernels.unionfind.nonempty_rows` of ``state`` along its
        last axis (the only rows read). ``orientations`` is 1 or a multiple of the row
        length, so a row lies at one position or is one cell per position.
    largest_positive, largest_negative : int
        Ids of the largest component of each aspect (0 = none).
    out : uint8[4, positions]
        Rows: any positive, any negative, any in the largest positive component, any in
        the largest negative component. Set to 1 where true; never cleared.
    """
    use_labels = largest_positive != 0 or largest_negative != 0
    for row in rows:
        start = row * length
        row_position = start // orientations
        for i in range(start, start + length):
            v = state[i]
            if v == 0:
                continue
            p = i if orientations == 1 else row_position
            if v > 0:
                out[0, p] = 1
                if use_labels and labels[i] == largest_positive:
                    out[2, p] = 1
            else:
                out[1, p] = 1
                if use_labels and labels[i] == largest_negative:
                    out[3, p] = 1
