"""Grids over pose space (docs/model.md 6): nodes, cells, lookup and cell volume; and the
grids that cannot exist, and poses and indexes that are not numbers, refused as GridErrors."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sgpgrid.errors import GridError
from sgpgrid.workspace import Grid
from sgpgrid.workspace.grid import BYTES_PER_CELL, MAX_CELLS


def test_nodes_follow_spec_formula():
    g = Grid([-3, -3, 0], [3, 3, 2], 11)
    np.testing.assert_allclose(g.nodes(0), np.linspace(-3, 3, 11))
    assert g.nodes(2)[0] == 0.0 and g.nodes(2)[-1] == pytest.approx(2.0)


def test_cell_volume_reproduces_paper_table1_n11():
    g = Grid([-3, -3, 0], [3, 3, 2], 11)
    assert 38 * g.cell_volume == pytest.approx(2.736)


def test_six_axis_cell_volume_uses_positions_only():
    g = Grid([-3, -3, 0, -1, -1, -1], [3, 3, 2, 1, 1, 1], 21)
    assert g.cell_volume == pytest.approx(0.3 * 0.3 * 0.1)


@given(st.lists(st.integers(2, 9), min_size=6, max_size=6), st.data())
def test_pose_and_nearest_node_round_trip(counts, data):
    g = Grid([-3, -2, 0, -1.5, -1.5, -1.5], [3, 2, 2, 1.5, 1.5, 1.5], counts)
    index = tuple(data.draw(st.integers(0, n - 1)) for n in counts)
    pose = g.pose(index)
    assert g.nearest_node(pose) == index
    # anywhere inside the node's cell maps back to it
    jitter = data.draw(st.floats(-0.49, 0.49)) * g.spacing
    assert g.nearest_node(pose + jitter) == index


def test_three_axis_grid_poses_carry_the_fixed_orientation():
    g = Grid([-1, -1, 0], [1, 1, 1], 3, orientation=(0.1, 0.2, 0.3))
    np.testing.assert_allclose(g.pose((0, 1, 2)), [-1, 0, 1, 0.1, 0.2, 0.3])


def test_pose_outside_the_grid_is_a_clear_error():
    g = Grid([-3, -3, 0], [3, 3, 2], 11)
    with pytest.raises(GridError, match=r"z=2\.5 not in \[0, 2\]"):
        g.nearest_node([0, 0, 2.5])
    with pytest.raises(GridError, match="outside the grid"):
        g.pose((0, 0, 11))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (([0, 0, 0], [1, 1, 1], 1), "at least 2"),
        (([0, 1, 0], [1, 1, 1], 3), "below"),
        (([0, 0], [1, 1], 3), "3 or 6 axes"),
        (([0, 0, 0], [1, 1, 1], [2, 2]), "integers"),
    ],
)
def test_invalid_grids_are_refused(args, message):
    with pytest.raises(GridError, match=message):
        Grid(*args)


def test_fixed_orientation_grid_rejects_another_orientation():
    g = Grid([-3, -3, 0], [3, 3, 2], 11)
    assert g.nearest_node([0.3, 0.9, 0.4, 0, 0, 0]) == (6, 6, 2)
    with pytest.raises(GridError, match="orientation"):
        g.nearest_node([0.3, 0.9, 0.4, 1.0, -1.2, 2.0])


# -- grids that cannot exist, and arguments that are not numbers ----------------------------

LO3, HI3 = [-3, -3, 0], [3, 3, 2]
LO6, HI6 = [-3, -3, 0, -1, -1, -1], [3, 3, 2, 1, 1, 1]


def test_the_cell_limit_is_2_to_the_40_with_9_bytes_per_cell():
    assert MAX_CELLS == 2**40 and BYTES_PER_CELL == 1 + 4 + 4
    Grid(LO3, HI3, [2**20, 2**10, 2**10])  # exactly the limit is allowed


@pytest.mark.parametrize(
    ("n", "message"),
    [
        (2**63, r"the grid has about 10\^56 cells"),
        ([2**20, 2**10, 2**10 + 1], r"the grid has 1,100,585,369,600 cells"),
        (21544, r"9,999,516,957,184 cells .* needs 90.0 TB \(int8 state"),
        ([10**5000, 2, 2], r"the grid has about 10\^5000 cells"),
    ],
    ids=["2^63", "2^40+2^30", "21544^3", "10^5000"],
)
def test_grids_beyond_the_cell_limit_are_refused(n, message):
    with pytest.raises(GridError, match=message) as info:
        Grid(LO3, HI3, n)
    assert "1,099,511,627,776 (2^40)" in str(info.value) and len(str(info.value)) < 300


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("axis", range(6))
@pytest.mark.parametrize("side", ["lower", "upper"])
def test_non_finite_bounds_are_refused(side, axis, bad):
    bounds = {"lower": list(LO6), "upper": list(HI6)}
    bounds[side][axis] = bad
    with pytest.raises(GridError, match="bounds must be finite"):
        Grid(bounds["lower"], bounds["upper"], 3)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("axis", range(3))
def test_non_finite_orientations_are_refused(axis, bad):
    orientation = [0.0, 0.0, 0.0]
    orientation[axis] = bad
    with pytest.raises(GridError, match=rf"orientation\[{axis}\]: must be finite"):
        Grid(LO3, HI3, 3, orientation=orientation)


@pytest.mark.parametrize(
    ("lower", "upper", "orientation", "message"),
    [
        (LO3 + [-4 * math.pi, -1, -1], HI3 + [4 * math.pi, 1, 1], None, r"alpha: .*\[-pi, pi\]"),
        (LO6, HI3 + [1, 1.6, 1], None, r"beta: .*\[-pi/2, pi/2\]"),
        (LO3 + [-1, -1, -3.2], HI6, None, r"gamma: .*\[-pi, pi\]"),
        (LO3, HI3, (0, 2.0, 0), r"orientation\[1\]: .*\[-pi/2, pi/2\]"),
        (LO3, HI3, (7.0, 0, 0), r"orientation\[0\]: .*\[-pi, pi\]"),
    ],
)
def test_angles_beyond_a_turn_are_refused(lower, upper, orientation, message):
    with pytest.raises(GridError, match=message):
        Grid(lower, upper, 3, orientation=orientation or (0, 0, 0))


def test_angles_at_the_limits_are_accepted():
    h = math.pi / 2
    g = Grid(LO3 + [-math.pi, -h, -math.pi], HI3 + [math.pi, h, math.pi], 3)
    assert g.upper[3:] == (math.pi, h, math.pi)
    Grid(LO3, HI3, 3, orientation=(math.pi, -h, -math.pi))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"lower": ["a", 0, 0]}, "lower: bounds must be numbers"),
        ({"upper": [[1, 2], 1, 1]}, "upper: bounds must be numbers"),
        ({"n": 2.5}, "n must be one integer or 3 integers"),
        ({"n": math.nan}, "n must be one integer or 3 integers"),
        ({"n": "five"}, "n must be one integer or 3 integers"),
        ({"n": True}, "n must be one integer or 3 integers"),
        ({"orientation": (0, 0)}, "orientation must have three angles"),
        ({"orientation": ("a", 0, 0)}, "orientation must have three angles"),
    ],
)
def test_malformed_grid_arguments_are_grid_errors(kwargs, message):
    args = {"lower": LO3, "upper": HI3, "n": 3, **kwargs}
    with pytest.raises(GridError, match=message):
        Grid(**args)


def test_integral_floats_and_numpy_integers_are_counts():
    assert Grid(LO3, HI3, 5.0).n == (5, 5, 5)
    assert Grid(LO3, HI3, np.array([3, 4, 5], dtype=np.int64)).n == (3, 4, 5)


# -- the public methods ---------------------------------------------------------------------


@given(
    ndim=st.sampled_from([3, 6]),
    size=st.sampled_from(["ndim", 6]),
    data=st.data(),
    bad=st.sampled_from([math.nan, math.inf, -math.inf]),
)
def test_non_finite_poses_are_refused_by_nearest_node(ndim, size, data, bad):
    g = Grid(LO6[:ndim], HI6[:ndim], 5)
    length = ndim if size == "ndim" else 6
    pose = np.zeros(length)
    pose[2] = 1.0
    where = data.draw(st.integers(0, length - 1))
    pose[where] = bad
    with pytest.raises(GridError, match=rf"pose must be finite, got {bad} at index {where}"):
        g.nearest_node(pose)


@pytest.mark.parametrize("pose", [["a"] * 6, [1j] * 6, [[0, 1], [2]], np.zeros((2, 6))])
def test_malformed_poses_are_refused_by_nearest_node(pose):
    with pytest.raises(GridError, match="a pose is 6 numbers"):
        Grid(LO6, HI6, 5).nearest_node(pose)


@pytest.mark.parametrize(
    ("index", "message"),
    [
        ((0.5, 0, 0), "node indexes must be integers"),
        ((math.nan, 0, 0), "node indexes must be integers"),
        (("a", 0, 0), "node indexes must be integers"),
        ((0, 0), "a node index has 3 components"),
        ((0, 0, -1), "outside the grid"),
    ],
)
def test_malformed_node_indexes_are_refused_by_pose(index, message):
    with pytest.raises(GridError, match=message):
        Grid(LO3, HI3, 5).pose(index)


def test_integral_float_indexes_still_work():
    np.testing.assert_array_equal(Grid(LO3, HI3, 5).pose((1.0, 0, 4)), [-1.5, -3, 2, 0, 0, 0])


@pytest.mark.parametrize("axis", [-1, 3, 1.5, "x"])
def test_nodes_of_a_missing_axis_is_a_grid_error(axis):
    with pytest.raises(GridError, match="axis must be an integer in"):
        Grid(LO3, HI3, 5).nodes(axis)


def test_huge_finite_coordinates_are_outside_not_wrapped():
    g = Grid(LO3, HI3, 5)
    for value in (1e300, -1e300, 9.3e18, 2.0**63):
        with pytest.raises(GridError, match="pose outside the grid: x="):
            g.nearest_node([value, 0, 1])
