"""Figures: PNGs of the right size with content, surface voxels, errors, no global state."""

import gc
import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest
from matplotlib.figure import Figure

from sgpgrid import Grid
from sgpgrid.analysis import figures as F
from sgpgrid.errors import InputError

GRID = Grid([-1, -1, -1], [1, 1, 1], 21)
GRID6 = Grid([-1, -1, -1, -0.5, -0.5, -0.5], [1, 1, 1, 0.5, 0.5, 0.5], [21, 21, 21, 3, 3, 3])


def _balls(grid=GRID):
    x, y, z = np.meshgrid(*[grid.nodes(a) for a in range(3)], indexing="ij")
    ball = x**2 + y**2 + z**2 <= 0.6**2
    shifted = (x - 0.4) ** 2 + y**2 + (z - 0.2) ** 2 <= 0.5**2
    return {"ball": ball, "shifted ball": shifted}


def _check_png(path, figsize):
    assert path.is_file()
    image = mpimg.imread(path)
    width, height = figsize
    assert image.shape[:2] == (round(height * F.DPI), round(width * F.DPI))
    assert float(image[..., :3].var()) > 0
    return image


def _surface_numpy(mask):
    """Cells in the mask with a face neighbour outside it or off the grid."""
    padded = np.pad(mask, 1, constant_values=False)
    inner = (slice(1, -1),) * 3
    all_in = np.ones_like(mask)
    for axis in range(3):
        for shift in (-1, 1):
            all_in &= np.roll(padded, shift, axis=axis)[inner]
    return np.argwhere(mask & ~all_in)


@pytest.mark.parametrize("case", ["ball", "shifted", "full", "empty", "random", "slab"])
def test_surface_voxels_match_numpy(case):
    rng = np.random.default_rng(1)
    mask = {
        "ball": _balls()["ball"],
        "shifted": _balls()["shifted ball"],
        "full": np.ones((5, 6, 7), bool),
        "empty": np.zeros((4, 4, 4), bool),
        "random": rng.random((9, 8, 7)) < 0.6,
        "slab": np.pad(np.ones((6, 6, 1), bool), ((1, 1), (1, 1), (0, 3))),
    }[case]
    got = F.surface_voxels(mask)
    assert got.shape[1] == 3 and got.dtype == np.int64
    np.testing.assert_array_equal(got, _surface_numpy(mask))


def test_surface_voxels_counts():
    assert len(F.surface_voxels(np.ones((5, 6, 7), bool))) == 5 * 6 * 7 - 3 * 4 * 5
    ball = _balls()["ball"]
    assert 0 < len(F.surface_voxels(ball)) < ball.sum()
    with pytest.raises(InputError, match="boolean"):
        F.surface_voxels(np.ones((3, 3, 3), int))
    with pytest.raises(InputError, match="3-D"):
        F.surface_voxels(np.ones((3, 3), bool))


def test_position_workspace_figure(tmp_path):
    masks = _balls()
    path = tmp_path / "a" / "b" / "workspace.png"
    out = F.position_workspace_figure(masks, GRID, path, title="two balls")
    assert out == path
    _check_png(path, F.workspace_figsize(2))


def test_position_workspace_figure_subsampled_6axis_and_empty(tmp_path, monkeypatch):
    monkeypatch.setattr(F, "MAX_POINTS", 50)
    masks = {**_balls(), "nothing": np.zeros(GRID.shape, bool)}
    path = F.position_workspace_figure(masks, GRID6, str(tmp_path / "w.png"), title="t")
    _check_png(path, F.workspace_figsize(3))
    path = F.position_workspace_figure(
        {"nothing": np.zeros(GRID.shape, bool)}, GRID, tmp_path / "e.png", title="empty"
    )
    _check_png(path, F.workspace_figsize(1))


def test_position_slices_figure(tmp_path):
    path = F.position_slices_figure(_balls(), GRID, tmp_path / "s" / "slices.png", title="t")
    _check_png(path, F.slices_figsize(5))
    path = F.position_slices_figure(
        {"ball": _balls()["ball"]}, GRID6, tmp_path / "s4.png", title="t", z_values=[-0.5, 0, 1]
    )
    _check_png(path, F.slices_figsize(3))


def test_volume_convergence_figure(tmp_path):
    rows = [
        {"n": 51, "volume": 2.707, "paper_volume": 2.707776, "reference": 2.758013},
        {"n": 11, "volume": 2.736, "paper_volume": 2.736, "reference": 2.758013},
        {"n": 21, "volume": 2.799},
    ]
    path = F.volume_convergence_figure(rows, tmp_path / "c" / "conv.png", title="volume")
    _check_png(path, F.CONVERGENCE_FIGSIZE)
    path = F.volume_convergence_figure([{"n": 3, "volume": 1.0}], tmp_path / "1.png", title="")
    _check_png(path, F.CONVERGENCE_FIGSIZE)


def test_aspect_convergence_figure(tmp_path):
    row = {"positive": 5.4, "negative": 1.9, "positive_largest": 5.3, "negative_largest": 0.5}
    rows = [
        {"n": 81, **row},  # beyond the paper: no paper figure
        {"n": 11, **row, "paper_positive": 5.544, "paper_negative": 1.944},
        {"n": 51, **row, "paper_positive": 5.513, "paper_negative": None},
    ]
    path = F.aspect_convergence_figure(rows, tmp_path / "t2" / "t2.png", title="Table 2")
    width, height = F.CONVERGENCE_FIGSIZE
    _check_png(path, (2 * width, height))
    with pytest.raises(InputError, match="'negative_largest'"):
        F.aspect_convergence_figure([{"n": 11, "positive": 1, "negative": 1}], path, title="")


@pytest.mark.parametrize("which", ["workspace", "slices"])
def test_mask_errors(tmp_path, which):
    draw = F.position_workspace_figure if which == "workspace" else F.position_slices_figure
    ball = _balls()["ball"]
    bad = [
        ({}, GRID, "non-empty"),
        ({"b": ball.astype(np.int8)}, GRID, "boolean"),
        ({"b": ball[:-1]}, GRID, "shape"),
        ({"b": ball}, Grid([-1] * 6, [1] * 6, [21, 21, 20, 3, 3, 3]), "shape"),
        ([ball], GRID, "dict"),
    ]
    for masks, grid, message in bad:
        with pytest.raises(InputError, match=message):
            draw(masks, grid, tmp_path / "x.png", title="t")
    assert not (tmp_path / "x.png").exists()


def test_slices_and_rows_errors(tmp_path):
    with pytest.raises(InputError, match="must lie in"):
        F.position_slices_figure(_balls(), GRID, tmp_path / "x.png", title="t", z_values=[2.0])
    with pytest.raises(InputError, match="z values"):
        F.position_slices_figure(_balls(), GRID, tmp_path / "x.png", title="t", z_values=[])
    with pytest.raises(InputError, match="at least one row"):
        F.volume_convergence_figure([], tmp_path / "x.png", title="t")
    with pytest.raises(InputError, match="'volume'"):
        F.volume_convergence_figure([{"n": 11}], tmp_path / "x.png", title="t")


def test_figures_are_released(tmp_path):
    def live_figures():
        gc.collect()
        return sum(isinstance(o, Figure) for o in gc.get_objects())

    rows = [{"n": 11, "volume": 2.7}, {"n": 21, "volume": 2.8}]
    before = live_figures()
    for i in range(15):
        F.volume_convergence_figure(rows, tmp_path / f"{i}.png", title="t")
    assert live_figures() == before


def test_import_leaves_pyplot_alone():
    code = "import sys, sgpgrid.analysis.figures; assert 'matplotlib.pyplot' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)
