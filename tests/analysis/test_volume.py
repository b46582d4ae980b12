"""Volumes (docs/model.md 7): Table 1 through the API; bounded orientation against plain numpy."""

import numpy as np
import pytest
import scipy.ndimage as ndi
from reference import state_grid

from sgpgrid import Grid, evaluate, label, paper
from sgpgrid.analysis import (
    bounded_volume_of,
    grid_summary,
    volume_bounded_orientation,
    volume_fixed_orientation,
)

# the paper's Table 1 rows n = 11 ... 101: (n, cells, filtered cells, volume, filtered volume)
TABLE1 = [(n, row[1], row[3], row[0], row[2]) for n, row in paper.TABLE1.items() if n <= 101]


@pytest.mark.parametrize(("n", "cells", "filtered", "volume", "filtered_volume"), TABLE1)
def test_table1_through_the_api(paper, n, cells, filtered, volume, filtered_volume):
    r = volume_fixed_orientation(paper, n, progress=False)
    assert (r.unfiltered_cells, r.filtered_cells) == (cells, filtered)
    assert r.unfiltered_volume == pytest.approx(volume, abs=1e-9)
    assert r.filtered_volume == pytest.approx(filtered_volume, abs=1e-9)


def test_other_orientations_and_aspects(paper):
    tilted = volume_fixed_orientation(paper, 31, orientation=(0.3, -0.2, 0.4), progress=False)
    states = state_grid(paper, Grid([-3, -3, 0], [3, 3, 2], 31, orientation=(0.3, -0.2, 0.4)))
    assert tilted.unfiltered_cells == np.count_nonzero(states == 1)
    with pytest.raises(ValueError, match="aspect"):
        volume_fixed_orientation(paper, 11, aspect=0)


def _reference_bounded(mech, grid):
    """Plain numpy/scipy: states pose by pose, components by scipy, any() over angles."""
    states = state_grid(mech, grid)
    structure = ndi.generate_binary_structure(6, 1)
    out = {}
    for aspect in (1, -1):
        mask = states == aspect
        labels, n = ndi.label(mask, structure)
        sizes = np.bincount(labels.ravel())[1:]
        largest = labels == (np.argmax(sizes) + 1) if n else np.zeros_like(mask)
        out[aspect] = (
            int(mask.any(axis=(3, 4, 5)).sum()),
            int(largest.any(axis=(3, 4, 5)).sum()),
            int(mask.sum()),
            n,
        )
    return out


@pytest.mark.parametrize(("n", "chunks"), [(5, (2, 3, 2, 3, 2, 5)), ((7, 6, 5, 4, 4, 4), None)])
def test_bounded_orientation_equals_numpy_reference(paper, tmp_path, n, chunks):
    h = np.pi / 4
    grid = Grid([-2, -2, 0, -h, -h, -h], [2, 2, 2, h, h, h], n)
    ws = evaluate(paper, grid, tmp_path / "b.zarr", chunks=chunks, progress=False)
    label(ws, progress=False)
    positive, negative, masks = bounded_volume_of(ws, progress=False)
    ref = _reference_bounded(paper, grid)
    for result, aspect in ((positive, 1), (negative, -1)):
        cells, cells_largest, cells_6d, components = ref[aspect]
        assert (result.position_cells, result.position_cells_largest) == (cells, cells_largest)
        assert (result.cells_6d, result.components) == (cells_6d, components)
        assert result.volume == pytest.approx(cells * grid.cell_volume)
    assert positive.position_cells > 0 and negative.position_cells > 0  # both exercised
    assert masks.positive.shape == grid.shape[:3]


def test_volume_bounded_orientation_api_and_summary(paper, tmp_path):
    r = volume_bounded_orientation(paper, 7, store=tmp_path / "t2.zarr", progress=False)
    assert r.positive.volume_largest <= r.positive.volume
    assert r.n == 7
    from sgpgrid import open_workspace

    summary = grid_summary(open_workspace(tmp_path / "t2.zarr"))
    pos = summary["positive"]
    assert pos["cells"] == r.positive.cells_6d and pos["largest"] == r.positive.cells_6d_largest
    assert pos["fragments"] == pos["cells"] - pos["largest"]
    assert summary["outside"] + pos["cells"] + summary["negative"]["cells"] == 7**6
