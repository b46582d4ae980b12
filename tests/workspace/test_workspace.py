"""Any store Zarr and fsspec open: a ``memory://`` URL gives the same workspace as a directory."""

import numpy as np

import sgpgrid
from sgpgrid.stages.clearance import clearance
from sgpgrid.stages.evaluate import evaluate
from sgpgrid.stages.verify import verify
from sgpgrid.workspace import Grid, open_workspace


def _build(target, mechanism):
    grid = Grid((-1, -1, 0.6, -0.3, -0.3, -0.3), (1, 1, 1.8, 0.3, 0.3, 0.3), (7, 6, 5, 4, 5, 6))
    ws = evaluate(mechanism, grid, target, chunks=(4, 3, 2, 4, 3, 6), progress=False)
    sgpgrid.label(ws, progress=False)
    clearance(ws, progress=False)
    return ws


def test_a_memory_url_store_equals_a_local_one(tmp_path, paper):
    local = _build(tmp_path / "w.zarr", paper)
    memory = _build("memory://sgpgrid-test/w.zarr", paper)
    assert memory.location == "memory://sgpgrid-test/w.zarr"
    again = open_workspace("memory://sgpgrid-test/w.zarr")  # reopened through the URL
    for name in ("state", "labels", "clearance"):
        np.testing.assert_array_equal(again.group[name][...], local.group[name][...])
    for field in ("aspect", "cells", "bbox_lo", "bbox_hi", "representative"):
        np.testing.assert_array_equal(
            getattr(again.components, field), getattr(local.components, field)
        )
    assert again.stages["evaluate"]["positive"] == local.stages["evaluate"]["positive"]
    assert verify(again, progress=False).intact


def test_a_file_url_is_the_directory(tmp_path, paper):
    ws = _build(f"file://{tmp_path / 'w.zarr'}", paper)
    assert ws.path == tmp_path / "w.zarr"
    assert open_workspace(tmp_path / "w.zarr").stage_complete("clearance")
