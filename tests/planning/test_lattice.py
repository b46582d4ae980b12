"""The lazy lattice A* against breadth-first search (scipy) on random cell sets, 2-6 axes."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, shortest_path

import sgpgrid
from sgpgrid.model.certify import motion_arrays
from sgpgrid.planning._kernels.lattice import lattice_path


def _no_rule():
    """Node placement and a motion rule of the right types, with ``check=False`` (no step is
    checked: the search is the plain lattice A*)."""
    m = sgpgrid.Mechanism.paper()
    geo, lim = motion_arrays(m)
    kinematics = (m.base, m.platform, float(m.leg_min), float(m.leg_max))
    rule = (1, True, geo, lim, 0.0, 1, 1, kinematics, 10.0)
    return np.zeros(0), np.zeros(0), rule, False


NO_RULE = _no_rule()


def _face_graph(cells, shape, blocked_fraction, rng):
    """Face adjacency of ``cells`` (positions), with a random fraction of steps blocked."""
    index = np.stack(np.unravel_index(cells, shape), axis=1)
    lookup = {int(c): i for i, c in enumerate(cells)}
    rows, cols = [], []
    for i, point in enumerate(index):
        for axis in range(len(shape)):
            q = point.copy()
            q[axis] += 1
            if q[axis] < shape[axis]:
                j = lookup.get(int(np.ravel_multi_index(tuple(q), shape)))
                if j is not None:
                    rows.append(i)
                    cols.append(j)
    rows, cols = np.array(rows, np.int64), np.array(cols, np.int64)
    blocked = rng.random(rows.size) < blocked_fraction
    n = cells.size
    keys = np.sort(np.minimum(rows, cols)[blocked] * n + np.maximum(rows, cols)[blocked])
    keep = ~blocked
    graph = coo_matrix((np.ones(keep.sum()), (rows[keep], cols[keep])), shape=(n, n))
    return graph, keys


@settings(max_examples=60, deadline=None)
@given(
    d=st.integers(2, 6),
    fill=st.floats(0.4, 0.9),
    blocked_fraction=st.sampled_from([0.0, 0.1, 0.3]),
    seed=st.integers(0, 2**31),
)
def test_weight_one_finds_a_shortest_path_around_blocked_steps(d, fill, blocked_fraction, seed):
    rng = np.random.default_rng(seed)
    shape = np.array(rng.integers(2, max(3, int(round(3000 ** (1 / d)))) + 1, size=d), np.int64)
    cells = np.flatnonzero(rng.random(int(np.prod(shape))) < fill).astype(np.int64)
    if cells.size < 2:
        return
    graph, keys = _face_graph(cells, tuple(shape), blocked_fraction, rng)
    start, goal = (int(v) for v in rng.choice(cells.size, 2, replace=False))
    hops = shortest_path(graph, directed=False, unweighted=True, indices=start)[goal]
    out = np.empty(cells.size, np.int64)
    length = lattice_path(cells, shape, start, goal, 1, keys, out, *NO_RULE)
    if not np.isfinite(hops):
        assert length == -1
        return
    assert length == int(hops) + 1  # the heuristic is admissible at weight 1: a shortest path
    path = out[:length]
    assert path[0] == start and path[-1] == goal
    _, labels = connected_components(graph, directed=False)
    steps = np.abs(np.diff(cells[path]))
    strides = np.cumprod(np.r_[1, shape[::-1][:-1]])
    assert np.isin(steps, strides).all()  # consecutive cells share a face
    low, high = np.minimum(path[:-1], path[1:]), np.maximum(path[:-1], path[1:])
    assert not np.isin(low * cells.size + high, keys).any()  # no blocked step is taken
    assert (labels[path] == labels[start]).all()


@settings(max_examples=30, deadline=None)
@given(d=st.integers(2, 5), seed=st.integers(0, 2**31), weight=st.integers(2, 5))
def test_a_heavier_heuristic_still_reaches_the_goal(d, seed, weight):
    rng = np.random.default_rng(seed)
    shape = np.full(d, max(3, int(round(2000 ** (1 / d)))), np.int64)
    cells = np.flatnonzero(rng.random(int(np.prod(shape))) < 0.7).astype(np.int64)
    graph, keys = _face_graph(cells, tuple(shape), 0.0, rng)
    start, goal = (int(v) for v in rng.choice(cells.size, 2, replace=False))
    hops = shortest_path(graph, directed=False, unweighted=True, indices=start)[goal]
    out = np.empty(cells.size, np.int64)
    length = lattice_path(cells, shape, start, goal, weight, keys, out, *NO_RULE)
    if not np.isfinite(hops):
        assert length == -1
    else:
        assert int(hops) + 1 <= length <= weight * int(hops) + 1
