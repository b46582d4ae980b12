"""The workspace as an xarray Dataset (sgpgrid.workspace.labelled, ``Workspace.to_xarray``):
the accessors' values, labelled by the grid's nodes, read lazily through the checked path;
and xarray's own Zarr reader sees the same dimensions and coordinates."""

import shutil

import numpy as np
import pytest
from built_store import CHUNKS, GRID

import sgpgrid
from sgpgrid.errors import StoreDamagedError
from sgpgrid.store.blocks import chunk_key
from sgpgrid.workspace import AXES, Grid, open_workspace

xr = pytest.importorskip("xarray")


def test_the_dataset_holds_the_accessors_values_on_the_grids_nodes(built):
    ws = open_workspace(built)
    ds = ws.to_xarray()
    assert list(ds.data_vars) == ["state", "labels", "clearance"]
    for name in ds.data_vars:
        assert ds[name].dims == AXES and ds[name].dtype == getattr(ws, name).dtype
        np.testing.assert_array_equal(ds[name].values, getattr(ws, name)[...])
    for axis, name in enumerate(AXES):
        np.testing.assert_array_equal(ds[name].values, ws.grid.nodes(axis))
        assert ds[name].attrs["units"] == ("rad" if axis >= 3 else "length (as the mechanism)")
    assert ds["clearance"].attrs["units"] == "cell widths"
    # a labelled selection: the state at one node, by coordinate value
    node = {name: float(ws.grid.nodes(a)[1]) for a, name in enumerate(AXES)}
    assert int(ds["state"].sel(node)) == int(ws.state[(1,) * 6])
    # an outer selection (xarray narrows the bounding box read through the checked path)
    picked = ds["labels"].isel(x=[0, 3, 6], gamma=[5, 1]).values
    np.testing.assert_array_equal(picked, ws.labels[...][[0, 3, 6]][..., [5, 1]])


def test_the_dataset_is_lazy_and_reads_through_the_checked_path(built, tmp_path):
    path = tmp_path / "w.zarr"
    shutil.copytree(built, path)
    ws = open_workspace(path)
    state = ws.state.zarr
    lost = next(i for i in np.ndindex(*state.cdata_shape) if i[0] == 1 and state.blocks[i].any())
    (path / chunk_key(state, lost)).unlink()
    ds = ws.to_xarray()  # reads nothing yet
    part = ds["state"].isel(x=slice(0, CHUNKS[0])).values  # the chunks with x index 0
    np.testing.assert_array_equal(part, state[: CHUNKS[0]])
    with pytest.raises(StoreDamagedError, match=rf"array 'state', chunk \({lost[0]}, {lost[1]}"):
        ds["state"].values  # noqa: B018


def test_only_complete_stages_are_in_the_dataset(tmp_path, paper):
    grid = Grid([-3, -3, 0], [3, 3, 2], 11)
    ws = sgpgrid.evaluate(paper, grid, tmp_path / "w.zarr", progress=False)
    ds = ws.to_xarray()
    assert list(ds.data_vars) == ["state"] and tuple(ds.sizes.values()) == (11, 11, 11)
    assert ds.attrs["orientation"] == [0.0, 0.0, 0.0]
    assert int(ds["state"].sum()) == ws.stages["evaluate"]["positive"]


def test_xarrays_zarr_reader_sees_named_dimensions_and_coordinates(built):
    ws = open_workspace(built)
    ds = xr.open_zarr(built, consolidated=False)
    for name in ("state", "labels", "clearance"):
        assert ds[name].dims == AXES
        np.testing.assert_array_equal(ds[name].values, getattr(ws, name)[...])
    for axis, name in enumerate(AXES):
        np.testing.assert_array_equal(ds[name].values, ws.grid.nodes(axis))
    assert ds["alpha"].attrs["units"] == "rad"
    assert ws.grid.shape == GRID[2]
