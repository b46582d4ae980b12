"""Union-find kernels of the out-of-core labeller (:mod:`sgpgrid.stages.label`).

Every kernel works on flattened C-order arrays with precomputed strides, so one compiled
function serves grids of any number of dimensions; the multi-index of the current cell is
kept by an odometer (increment the last axis, carry leftwards) instead of nested loops or
per-cell divisions.

Within a chunk, the label array itself is the union-find forest (see :func:`label_chunk`).
Across chunks, union-find uses path halving and union by rank. Global ids are int64: a chunk is
small, but the global equivalence table of a 41^6 grid has more than 2^31 entries.

Layout of a per-component statistics row (``STAT_*`` are column numbers; ``d`` = ndim)::

    aspect | cells | representative (global C-order flat index) | lo[0..d) | hi[0..d)

The representative is the component's first cell in global C order: within one chunk the
local C order agrees with the global one, so the minimum over chunks is chunking-free.
"""

from __future__ import annotations

import numpy as np

from sgpgrid._jit import inlined, serial

STAT_ASPECT = 0
STAT_CELLS = 1
STAT_REP = 2
STAT_LO = 3


@serial
def c_strides(shape):
    """Element strides of a C-contiguous array of ``shape``."""
    d = shape.size
    strides = np.empty(d, np.int64)
    step = np.int64(1)
    for a in range(d - 1, -1, -1):
        strides[a] = step
        step *= shape[a]
    return strides


@inlined
def _advance(coord, shape):
    # Odometer step to the next C-order cell.
    a = coord.size - 1
    while a >= 0:
        coord[a] += 1
        if coord[a] < shape[a]:
            return
        coord[a] = 0
        a -= 1


@inlined
def _seek(coord, lead, row, previous):
    """Point ``coord`` (the odometer over the leading axes) at ``row``; it was at
    ``previous`` (-2 for none): a step when the rows are consecutive, else a division."""
    if row == previous + 1:
        _advance(coord, lead)
        return
    rest = row
    for a in range(lead.size - 1, -1, -1):
        coord[a] = rest % lead[a]
        rest //= lead[a]


@inlined
def find(parent, x):
    """Root of ``x``, halving the path on the way."""
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


@serial
def union(parent, rank, x, y):
    """Merge the sets of ``x`` and ``y`` (union by rank)."""
    rx = find(parent, x)
    ry = find(parent, y)
    if rx == ry:
        return
    if rank[rx] < rank[ry]:
        parent[rx] = ry
    elif rank[rx] > rank[ry]:
        parent[ry] = rx
    else:
        parent[ry] = rx
        rank[rx] += 1


@inlined
def _find_in_place(forest, x):
    """Root of ``x`` in a forest stored as ``forest[i] = parent + 1``, halving the path."""
    while forest[x] - 1 != x:
        grandparent = forest[forest[x] - 1]
        forest[x] = grandparent
        x = grandparent - 1
    return x


@inlined
def _unite_run(state, out, v, head, stop, stride):
    """Unite the run ``[head, stop)`` (value ``v``, every cell pointing at ``head``) with
    each run of value ``v`` in the row ``stride`` cells back that it touches."""
    last = -1  # the parent pointer of the last neighbour cell united: same run, skip it
    for i in range(head, stop):
        other = i - stride
        if state[other] != v:
            last = -1
            continue
        if out[other] == last:
            continue
        last = out[other]
        ri = _find_in_place(out, head)
        ro = _find_in_place(out, other)
        if ri < ro:
            out[ro] = ri + 1
        elif ro < ri:
            out[ri] = ro + 1


@serial
def label_chunk(state, shape, rows, out):
    """Label the face-connected components of one chunk.

    Parameters
    ----------
    state : int8[:]
        The chunk, flattened in C order; values -1, 0, +1.
    shape : int64[:]
        The chunk's shape.
    rows : int64[:]
        :func:`nonempty_rows` of ``state``: every other row is all zero.
    out : int32[:]
        Zero-filled; receives local labels 1..k in order of first appearance (0 where
        ``state`` is 0).

    Returns
    -------
    int
        k, the number of components, or -1 if ``state`` holds a value other than -1, 0, 1.

    Notes
    -----
    ``out`` itself holds the union-find forest (``parent + 1``), so a chunk costs no memory
    beyond its state and its labels. Unions link the larger root to the smaller, and path
    halving only moves pointers to ancestors, so every pointer points to an earlier cell and
    each set's root is its first cell. One forward pass then resolves every cell in O(1):
    its parent was resolved before it.
    """
    d = shape.size
    strides = c_strides(shape)
    # Rows along the last axis, run by run: a run (consecutive cells of one value) is one
    # set from the start (every cell points at its first), and it is united once with each
    # run of a backward neighbour row that it touches, not once per touching cell. The
    # neighbour rows are read in order, so a chunk costs one cache miss per row and axis
    # rather than one per cell and axis.
    length = shape[d - 1]
    lead = shape[: d - 1]
    coord = np.zeros(d - 1, np.int64)
    previous = -2
    for row in rows:
        _seek(coord, lead, row, previous)
        previous = row
        start = row * length
        j = 0
        while j < length:
            v = state[start + j]
            if v == 0:
                j += 1
                continue
            if v != 1 and v != -1:
                return -1
            head = start + j
            end = j + 1
            while end < length and state[start + end] == v:
                end += 1
            for i in range(head, start + end):
                out[i] = head + 1
            for a in range(d - 1):
                if coord[a] == 0:
                    continue
                _unite_run(state, out, v, head, start + end, strides[a])
            j = end
    # Resolve in place: a root (pointing at itself) opens the next label; any other cell
    # copies its parent's label, final already because the parent is an earlier cell.
    k = 0
    for row in rows:
        for i in range(row * length, (row + 1) * length):
            if state[i] == 0:
                continue
            parent = out[i] - 1
            if parent == i:
                k += 1
                out[i] = k
            else:
                out[i] = out[parent]
    return k


@serial
def nonempty_rows(state, length):
    """The rows (of ``length`` cells, in order) that may hold a nonzero cell; all others
    are certainly all zero.

    The chunk is scanned eight cells at a time; a nonzero word flags every row it touches,
    so a few empty rows may be listed (the kernels check each cell anyway) and no nonempty
    one is missed. Most rows of a workspace chunk are empty, and every pass skips them.
    """
    count = state.size // length
    flags = np.zeros(count, np.uint8)
    words = state.size // 8
    packed = state[: words * 8].view(np.uint64)
    for w in range(words):
        if packed[w] != 0:
            last = min((w * 8 + 7) // length, count - 1)
            for r in range((w * 8) // length, last + 1):
                flags[r] = 1
    for i in range(words * 8, state.size):
        if state[i] != 0:
            flags[i // length] = 1
    return np.flatnonzero(flags).astype(np.int64)


@serial
def clear_rows(values, length, rows):
    """Zero the listed rows (of ``length`` cells) of a flat array."""
    for row in rows:
        for i in range(row * length, (row + 1) * length):
            values[i] = 0


@serial
def relabel_by_sign(state, length, rows, negative_id, positive_id, out):
    """``out`` = ``positive_id`` where state is +1, ``negative_id`` where -1; ``out`` is
    zero-filled by the caller and only the :func:`nonempty_rows` are touched."""
    for row in rows:
        start = row * length
        for i in range(start, start + length):
            v = state[i]
            out[i] = positive_id if v > 0 else (negative_id if v < 0 else 0)


@serial
def chunk_stats(state, labels, shape, rows, k, origin, grid_strides):
    """Statistics rows of the ``k`` local components of one chunk.

    Parameters
    ----------
    state : int8[:]
        The chunk, flattened.
    labels : int32[:]
        Its local labels from :func:`label_chunk`.
    shape : int64[:]
        The chunk's shape.
    rows : int64[:]
        :func:`nonempty_rows` of ``state``.
    k : int
        Number of local components.
    origin : int64[:]
        Global index of the chunk's first cell.
    grid_strides : int64[:]
        C-order strides of the whole grid, to form global flat indices.

    Returns
    -------
    int64[k, 3 + 2 d]
        One row per local label (row ``l - 1`` for label ``l``), layout in the module doc.
    """
    d = shape.size
    stats = np.zeros((k, STAT_LO + 2 * d), np.int64)
    length = shape[d - 1]
    lead = shape[: d - 1]
    coord = np.zeros(d, np.int64)  # coord[d - 1] is set per cell; the odometer runs on lead
    lead_coord = coord[: d - 1]
    previous = -2
    for row in rows:
        _seek(lead_coord, lead, row, previous)
        previous = row
        start = row * length
        for j in range(length):
            lab = labels[start + j]
            if lab == 0:
                continue
            coord[d - 1] = j
            r = lab - 1
            if stats[r, STAT_CELLS] == 0:
                stats[r, STAT_ASPECT] = state[start + j]
                flat = np.int64(0)
                for a in range(d):
                    g = origin[a] + coord[a]
                    flat += g * grid_strides[a]
                    stats[r, STAT_LO + a] = g
                    stats[r, STAT_LO + d + a] = g
                stats[r, STAT_REP] = flat
            else:
                for a in range(d):
                    g = origin[a] + coord[a]
                    if g < stats[r, STAT_LO + a]:
                        stats[r, STAT_LO + a] = g
                    if g > stats[r, STAT_LO + d + a]:
                        stats[r, STAT_LO + d + a] = g
            stats[r, STAT_CELLS] += 1
    return stats


@serial
def union_sparse_faces(parent, rank, cells_a, signed_a, cells_b, signed_b, offset_a, offset_b):
    """Union the provisional ids of touching same-aspect cells across one chunk face.

    ``cells_*`` are the two sides' ascending flat positions within the face; a merge-join
    finds the positions present on both sides. Local label ``l`` of a chunk with offset
    ``o`` is provisional id ``o + l - 1``.
    """
    i = 0
    j = 0
    prev_x = np.int32(0)
    prev_y = np.int32(0)
    while i < cells_a.size and j < cells_b.size:
        if cells_a[i] < cells_b[j]:
            i += 1
        elif cells_a[i] > cells_b[j]:
            j += 1
        else:
            x = signed_a[i]
            y = signed_b[j]
            i += 1
            j += 1
            # runs of the same pair are common along a face: one union per run suffices
            if x == prev_x and y == prev_y:
                continue
            prev_x = x
            prev_y = y
            if x > 0 and y > 0:
                union(parent, rank, offset_a + x - 1, offset_b + y - 1)
            elif x < 0 and y < 0:
                union(parent, rank, offset_a - x - 1, offset_b - y - 1)


@serial
def resolve_roots(parent):
    """Root of every entry, fully compressed (returns a new int64 array)."""
    roots = np.empty(parent.size, np.int64)
    for i in range(parent.size):
        roots[i] = find(parent, np.int64(i))
    return roots


@serial
def reduce_stats(roots, stats):
    """Fold every non-root statistics row into its root's row, in place.

    A non-root row is read exactly once and never written, and a root row already holds
    its own values, so one sweep suffices and no second table is needed.
    """
    d = (stats.shape[1] - STAT_LO) // 2
    for i in range(roots.size):
        r = roots[i]
        if r == i:
            continue
        stats[r, STAT_CELLS] += stats[i, STAT_CELLS]
        if stats[i, STAT_REP] < stats[r, STAT_REP]:
            stats[r, STAT_REP] = stats[i, STAT_REP]
        for a in range(d):
            if stats[i, STAT_LO + a] < stats[r, STAT_LO + a]:
                stats[r, STAT_LO + a] = stats[i, STAT_LO + a]
            if stats[i, STAT_LO + d + a] > stats[r, STAT_LO + d + a]:
                stats[r, STAT_LO + d + a] = stats[i, STAT_LO + d + a]


@serial
def relabel(length, rows, local, lookup, out):
    """``out[i] = lookup[local[i]]`` in the :func:`nonempty_rows`; ``out`` is zero-filled
    by the caller (``lookup[0]`` is 0, so ``out`` may be ``local`` itself)."""
    for row in rows:
        start = row * length
        for i in range(start, start + length):
            out[i] = lookup[local[i]]
