"""A component that is a narrow 6-D corridor, one cell wide: the planner still crosses it."""

import numpy as np
import pytest
from planning_helpers import assert_certified, store_with_state

import sgpgrid
from sgpgrid.planning import Validity, plan
from sgpgrid.planning._kernels.lattice import lattice_path
from sgpgrid.stages.clearance import clearance

# the 21^6 grid (or a Dask cluster): pointless without the JIT, so not in `make coverage`
pytestmark = pytest.mark.slow


def _corridor(eq17):
    """A face-connected chain of real positive cells, each step a valid motion."""
    validity = Validity(eq17, eq17.largest_component(1), progress=False)
    cells = validity.component.cells
    rng = np.random.default_rng(0)
    for _ in range(50):
        a, b = rng.integers(0, cells.size, 2)
        out = np.empty(cells.size, np.int64)
        n = lattice_path(
            cells,
            validity.component.shape,
            a,
            b,
            1,
            np.zeros(0, np.int64),
            out,
            validity.component.lower,
            validity.component.spacing,
            validity.motion_rule,
            True,
        )
        if n < 25:
            continue
        poses = validity.cell_poses(out[:n])
        # the search takes only valid (certified) steps between cell nodes
        assert all(validity.motion_valid(p, q) for p, q in zip(poses[:-1], poses[1:], strict=True))
        return cells[out[:n]], poses
    raise AssertionError("no usable corridor found")


def test_the_planner_crosses_a_one_cell_corridor(eq17, tmp_path):
    flat, poses = _corridor(eq17)
    state = np.zeros(eq17.grid.shape, np.int8)
    state.reshape(-1)[flat] = 1
    ws = store_with_state(tmp_path / "corridor.zarr", state, eq17.chunks, grid=eq17.grid)
    table = sgpgrid.label(ws, progress=False).components
    assert len(table) == 1 and int(table.cells[0]) == flat.size  # one component: the corridor
    clearance(ws, progress=False)
    assert ws.clearance[...].max() == 1.0  # every corridor cell touches the outside
    result = plan(ws, poses[0], poses[-1], seed=0, time_limit=0.2, progress=False)
    inside = set(flat.tolist())
    # every pose of the path lies in a corridor cell (or on the face between two of them)
    index = np.floor((result.path - np.array(ws.grid.lower)) / ws.grid.spacing + 0.5)
    cells = np.ravel_multi_index(tuple(index.astype(np.int64).T), ws.grid.shape)
    assert np.mean([c in inside for c in cells.tolist()]) > 0.99
    assert Validity(ws, 1, progress=False).is_valid_batch(result.path).all()
    assert_certified(result, ws.mechanism)
