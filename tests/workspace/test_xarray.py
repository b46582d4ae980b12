"""Stores that the ecosystem opens: xarray sees named dimensions and the grid's coordinates."""

import numpy as np
import pytest

import sgpgrid
from sgpgrid.stages.clearance import clearance
from sgpgrid.stages.evaluate import evaluate
from sgpgrid.workspace import AXES, Grid, Workspace, open_workspace

xr = pytest.importorskip("xarray")


@pytest.fixture(scope="module")
def store(tmp_path_factory, paper):
    grid = Grid((-1, -1, 0.6, -0.3, -0.3, -0.3), (1, 1, 1.8, 0.3, 0.3, 0.3), (7, 6, 5, 4, 5, 6))
    path = tmp_path_factory.mktemp("xr") / "w.zarr"
    ws = evaluate(paper, grid, path, chunks=(4, 3, 5, 4, 2, 6), progress=False)
    sgpgrid.label(ws, progress=False)
    clearance(ws, progress=False)
    return path


def test_xarray_opens_the_store_with_named_dimensions_and_coordinates(store):
    ws = open_workspace(store)
    ds = xr.open_zarr(store, consolidated=False)
    for name in ("state", "labels", "clearance"):
        assert ds[name].dims == AXES
        np.testing.assert_array_equal(ds[name].values, ws.group[name][...])
    for axis, name in enumerate(AXES):
        np.testing.assert_array_equal(ds[name].values, ws.grid.nodes(axis))
    assert ds["alpha"].attrs["units"] == "rad"
    # a labelled selection: the state at one node, by coordinate value
    node = {name: float(ws.grid.nodes(a)[1]) for a, name in enumerate(AXES)}
    assert int(ds["state"].sel(node).values) == int(ws.state[(1,) * 6])


def test_a_store_without_coordinates_still_opens_and_gains_them(store, tmp_path):
    import shutil

    copy = tmp_path / "old.zarr"
    shutil.copytree(store, copy)
    ws = open_workspace(copy)
    for name in AXES:
        del ws.group[name]  # as written by sgpgrid 0.2
    again = open_workspace(copy)
    assert again.stage_complete("label") and "x" not in again.group
    Workspace.create(copy, again.mechanism, again.grid, again.chunks)  # reopened for writing
    assert all(name in open_workspace(copy).group for name in AXES)
