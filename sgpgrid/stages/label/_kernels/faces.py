"""The nonzero cells of a chunk's boundary hyperplanes, from its nonempty rows only.

A chunk is walked row by row along its last axis (only the rows
:func:`~sgpgrid.stages.label._kernels.unionfind.nonempty_rows` lists). A row lies on the
lower (upper) face of axis ``a < d - 1`` when its coordinate there is 0 (the last one); on
the last axis's faces every row has one cell, its first (last).
A cell's position on the face of axis ``a`` is its C-order index over the other axes, so a
walk in chunk C order lists every face's cells in ascending order, as the merge-join of
:func:`~sgpgrid.stages.label._kernels.unionfind.union_sparse_faces` needs.
"""

from __future__ import annotations

import numpy as np

from sgpgrid._jit import serial
from sgpgrid.stages.label._kernels.unionfind import _seek


@serial
def _face_strides(shape):
    """``strides[a, b]``: C-order stride of axis ``b`` on the face normal to axis ``a``."""
    d = shape.size
    strides = np.zeros((d, d), np.int64)
    for a in range(d):
        step = np.int64(1)
        for b in range(d - 1, -1, -1):
            if b == a:
                continue
            strides[a, b] = step
            step *= shape[b]
    return strides


@serial
def walk_faces(state, labels, shape, rows, wanted, offsets, cells, signed, fill):
    """Count (``fill`` False) or list (``fill`` True) the nonzero cells of the wanted faces.

    Parameters
    ----------
    state : int8[:]
        The chunk, flattened in C order.
    labels : int32[:]
        Its local labels (:func:`~sgpgrid.stages.label._kernels.unionfind.label_chunk`).
    shape : int64[:]
        The chunk's shape (``d`` axes).
    rows : int64[:]
        :func:`~sgpgrid.stages.label._kernels.unionfind.nonempty_rows` of ``state``.
    wanted : bool[:]
        ``2 d`` flags, face ``2 a`` the lower and ``2 a + 1`` the upper face of axis ``a``.
    offsets : int64[:]
        Where each face's cells start in ``cells`` / ``signed`` (read when filling).
    cells, signed : int32[:]
        Receive, per face, the face positions and the signed labels (label times state).
    fill : bool

    Returns
    -------
    int64[2 d]
        The number of cells of each face.
    """
    d = shape.size
    length = shape[d - 1]
    lead = shape[: d - 1]
    strides = _face_strides(shape)
    coord = np.zeros(d - 1, np.int64)
    filled = np.zeros(2 * d, np.int64)
    previous = -2
    for row in rows:
        _seek(coord, lead, row, previous)
        previous = row
        start = row * length
        for a in range(d):
            for side in range(2):
                face = 2 * a + side
                edge = 0 if side == 0 else shape[a] - 1
                if not wanted[face] or (a < d - 1 and coord[a] != edge):
                    continue
                base = np.int64(0)
                for b in range(d - 1):
                    base += coord[b] * strides[a, b]
                # a row meets the last axis's faces in one cell (base is then its
                # position); it lies on another axis's face with all its cells
                first, stop = (edge, edge + 1) if a == d - 1 else (0, length)
                for j in range(first, stop):
                    v = state[start + j]
                    if v == 0:
                        continue
                    if fill:
                        slot = offsets[face] + filled[face]
                        cells[slot] = base if a == d - 1 else base + j
                        signed[slot] = labels[start + j] * v
                    filled[face] += 1
    return filled
