"""Jitted kernels of the exact Euclidean distance transform ("clearance").

One separable pass per axis on squared distances, after Felzenszwalb & Huttenlocher (2012),
"Distance transforms of sampled functions", Theory of Computing 8, 415-428 (FH below).

Both aspects (+1 and -1) share one float32 intermediate ``g``: every cell holds the squared
distance of the transform of its *own* aspect so far (0 at state-0 cells). For aspect ``s``
the 1-D input is ``f_j = g_j`` where ``state_j == s`` and 0 elsewhere, plus zero sites at
-1 and n (the one-cell padding of zeros). A zero site hides everything behind it: for a
query on one side of a site ``p`` with ``f_p = 0``, any site ``k`` beyond ``p`` has
``(i - k)**2 + f_k >= (i - k)**2 > (i - p)**2``. So each maximal run of equal nonzero state
is transformed on its own, between its two bounding zero sites, and the two aspects are
done in the same sweep over a line. Short runs use a search that stops at the clearance
(cheaper than FH there), long ones FH (linear). A line of zeros costs a read and a write.

Exactness: every value is an integer. FH's intersection test is done by cross
multiplication instead of division, so it is exact in float64 (products stay far below
2**53 for lines up to ~10**5 cells). See ``edt.py`` for the float32 storage bound.

Memory access: a line along a non-last axis is strided. Lines are processed in tiles of up
to ``TILE`` lines that are adjacent in memory, so each read or write of the grid touches a
contiguous row of the tile (whole cache lines); the tile is transposed into line-major
scratch buffers. All-zero tiles (most of a workspace) are found by a streaming OR sweep
over the contiguous slab and written as zeros without being transposed. The scratch also
makes in-place use (``g_in is g_out``) safe: a tile is fully read before any of it is
written, and tiles are disjoint. Along the last axis lines are contiguous and need no tile.
"""

from __future__ import annotations

import numpy as np

from sgpgrid._jit import serial

TILE = 32  # lines per tile: 32 float32 = 2 cache lines per row of the grid
SWEEP = 128 * TILE  # columns per emptiness sweep: its OR accumulator stays in L1
WINDOW_RUN = 16  # longest run done by the stopping search (vs FH: 1.6x faster when dense)


@serial
def _run_envelope(f_line, a, b, out, v, h):
    """FH lower envelope of parabolas for the run [a, b) between zero sites a-1 and b.

    ``v`` holds the envelope's sites, ``h[k] = f(v[k]) + v[k]**2``. FH pops the top
    parabola when the new one's intersection with it lies at or left of the top's own
    left boundary: s(v[k], q) <= s(v[k-1], v[k]), with
    s(p, q) = (h_q - h_p) / (2 (q - p)). Both denominators are positive, so the test is
    done exactly by cross multiplication (the factor 2 cancels).
    """
    v[0] = a - 1
    h[0] = float(a - 1) * float(a - 1)  # zero site: f = 0
    k = 0
    for q in range(a, b + 1):
        fq = 0.0 if q == b else np.float64(f_line[q])
        hq = fq + float(q) * float(q)
        while k > 0:
            lhs = (hq - h[k]) * float(v[k] - v[k - 1])
            rhs = (h[k] - h[k - 1]) * float(q - v[k])
            if lhs <= rhs:
                k -= 1
            else:
                break
        k += 1
        v[k] = q
        h[k] = hq
    count = k + 1
    # Fill: the envelope's parabolas are minimal on consecutive intervals, and the
    # difference of two parabolas is linear, so advance while the next is no worse.
    k = 0
    for q in range(a, b):
        fk = h[k] - float(v[k]) * float(v[k])
        dk = float(q - v[k])
        cur = dk * dk + fk
        while k + 1 < count:
            dn = float(q - v[k + 1])
            nxt = dn * dn + (h[k + 1] - float(v[k + 1]) * float(v[k + 1]))
            if nxt <= cur:
                k += 1
                cur = nxt
            else:
                break
        out[q] = cur


@serial
def _run_window(f_line, a, b, out):
    """Exact minimum for the run [a, b) by a search that stops as soon as it can.

    ``u`` starts at the best of the cell itself and the two zero sites; a site at distance
    ``d`` costs at least ``d**2``, so the search ends once ``d**2 >= u``. The cost per cell
    is O(clearance), with no branchy envelope: faster than FH on the short runs of a
    cluttered grid; FH keeps long runs O(length).
    """
    for q in range(a, b):
        u = min(np.float64(f_line[q]), float(min(q - a + 1, b - q)) ** 2)
        d = 1
        while d * d < u:
            if q - d >= a:
                u = min(u, d * d + np.float64(f_line[q - d]))
            if q + d < b:
                u = min(u, d * d + np.float64(f_line[q + d]))
            d += 1
        out[q] = u


@serial
def _line(s_line, f_line, n, first, window_run, out, v, h):
    """One line: each maximal run of equal nonzero state, between its two zero sites."""
    j = 0
    while j < n:
        s = s_line[j]
        if s == 0:
            out[j] = 0.0
            j += 1
            continue
        a = j
        while j < n and s_line[j] == s:
            j += 1
        if first:  # f = +inf inside the run: the nearer zero site wins (FH, f = indicator)
            for k in range(a, j):
                d = min(k - a + 1, j - k)
                out[k] = d * d
        elif j - a <= window_run:
            _run_window(f_line, a, j, out)
        else:
            _run_envelope(f_line, a, j, out, v, h)


# Hot loops index 1-D slices with the bare loop counter, not ``array[offset + i]``: the
# computed index gets Numba's negative-index wraparound, which kept LLVM from vectorizing
# (measured: the OR sweep over a slab was 5-10x slower that way).


@serial
def _any_nonzero(values):
    """Whether a 1-D int8 array has a nonzero value (a branch-free OR: vectorizes)."""
    acc = np.int8(0)
    for i in range(values.size):
        acc |= values[i]
    return acc != 0


@serial
def _flag_tiles(state, slab, n, stride, tile, flags, acc):
    """Mark the tiles of a slab that hold a nonzero state.

    The slab ``(n, stride)`` is contiguous. Its rows are OR-ed into ``acc`` a span of
    columns at a time (contiguous, vectorized), and only the accumulated span is examined
    per tile, so an all-zero tile costs one streaming read of its states.
    """
    span = acc.size  # a multiple of tile
    for c0 in range(0, stride, span):
        m = min(span, stride - c0)
        a = acc[:m]
        a[:] = 0
        for j in range(n):
            start = slab + j * stride + c0
            row = state[start : start + m]
            for i in range(m):
                a[i] |= row[i]
        for t in range(c0 // tile, (c0 + m + tile - 1) // tile):
            flags[t] = _any_nonzero(a[t * tile - c0 : min((t + 1) * tile - c0, m)])


@serial
def _zero_empty_tiles(g_out, slab, n, stride, tile, flags):
    """Write 0 to every all-zero tile of a slab: contiguous spans of empty tiles per row."""
    nt = flags.size
    for j in range(n):
        row = slab + j * stride
        t = 0
        while t < nt:
            if flags[t]:
                t += 1
                continue
            t0 = t
            while t < nt and not flags[t]:
                t += 1
            g_out[row + t0 * tile : row + min(t * tile, stride)] = 0.0


@serial
def _gather_tile(state, g_in, base, stride, n, w, first, ts, tf, nz):
    """Copy ``w`` adjacent lines into line-major scratch, flagging the nonzero lines."""
    for j in range(n):
        row = state[base + j * stride : base + j * stride + w]
        for i in range(w):
            ts[i, j] = row[i]
    for i in range(w):
        nz[i] = _any_nonzero(ts[i])
    if not first:
        for j in range(n):
            row_g = g_in[base + j * stride : base + j * stride + w]
            for i in range(w):
                tf[i, j] = row_g[i]


@serial
def _scatter_tile(g_out, base, stride, n, w, finish, to):
    """Write ``w`` transformed lines back; sqrt (in float64, then rounded) if finishing."""
    for j in range(n):
        row = g_out[base + j * stride : base + j * stride + w]
        if finish:
            for i in range(w):
                row[i] = np.float32(np.sqrt(to[i, j]))
        else:
            for i in range(w):
                row[i] = np.float32(to[i, j])


@serial
def _write_line(g_line, out, finish):
    """Store one transformed contiguous line (sqrt in float64, then rounded, if finishing)."""
    if finish:
        for j in range(out.size):
            g_line[j] = np.float32(np.sqrt(out[j]))
    else:
        for j in range(out.size):
            g_line[j] = np.float32(out[j])


@serial
def _contiguous_pass(state, g_in, g_out, n_lines, n, first, finish, window_run):
    """The last axis (stride 1): lines are contiguous, so no tile is needed.

    Groups of ``TILE`` lines are first checked at once (one contiguous OR); an all-zero
    group is written as zeros without looking at its lines.
    """
    out = np.empty(n, np.float64)
    v = np.empty(n + 2, np.int64)
    h = np.empty(n + 2, np.float64)
    for l0 in range(0, n_lines, TILE):
        l1 = min(l0 + TILE, n_lines)
        if not _any_nonzero(state[l0 * n : l1 * n]):
            g_out[l0 * n : l1 * n] = 0.0
            continue
        for line in range(l0, l1):
            base = line * n
            s_line = state[base : base + n]
            if not _any_nonzero(s_line):
                g_out[base : base + n] = 0.0
            else:  # reads g_in only (not if first); out is scratch: g_in may be g_out
                _line(s_line, g_in[base : base + n], n, first, window_run, out, v, h)
                _write_line(g_out[base : base + n], out, finish)


@serial
def axis_pass(state, g_in, g_out, n_outer, n, stride, first, finish, window_run):
    """One separable pass over every line of a C-contiguous block along one axis.

    Parameters
    ----------
    state : 1-D int8 array
        The block, raveled in C order; viewed as ``(n_outer, n, stride)``.
    g_in : 1-D float32 array
        Squared distances so far (same layout); not read when ``first``.
    g_out : 1-D float32 array
        Output (same layout); may be ``g_in`` itself.
    n_outer, n, stride : int
        Product of the extents before the axis, the axis's extent, product after it.
    first : bool
        Transform the indicator (f = 0 / +inf) instead of ``g_in``.
    finish : bool
        Write ``sqrt`` of the result (the clearance) instead of squared distances.
    window_run : int
        Runs of at most this many cells use the stopping search, longer ones FH (both are
        exact; :data:`WINDOW_RUN` is the measured choice, tests force each).
    """
    if stride == 1:
        _contiguous_pass(state, g_in, g_out, n_outer, n, first, finish, window_run)
        return
    tile = min(stride, TILE)
    flags = np.empty((stride + tile - 1) // tile, np.bool_)
    acc = np.empty(SWEEP, np.int8)
    ts = np.empty((tile, n), np.int8)
    tf = np.empty((tile, n), np.float32)
    to = np.empty((tile, n), np.float64)
    nz = np.empty(tile, np.bool_)
    v = np.empty(n + 2, np.int64)
    h = np.empty(n + 2, np.float64)
    for o in range(n_outer):
        # The slab (n, stride) of one outer index is contiguous: find and zero its empty
        # tiles in streaming sweeps, then transform the others tile by tile.
        slab = o * n * stride
        _flag_tiles(state, slab, n, stride, tile, flags, acc)
        _zero_empty_tiles(g_out, slab, n, stride, tile, flags)
        for t in range(flags.size):
            if not flags[t]:
                continue
            base = slab + t * tile
            w = min(tile, stride - t * tile)
            _gather_tile(state, g_in, base, stride, n, w, first, ts, tf, nz)
            for i in range(w):
                if nz[i]:
                    _line(ts[i], tf[i], n, first, window_run, to[i], v, h)
                else:
                    to[i, :] = 0.0
            _scatter_tile(g_out, base, stride, n, w, finish, to)


@serial
def gather_nonzero(state, g, out):
    """``out[k] = g[i]`` for the k-th cell ``i`` (C order) whose state is not 0; the count.

    The compact form of a pass's squared distances: only cells of nonzero state can hold a
    nonzero value, and a workspace grid is about 99 % state 0.
    """
    k = 0
    for i in range(state.shape[0]):
        if state[i] != 0:
            out[k] = g[i]
            k += 1
    return k


@serial
def scatter_nonzero(state, values, out):
    """The inverse of :func:`gather_nonzero`: ``out[i] = values[k]`` at nonzero cells, else 0."""
    k = 0
    for i in range(state.shape[0]):
        if state[i] != 0:
            out[i] = values[k]
            k += 1
        else:
            out[i] = 0.0
