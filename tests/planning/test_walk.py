"""Property tests of the segment cell walk against brute-force and exact oracles."""

from __future__ import annotations

import os
from fractions import Fraction

import numba
import numpy as np
import pytest
import walk_reference as ref
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sgpgrid.planning import walk
from sgpgrid.planning._kernels import cellset as wsk
from sgpgrid.planning._kernels import walk as wk
from sgpgrid.planning._kernels import walk_batch as wbk

# WALK_EXAMPLES=5000 for a longer soak; the default keeps the suite well under 90 s.
SETTINGS = settings(
    max_examples=int(os.environ.get("WALK_EXAMPLES", "400")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
TIGHT = Fraction(1, 10**9)  # near-ties closer than this are ambiguous in float64


def _coord(draw, n: int) -> float:
    """One coordinate inside [-0.5, n - 0.5): uniform, node, boundary or next to one."""
    kind = draw(st.sampled_from(["uniform", "node", "boundary", "near"]))
    if kind == "uniform":
        return draw(st.floats(-0.5, n - 0.5, exclude_max=True))
    k = draw(st.integers(0, n - 1))
    if kind == "node":
        return float(k)
    if kind == "boundary":
        return k - 0.5
    x = np.nextafter(k + draw(st.sampled_from([-0.5, 0.5])), draw(st.sampled_from([-9, 9])))
    return float(np.clip(x, -0.5, np.nextafter(n - 0.5, -1)))


@st.composite
def segments(draw, dims=(1, 6)):
    """(a, b, shape): free, node-to-node, axis-aligned or exactly diagonal segments."""
    d = draw(st.integers(*dims))
    shape = np.array(draw(st.lists(st.integers(2, 12), min_size=d, max_size=d)), np.int64)
    a = np.array([_coord(draw, n) for n in shape])
    kind = draw(st.sampled_from(["free", "nodes", "axis", "diagonal"]))
    if kind == "nodes":
        a = np.round(a).clip(0, shape - 1)
    if kind in ("free", "nodes"):
        b = np.array([_coord(draw, n) for n in shape])
        b = np.round(b).clip(0, shape - 1) if kind == "nodes" else b
    elif kind == "axis":
        b = a.copy()
        i = draw(st.integers(0, d - 1))
        b[i] = _coord(draw, shape[i])
    else:  # a + c * signs: every axis reaches a boundary at the same t (corner ties)
        signs = np.array(draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=d, max_size=d)))
        room = np.where(signs > 0, shape - 0.5 - a, a + 0.5).min()
        c = draw(st.integers(0, max(0, int(2 * room) - 1))) / 2.0
        b = a + c * signs
    return a, b, shape


def _resolvable(a, b) -> bool:
    """False if an axis changes cell while moving < 1e-6: the sampler's own rounding
    (~1e-15 / |b_i - a_i| in t) then does not resolve where it crosses."""
    return not np.any((ref.float_cell(a) != ref.float_cell(b)) & (np.abs(b - a) < 1e-6))


def _walk(a, b, shape):
    out = np.empty(wk.walk_count(a, b, shape), np.int64)
    t = np.empty(out.size + 1)
    assert wk.walk_cells_t(a, b, shape, out, t) == out.size
    return out, t


@SETTINGS
@given(segments())
def test_walk_properties(seg):
    a, b, shape = seg
    flat, t = _walk(a, b, shape)
    cells = walk.walk_cells(a, b, shape)
    assert np.array_equal(np.ravel_multi_index(tuple(cells.T), tuple(shape)), flat)
    ca, cb = ref.float_cell(a), ref.float_cell(b)
    # (a) face-connected, (c) endpoints, (d) no repeats, (e) exact length.
    assert np.all(np.abs(np.diff(cells, axis=0)).sum(axis=1) == 1)
    assert np.array_equal(cells[0], ca) and np.array_equal(cells[-1], cb)
    assert np.unique(flat).size == flat.size
    assert flat.size == 1 + np.abs(cb - ca).sum()
    # Parameter intervals: from 0 to 1, non-decreasing.
    assert t[0] == 0.0 and t[-1] == 1.0 and np.all(np.diff(t) >= 0)
    walked = {tuple(c) for c in cells}
    # (b) dense sampling (see _resolvable).
    if _resolvable(a, b):
        sampled = {tuple(c) for c in ref.sampled_cells(a, b)}
        assert sampled <= walked, sorted(sampled - walked)
    # Exact oracles (rational arithmetic), unless a near-tie makes float order ambiguous.
    exact_cells, exact_t, gap = ref.exact_walk(a, b)
    if gap is None or gap > TIGHT:
        assert ref.exact_touched_cells(a, b) <= walked
        assert [tuple(c) for c in cells] == exact_cells
        clamped = np.maximum.accumulate(np.clip([float(x) for x in exact_t], 0, 1))
        np.testing.assert_allclose(t[1:-1], clamped, rtol=0, atol=1e-9)


@SETTINGS
@given(segments(dims=(2, 6)), st.floats(0.0, 1.0), st.integers(1, 5), st.data())
def test_rounded_ties_keep_the_tie_order(seg, frac, c, data):
    """Exact corner ties perturbed by input rounding still resolve in the documented order."""
    _, _, shape = seg
    d = shape.size
    signs = data.draw(st.lists(st.sampled_from([-1, 1]), min_size=d, max_size=d))
    k = shape // 2 - np.arange(d) % 2  # differing integer parts: rounding differs per axis
    ideal_a = [Fraction(frac) / 2 + int(x) for x in k]
    ideal_b = [x + c * s for x, s in zip(ideal_a, signs, strict=True)]
    a = np.array([float(x) for x in ideal_a])  # rounded: fractional parts now differ
    b = a + c * np.array(signs, dtype=float)
    cells, _, _ = ref.walk_fractions(ideal_a, ideal_b)
    inside = np.all((np.array(cells) >= 0) & (np.array(cells) < shape))
    if not inside or list(ref.float_cell(a)) != list(cells[0]):
        return  # off the grid, or rounding moved an endpoint across a boundary
    if list(ref.float_cell(b)) != list(cells[-1]):
        return
    assert [tuple(x) for x in walk.walk_cells(a, b, shape)] == cells


def test_known_tie_and_boundary_cases():
    shape = np.array([5, 5], np.int64)
    # Through the corner (1.5, 0.5): axis 0 first, corner cell (2, 0) has zero length.
    cells, (t0, t1) = walk.walk_cells([0.0, 0.0], [3.0, 1.0], shape, return_t=True)
    assert cells.tolist() == [[0, 0], [1, 0], [2, 0], [2, 1], [3, 1]]
    assert t0[2] == t1[2] == 0.5
    # Through (0.5, 0.5) with axis 1 going down: that point lies in cell (1, 1), so the
    # upward axis 0 steps first (lowest-axis-first would give (0, 0) and miss (1, 1)).
    assert walk.walk_cells([0, 1], [1, 0], shape).tolist() == [[0, 1], [1, 1], [1, 0]]
    assert walk.walk_cells([1, 0], [0, 1], shape).tolist() == [[1, 0], [1, 1], [0, 1]]
    # Starting exactly on a boundary: u = 0.5 lies in cell 1 and leaves it at t = 0.
    cells, (t0, t1) = walk.walk_cells([0.5, 2.0], [-0.5, 2.0], shape, return_t=True)
    assert cells.tolist() == [[1, 2], [0, 2]] and t1[0] == 0.0
    # floor(u + 0.5) rounds 0.5 - 2**-54 up to cell 1: the walk follows the rule.
    u = float(np.nextafter(0.5, 0.0))
    assert walk.walk_cells([u, 0.0], [0.0, 0.0], shape).tolist() == [[1, 0], [0, 0]]
    assert walk.walk_cells([3.0, 3.0], [3.0, 3.0], shape).tolist() == [[3, 3]]


def test_error_codes_and_retry():
    shape = np.array([4, 4], np.int64)
    a, b = np.array([0.0, 0.0]), np.array([3.0, 3.0])
    assert wk.walk_cells(a, b, shape, np.empty(6, np.int64)) == wk.TOO_SMALL
    assert wk.walk_cells(a, np.array([3.5, 0.0]), shape, np.empty(9, np.int64)) == wk.OUTSIDE
    assert wk.walk_cells(a, np.array([np.nan, 0.0]), shape, np.empty(9, np.int64)) == -2
    assert wk.walk_cells(a, np.zeros(3), shape, np.empty(9, np.int64)) == wk.BAD_INPUT
    assert wk.walk_cells(np.array([-0.5, 0.0]), b, shape, np.empty(9, np.int64)) == 7
    assert walk.walk_cells(a, b, shape, flat=True, out=np.empty(2, np.int64)).size == 7
    with pytest.raises(ValueError, match="leaves the grid"):
        walk.walk_cells(a, [0.0, 3.5], shape)
    assert not walk.segment_in_set(a, [0.0, 3.5], shape, np.arange(16))
    assert walk.segment_cost(a, [0.0, 3.5], shape, np.arange(16), np.ones(16)) == np.inf


def test_segment_samples():
    assert walk.segment_samples([0, 0], [0, 0]) == 2
    assert walk.segment_samples([0, 0], [0.25, -3.0]) == 31
    assert walk.segment_samples([0.0], [0.05], per_cell=10) == 2
    assert walk.segment_samples([0, 0, 0], [1, 1, 1], per_cell=4) == 5


@SETTINGS
@given(segments(dims=(1, 5)), st.floats(0.0, 1.0), st.integers(0, 2**32 - 1))
def test_in_set_and_cost(seg, density, seed):
    a, b, shape = seg
    rng = np.random.default_rng(seed)
    flat, t = _walk(a, b, shape)
    n = int(np.prod(shape))
    members = rng.random(n) < density
    members[flat] |= rng.random(flat.size) < 0.95  # make full membership common
    cells = np.flatnonzero(members).astype(np.int64)
    expected = bool(np.isin(flat, cells).all())
    assert wsk.segment_in_set(a, b, shape, cells) == expected
    values = rng.uniform(0.5, 2.0, cells.size)
    cost = wsk.segment_cost(a, b, shape, cells, values)
    length = np.linalg.norm(b - a)
    if not expected:
        assert cost == np.inf
        return
    assert wsk.segment_cost(a, b, shape, cells, np.ones(cells.size)) == pytest.approx(
        length, rel=1e-12, abs=1e-12
    )
    w = np.zeros(n)
    w[cells] = values
    # Per-cell breakpoints give the same integral; the midpoint rule agrees to ~1e-3.
    assert cost == pytest.approx(np.sum(np.diff(t) * w[flat]) * length, rel=1e-12, abs=1e-12)
    if _resolvable(a, b):
        assert cost == pytest.approx(
            ref.integrate_midpoint(a, b, shape, lambda f: w[f]), rel=1e-3, abs=1e-9
        )


def _batch(n_seg, seed, dims):
    rng = np.random.default_rng(seed)
    shape = rng.integers(2, 13, dims).astype(np.int64)
    A = rng.uniform(-0.5, shape - 0.5, (n_seg, dims))
    B = A + rng.normal(0, 3, (n_seg, dims))
    B[::7] = np.round(B[::7])  # some nodes, some outside the grid
    return A, B, shape


@pytest.mark.parametrize("dims", [1, 3, 6])
def test_batch_matches_single(dims):
    A, B, shape = _batch(500, dims, dims)
    offsets, cells, inside = walk.walk_cells_batch(A, B, shape)
    assert 0 < inside.sum() < len(A)
    for k in range(len(A)):
        got = cells[offsets[k] : offsets[k + 1]]
        if inside[k]:
            assert np.array_equal(got, walk.walk_cells(A[k], B[k], shape, flat=True))
        else:
            assert got.size == 0 and wk.walk_count(A[k], B[k], shape) == wk.OUTSIDE
    sorted_cells = np.unique(cells[: cells.size // 2])
    in_set = walk.segments_in_set(A, B, shape, sorted_cells)
    single = [wsk.segment_in_set(x, y, shape, sorted_cells) for x, y in zip(A, B, strict=True)]
    assert in_set.tolist() == single
    cost = walk.segments_cost(A, B, shape, sorted_cells, np.ones(sorted_cells.size))
    ref_cost = [
        wsk.segment_cost(x, y, shape, sorted_cells, np.ones(sorted_cells.size))
        for x, y in zip(A, B, strict=True)
    ]
    assert cost.tolist() == ref_cost


def test_batch_independent_of_threads():
    A, B, shape = _batch(3000, 1, 6)
    results = []
    for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
        numba.set_num_threads(threads)
        results.append(walk.walk_cells_batch(A, B, shape))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    counts = np.empty(len(A), np.int64)
    wbk.walk_counts_serial(A, B, shape, counts)
    offsets = np.empty(len(A) + 1, np.int64)
    cells = np.empty(wbk.counts_to_offsets(counts, offsets), np.int64)
    assert wbk.walk_cells_batch_serial(A, B, shape, offsets, cells) == 0
    for o, c, _ in results:
        assert np.array_equal(o, offsets) and np.array_equal(c, cells)
