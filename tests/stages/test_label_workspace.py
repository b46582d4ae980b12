"""Labelling a workspace store: Table 1 filtered counts, queries, CLI and store errors."""

import numpy as np
import pytest
import scipy.ndimage as ndi
import yaml

from sgpgrid import Grid, StoreError, Workspace, evaluate, label, open_workspace, paper
from sgpgrid.app.cli import main

TABLE1 = [(n, row[1], row[3]) for n, row in paper.TABLE1.items() if n <= 101]  # paper Table 1


@pytest.mark.parametrize(("n", "unfiltered", "filtered"), TABLE1)
def test_table1_filtered_counts(paper, tmp_path, n, unfiltered, filtered):
    grid = Grid([-3, -3, 0], [3, 3, 2], n)
    ws = evaluate(paper, grid, tmp_path / "t1.zarr", chunks=(n // 3 + 1,) * 3, progress=False)
    table = label(ws, progress=False)
    assert table.cells[table.aspect == 1].sum() == unfiltered
    largest = ws.largest_component(1)
    assert table.cells[largest - 1] == filtered
    assert ws.largest_component(-1) == 0  # no negative aspect at orientation 0


def test_component_of_a_pose_and_scipy_agreement(paper, tmp_path):
    h = np.pi / 6
    grid = Grid([-3, -3, 0, -h, -h, -h], [3, 3, 2, h, h, h], 9)
    ws = evaluate(paper, grid, tmp_path / "b.zarr", chunks=(4, 5, 3, 4, 4, 4), progress=False)
    label(ws, progress=False)
    state = ws.state[...]
    labels = ws.labels[...]
    structure = ndi.generate_binary_structure(6, 1)
    for aspect in (1, -1):
        ref, n = ndi.label(state == aspect, structure)
        assert ws.components.count(aspect) == n
        sizes = np.bincount(ref.ravel())[1:]
        assert ws.components.cells[ws.largest_component(aspect) - 1] == sizes.max()
    index = tuple(int(i) for i in np.argwhere(labels > 0)[0])
    assert ws.component_of(grid.pose(index)) == labels[index]


def test_label_needs_a_complete_evaluation(paper, tmp_path):
    grid = Grid([-3, -3, 0], [3, 3, 2], 11)
    ws = Workspace.create(tmp_path / "empty.zarr", paper, grid)
    with pytest.raises(StoreError, match="evaluate"):
        label(ws, progress=False)
    with pytest.raises(StoreError, match="label"):
        ws.labels  # noqa: B018


def test_cli_label_store_and_config(paper, tmp_path, capsys):
    data = {
        "name": "c",
        "grid": {"x": [-3, 3], "y": [-3, 3], "z": [0, 2], "n": 21},
        "output": str(tmp_path / "out"),
    }
    config = tmp_path / "c.yaml"
    config.write_text(yaml.safe_dump(data))
    assert main(["label", str(config), "--quiet"]) == 2  # not evaluated yet
    assert "evaluate" in capsys.readouterr().err
    assert main(["run", str(config), "--quiet"]) == 0
    store = tmp_path / "out" / "workspace.zarr"
    assert open_workspace(store).components.cells.max() == 307
    assert main(["label", str(store), "--quiet"]) == 0
    assert main(["label", str(tmp_path / "nothing"), "--quiet"]) == 2
