"""Grid conventions (docs/model.md 6): nodes, cells, lookup and cell volume."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sgpgrid import Grid, GridError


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
