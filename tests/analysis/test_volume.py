"""Volumes (docs/model.md 7): Table 1 through the API; bounded orientation against plain numpy."""

import numpy as np
import pytest
import scipy.ndimage as ndi
from reference import state_grid

from sgpgrid import Grid, evaluate, label, paper
from sgpgrid.analysis import (
    bounded_volume_of,
    grid_summary,
    position_masks,
    volume_bounded_orientation,
    volume_fixed_orientation,
)
from sgpgrid.errors import InputError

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
    with pytest.raises(InputError, match="aspect"):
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


def test_position_masks_computed_from_the_chunks_equal_the_recorded_projection(paper, tmp_path):
    """Unlabelled, the masks are projected chunk by chunk (no largest components); labelled,
    they are read from the labeller's record; both against plain numpy, the second through a
    store location instead of a Workspace."""
    h = np.pi / 4
    grid = Grid([-2, -2, 0, -h, -h, -h], [2, 2, 2, h, h, h], 5)
    ws = evaluate(paper, grid, tmp_path / "m.zarr", chunks=(2, 3, 2, 3, 2, 5), progress=False)
    states = state_grid(paper, grid)
    computed = position_masks(ws, progress=False)
    for name, aspect in (("positive", 1), ("negative", -1)):
        expected = (states == aspect).any(axis=(3, 4, 5))
        np.testing.assert_array_equal(getattr(computed, name), expected)
        assert not getattr(computed, f"largest_{name}").any()
    assert computed.cells("positive") > 0 and computed.cells("negative") > 0
    label(ws, progress=False)
    recorded = position_masks(str(tmp_path / "m.zarr"), progress=False)
    np.testing.assert_array_equal(recorded.positive, computed.positive)
    np.testing.assert_array_equal(recorded.negative, computed.negative)
    ref = _reference_bounded(paper, grid)
    assert recorded.cells("largest_positive") == ref[1][1]
    assert recorded.cells("largest_negative") == ref[-1][1]


def test_position_masks_of_a_fixed_orientation_workspace_are_its_components(paper, tmp_path):
    grid = Grid([-3, -3, 0], [3, 3, 2], 21)
    ws = evaluate(paper, grid, tmp_path / "f.zarr", chunks=(8, 8, 8), progress=False)
    label(ws, progress=False)
    masks = position_masks(ws, progress=False)
    states = state_grid(paper, grid)
    np.testing.assert_array_equal(masks.positive, states == 1)
    labels, _ = ndi.label(states == 1, ndi.generate_binary_structure(3, 1))
    sizes = np.bincount(labels.ravel())[1:]
    np.testing.assert_array_equal(masks.largest_positive, labels == np.argmax(sizes) + 1)
    assert masks.cells("largest_positive") == paper_row(21)[1]
    with pytest.raises(InputError, match="name must be one of"):
        masks.cells("everything")


def paper_row(n):
    """(cells, filtered cells) of the paper's Table 1 row n."""
    row = paper.TABLE1[n]
    return row[1], row[3]
