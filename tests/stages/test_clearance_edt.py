"""The exact clearance transform (:mod:`sgpgrid.stages.clearance.edt`) against scipy."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.ndimage import gaussian_filter

from sgpgrid.stages.clearance._kernels import edt as edt_kernels
from sgpgrid.stages.clearance.edt import clearance_array, clearance_reference, transform_axis

KINDS = ("random", "blobby", "no_zero", "all_zero", "all_plus", "sparse")
MAX_CELLS = 40_000  # keeps the scipy reference (two padded EDTs) fast in 6-D


def make_state(shape: tuple[int, ...], kind: str, seed: int) -> np.ndarray:
    """A test state array: uniform noise, thresholded smooth noise, or a constant."""
    rng = np.random.default_rng(seed)
    if kind == "all_zero":
        return np.zeros(shape, np.int8)
    if kind == "all_plus":
        return np.ones(shape, np.int8)
    if kind == "random":
        return rng.integers(-1, 2, size=shape).astype(np.int8)
    if kind == "sparse":
        return rng.choice(np.array([-1, 0, 1], np.int8), size=shape, p=[0.05, 0.9, 0.05])
    field = gaussian_filter(rng.standard_normal(shape), sigma=1.5, mode="wrap")
    if kind == "no_zero":  # sign only: every distance comes from the other aspect or padding
        return np.where(field >= 0, 1, -1).astype(np.int8)
    t = 0.3 * field.std()  # large interior regions of each aspect, zero in between
    return ((field > t).astype(np.int8) - (field < -t).astype(np.int8)).astype(np.int8)


shapes = (
    st.integers(1, 6)
    .flatmap(lambda d: st.tuples(*[st.integers(1, 9)] * d))
    .filter(lambda s: math.prod(s) <= MAX_CELLS)
)
quick = settings(deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow])


def clearance_forced(state: np.ndarray, window_run: int) -> np.ndarray:
    """clearance_array with one run strategy forced: 0 is FH only, a big value no FH."""
    g = np.full(state.shape, np.nan, np.float32)
    flat, last = g.reshape(-1), state.ndim - 1
    for axis, n in enumerate(state.shape):
        outer, stride = math.prod(state.shape[:axis]), math.prod(state.shape[axis + 1 :])
        args = (outer, n, stride, axis == 0, axis == last, window_run)
        edt_kernels.axis_pass(state.reshape(-1), flat, flat, *args)
    return g


def assert_all_strategies_match(state: np.ndarray) -> None:
    expected = clearance_reference(state)
    got = clearance_array(state)
    assert got.dtype == np.float32 and got.shape == state.shape
    np.testing.assert_array_equal(got, expected)
    np.testing.assert_array_equal(clearance_forced(state, 0), expected)
    np.testing.assert_array_equal(clearance_forced(state, 10**9), expected)


@quick
@given(shape=shapes, kind=st.sampled_from(KINDS), seed=st.integers(0, 2**32 - 1))
def test_matches_scipy_reference(shape, kind, seed):
    assert_all_strategies_match(make_state(shape, kind, seed))


@pytest.mark.parametrize(
    "shape, kind",
    [
        ((9,) * 6, "random"),
        ((9,) * 6, "blobby"),
        ((9, 8, 7, 9, 8, 7), "no_zero"),
        ((6000,), "blobby"),
        ((3, 2500), "no_zero"),
        ((300, 211), "blobby"),
        ((37, 70, 5), "blobby"),
        ((40, 41, 42), "all_plus"),
        ((4, 4133), "sparse"),  # rows wider than one emptiness sweep (SWEEP columns)
        ((3, 2, 4101), "blobby"),
    ],
)
def test_matches_scipy_reference_fixed(shape, kind):
    """Bigger fixed cases: long runs (many envelope pops), many tiles, partial tiles."""
    assert_all_strategies_match(make_state(shape, kind, 12345))


def brute_force(state: np.ndarray) -> np.ndarray:
    """Minimum over all nodes of another state, including a one-layer zero padding."""
    padded = np.pad(state, 1)
    coords = np.indices(padded.shape).reshape(state.ndim, -1).T.astype(float)
    values = padded.reshape(-1)
    out = np.zeros(state.shape, np.float32)
    for index in np.ndindex(state.shape):
        s = state[index]
        if s != 0:
            other = coords[values != s]
            d2 = ((other - (np.array(index) + 1.0)) ** 2).sum(axis=1).min()
            out[index] = np.float32(np.sqrt(d2))
    return out


@settings(deadline=None, max_examples=30)
@given(
    shape=st.integers(1, 3).flatmap(lambda d: st.tuples(*[st.integers(1, 6)] * d)),
    kind=st.sampled_from(KINDS),
    seed=st.integers(0, 2**32 - 1),
)
def test_matches_brute_force(shape, kind, seed):
    """Checks the definition itself, independently of scipy."""
    state = make_state(shape, kind, seed)
    expected = brute_force(state)
    np.testing.assert_array_equal(clearance_array(state), expected)
    np.testing.assert_array_equal(clearance_forced(state, 0), expected)


def blockwise_clearance(state, order, chunks_per_pass):
    """Out-of-core style driver: for each axis, blocks full along it, chunked elsewhere."""
    g = np.zeros(state.shape, np.float32)
    for step, (axis, chunks) in enumerate(zip(order, chunks_per_pass, strict=True)):
        ranges = [
            [slice(0, n)] if a == axis else [slice(i, i + c) for i in range(0, n, c)]
            for a, (n, c) in enumerate(zip(state.shape, chunks, strict=True))
        ]
        for block in itertools.product(*ranges):
            s_block = np.ascontiguousarray(state[block])
            g_in = np.ascontiguousarray(g[block])
            g_out = np.full(s_block.shape, np.nan, np.float32)
            last = step == len(order) - 1
            transform_axis(s_block, g_in, axis, step == 0, g_out, finish=last)
            g[block] = g_out
    return g


@settings(deadline=None, max_examples=25)
@given(
    sides=st.tuples(*[st.integers(2, 9)] * 6),
    data=st.data(),
    kind=st.sampled_from(("random", "blobby", "no_zero", "sparse")),
    seed=st.integers(0, 2**32 - 1),
)
def test_blocks_equal_whole(sides, data, kind, seed):
    state = make_state(sides, kind, seed)
    order = data.draw(st.permutations(range(6)))
    chunks = [data.draw(st.tuples(*[st.integers(1, max(1, n - 1)) for n in sides])) for _ in order]
    np.testing.assert_array_equal(blockwise_clearance(state, order, chunks), clearance_array(state))


@settings(deadline=None, max_examples=25)
@given(shape=shapes, kind=st.sampled_from(KINDS), seed=st.integers(0, 2**32 - 1))
def test_in_place_equals_out_of_place(shape, kind, seed):
    state = make_state(shape, kind, seed)
    g_in = np.full(state.shape, np.nan, np.float32)  # first pass must not read it
    for axis in range(state.ndim):
        first, finish = axis == 0, axis == state.ndim - 1
        out_of_place = transform_axis(state, g_in, axis, first, np.empty_like(g_in), finish=finish)
        in_place = g_in.copy()
        assert transform_axis(state, in_place, axis, first, in_place, finish=finish) is in_place
        np.testing.assert_array_equal(in_place, out_of_place)
        g_in = out_of_place
    np.testing.assert_array_equal(g_in, clearance_reference(state))


def test_state_zero_cells_of_g_in_are_not_read():
    state = make_state((20, 30, 7), "blobby", 7)
    g = transform_axis(state, None, 0, True, np.empty(state.shape, np.float32))
    clean = transform_axis(state, g, 1, False, np.empty_like(g))
    g[state == 0] = np.nan
    np.testing.assert_array_equal(transform_axis(state, g, 1, False, np.empty_like(g)), clean)


def test_known_values():
    np.testing.assert_array_equal(clearance_array(np.ones((1,) * 6, np.int8)), 1.0)
    np.testing.assert_array_equal(clearance_array(np.ones(5, np.int8)), [1, 2, 3, 2, 1])
    np.testing.assert_array_equal(clearance_array(-np.ones(5, np.int8)), [1, 2, 3, 2, 1])
    square = np.zeros((5, 5), np.int8)
    square[1:4, 1:4] = 1
    expected = np.zeros((5, 5), np.float32)
    expected[1:4, 1:4] = 1.0
    expected[2, 2] = 2.0
    np.testing.assert_array_equal(clearance_array(square), expected)
    np.testing.assert_array_equal(
        clearance_array(np.array([1, -1, -1, 0, 1], np.int8)), 1.0 * (np.array([1, 1, 1, 0, 1]))
    )
    diagonal = np.ones((7, 7), np.int8)
    diagonal[0, 0] = 0  # nearest to the centre: the padding, 4 away; to (0,0): sqrt(18)
    assert clearance_array(diagonal)[3, 3] == 4.0
    assert clearance_array(diagonal)[1, 1] == np.float32(np.sqrt(2.0))


def test_first_pass_is_squared_1d_distance():
    state = np.array([[1, 1, 1, 1, 0, -1, -1, 1]], np.int8)
    g = transform_axis(state, None, 1, True, np.empty(state.shape, np.float32))
    np.testing.assert_array_equal(g, [[1, 4, 4, 1, 0, 1, 1, 1]])


def test_validation():
    good = np.zeros((3, 4), np.int8)
    g = np.zeros((3, 4), np.float32)
    with pytest.raises(TypeError):
        clearance_array(good.astype(np.int16))
    with pytest.raises(ValueError, match="values"):
        clearance_array(np.full((3,), 2, np.int8))
    with pytest.raises(ValueError, match="dimensions"):
        clearance_array(np.zeros((1,) * 7, np.int8))
    with pytest.raises(ValueError, match="empty"):
        clearance_array(np.zeros((0, 3), np.int8))
    with pytest.raises(ValueError, match="axis"):
        transform_axis(good, g, 2, False, g)
    with pytest.raises(ValueError, match="shape"):
        transform_axis(good, g, 0, False, np.zeros((4, 3), np.float32))
    with pytest.raises(TypeError):
        transform_axis(good, g.astype(np.float64), 0, False, g)
    with pytest.raises(ValueError, match="required"):
        transform_axis(good, None, 0, False, g)
    with pytest.raises(ValueError, match="contiguous"):
        transform_axis(np.zeros((4, 3), np.int8).T, g, 0, True, g)
    with pytest.raises(ValueError, match="contiguous"):
        transform_axis(good, g, 0, False, np.zeros((4, 3), np.float32).T)


def test_out_argument_is_filled_and_returned():
    state = make_state((6, 7, 8), "blobby", 5)
    out = np.full(state.shape, np.nan, np.float32)
    assert clearance_array(state, out) is out
    np.testing.assert_array_equal(out, clearance_reference(state))
    with pytest.raises(ValueError, match="shape"):
        clearance_array(state, np.empty((6, 7), np.float32))


@pytest.mark.parametrize("rows", [1, 3])
def test_lone_cells_in_every_tile_position(rows):
    """Tile k holds one nonzero cell, at offset k % TILE: catches emptiness checks or zero
    writes that miss a tile's edge, on rows wider than one emptiness sweep."""
    tile = edt_kernels.TILE
    n_tiles = edt_kernels.SWEEP // tile + 2 * tile + 3
    state = np.zeros((rows, 2, n_tiles * tile - 5), np.int8)
    for k in range(n_tiles):
        column = min(k * tile + k % tile, state.shape[-1] - 1)
        state[k % rows, k % 2, column] = 1 if k % 3 else -1
    for view in (state, state.reshape(2 * rows, -1), state[0, 0]):
        out = np.full(view.shape, np.nan, np.float32)
        np.testing.assert_array_equal(clearance_array(view, out), clearance_reference(view))


def test_non_contiguous_input_is_accepted_by_clearance_array():
    state = make_state((11, 13), "blobby", 3)
    np.testing.assert_array_equal(clearance_array(state.T), clearance_reference(state.T))


def test_tile_width_is_a_cache_friendly_constant():
    assert edt_kernels.TILE >= 16  # one float32 cache line per grid row access
