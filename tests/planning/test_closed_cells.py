"""Motions over the closed union of a component's cells: corners touched need not be inside."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from sgpgrid.planning import walk
from sgpgrid.planning._kernels.cellset import segment_closed_cost

TOUCH = 1e-9


@st.composite
def cases(draw):
    d = draw(st.integers(2, 5))
    shape = np.array([draw(st.integers(2, 6)) for _ in range(d)], np.int64)
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    if draw(st.booleans()):  # node to node: diagonals through exact corners
        a = rng.integers(0, shape).astype(float)
        b = rng.integers(0, shape).astype(float)
    else:
        a = rng.uniform(-0.5, shape - 0.5)
        b = rng.uniform(-0.5, shape - 0.5)
    cells = np.flatnonzero(rng.random(int(np.prod(shape))) < draw(st.sampled_from([0.5, 0.9, 1.0])))
    return a, b, shape, cells.astype(np.int64), rng.uniform(1, 3, cells.size)


@given(cases())
def test_closed_cost_equals_the_walk_with_touched_cells_allowed_outside(case):
    a, b, shape, cells, values = case
    flat, (t_enter, t_exit) = walk.walk_cells(a, b, shape, flat=True, return_t=True)
    length = float(np.linalg.norm(b - a))
    crossed = (t_exit - t_enter) * length > TOUCH
    inside = np.isin(flat, cells)
    expected = np.inf
    if np.all(inside | ~crossed):
        weight = np.zeros(flat.size)
        weight[inside] = values[np.searchsorted(cells, flat[inside])]
        expected = float(np.sum((t_exit - t_enter) * weight) * length)
    got = segment_closed_cost(a, b, shape, cells, values, TOUCH)
    if np.isinf(expected):
        assert np.isinf(got)
    else:
        assert got == np.float64(expected) or abs(got - expected) <= 1e-9 * max(1.0, expected)


def test_a_diagonal_through_a_corner_of_an_outside_cell_is_allowed():
    shape = np.array([2, 2], np.int64)
    cells = np.array([0, 3], np.int64)  # (0, 0) and (1, 1): (0, 1) and (1, 0) outside
    a, b = np.array([0.0, 0.0]), np.array([1.0, 1.0])  # through the corner (0.5, 0.5)
    assert segment_closed_cost(a, b, shape, cells, np.ones(2), TOUCH) == np.sqrt(2)
    off = np.array([1.0, 0.9])  # misses the corner: crosses (1, 0) for a real length
    assert np.isinf(segment_closed_cost(a, off, shape, cells, np.ones(2), TOUCH))
