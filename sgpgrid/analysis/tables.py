"""The paper's volume tables as functions: Table 1 (fixed orientation) and Table 2 (bounded).

Each builds its workspace through :func:`sgpgrid.workspace.build_workspace` (a temporary
store unless one is given) and counts from it; docs/model.md section 7 defines the volumes.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sgpgrid import paper
from sgpgrid.analysis.projection import position_masks
from sgpgrid.model import Mechanism
from sgpgrid.stages.pipeline import build_workspace
from sgpgrid.store import Execution
from sgpgrid.workspace import Grid, Workspace


@dataclass(frozen=True)
class FixedOrientationVolume:
    """Table 1 row: the position workspace at one orientation (docs/model.md section 7)."""

    n: int
    orientation: tuple[float, float, float]
    unfiltered_cells: int
    filtered_cells: int
    unfiltered_volume: float
    filtered_volume: float
    components: int
    seconds: float

    def as_dict(self) -> dict:
        return asdict(self)


def volume_fixed_orientation(
    mechanism: Mechanism,
    n: int,
    orientation=(0.0, 0.0, 0.0),
    bounds=paper.POSITION_BOUNDS,
    *,
    aspect: int = 1,
    store=None,
    chunks=None,
    workers=None,
    progress: bool = True,
) -> FixedOrientationVolume:
    """Unfiltered and filtered volume of one aspect at a fixed orientation (paper Table 1).

    Parameters
    ----------
    mechanism : Mechanism
    n : int
        Nodes per position axis.
    orientation : 3 floats
        Fixed (alpha, beta, gamma), radians.
    bounds : 3 pairs
        Position bounds (default paper Eq. 18).
    aspect : {1, -1}
        Which aspect to measure (Table 1 is the positive one).
    store : path, optional
        Where to keep the workspace store; default a temporary directory removed after.
    chunks, workers, progress
        As for :func:`sgpgrid.evaluate`.

    Returns
    -------
    FixedOrientationVolume
        Counts, volumes and the seconds taken (evaluation + labelling + counting).
    """
    if aspect not in (1, -1):
        raise ValueError(f"aspect must be +1 or -1, got {aspect!r}")
    lower, upper = zip(*bounds, strict=True)
    grid = Grid(lower, upper, n, orientation=tuple(orientation))
    start = time.perf_counter()
    with _store_dir(store) as path:
        workspace = build_workspace(
            mechanism, grid, path, chunks=chunks, execution=Execution(workers, progress)
        )
        table = workspace.components
        of_aspect = table.aspect == aspect
        unfiltered = int(table.cells[of_aspect].sum())
        largest = table.largest(aspect)
        filtered = int(table.cells[largest - 1]) if largest else 0
    seconds = time.perf_counter() - start
    v = grid.cell_volume
    return FixedOrientationVolume(
        int(n),
        tuple(float(a) for a in orientation),
        unfiltered,
        filtered,
        unfiltered * v,
        filtered * v,
        int(np.count_nonzero(of_aspect)),
        seconds,
    )


@dataclass(frozen=True)
class AspectVolume:
    """Bounded-orientation volume of one aspect (paper Table 2, docs/model.md section 7)."""

    aspect: int
    position_cells: int
    volume: float
    position_cells_largest: int
    volume_largest: float
    cells_6d: int
    cells_6d_largest: int
    components: int


@dataclass(frozen=True)
class BoundedOrientationVolume:
    """Table 2 row: both aspects' position volumes under bounded orientation."""

    n: int
    positive: AspectVolume
    negative: AspectVolume
    seconds: float

    def as_dict(self) -> dict:
        return asdict(self)


def bounded_volume_of(workspace: Workspace, *, workers=None, progress=True, client=None):
    """Both aspects' bounded-orientation volumes of an evaluated, labelled workspace.

    Returns
    -------
    positive, negative : AspectVolume
    masks : PositionMasks
        The position projection they were counted from.
    """
    masks = position_masks(workspace, workers=workers, progress=progress, client=client)
    table = workspace.components
    result = []
    for aspect, name in ((1, "positive"), (-1, "negative")):
        largest = table.largest(aspect)
        of_aspect = table.aspect == aspect
        result.append(
            AspectVolume(
                aspect,
                masks.cells(name),
                masks.volume(name),
                masks.cells(f"largest_{name}"),
                masks.volume(f"largest_{name}"),
                int(table.cells[of_aspect].sum()),
                int(table.cells[largest - 1]) if largest else 0,
                int(np.count_nonzero(of_aspect)),
            )
        )
    return result[0], result[1], masks


def volume_bounded_orientation(
    mechanism: Mechanism,
    n,
    bounds=paper.POSITION_BOUNDS,
    angle_bounds=((-paper.TABLE2_ANGLE, paper.TABLE2_ANGLE),) * 3,
    *,
    store=None,
    chunks=None,
    workers=None,
    progress: bool = True,
) -> BoundedOrientationVolume:
    """Position volume per aspect with the orientation bounded (paper Table 2).

    A position cell counts for an aspect if any orientation cell above it is in that aspect;
    the ``*_largest`` figures count only the aspect's largest 6-D component.

    Parameters
    ----------
    mechanism : Mechanism
    n : int or 6 ints
        Nodes per axis.
    bounds, angle_bounds : 3 pairs each
        Position bounds and angle bounds (radians; default +-30 degrees, paper Eq. 20).
    store, chunks, workers, progress
        As for :func:`volume_fixed_orientation`.
    """
    lower, upper = zip(*(tuple(bounds) + tuple(angle_bounds)), strict=True)
    grid = Grid(lower, upper, n)
    start = time.perf_counter()
    with _store_dir(store) as path:
        workspace = build_workspace(
            mechanism, grid, path, chunks=chunks, execution=Execution(workers, progress)
        )
        positive, negative, _ = bounded_volume_of(workspace, workers=workers, progress=progress)
    return BoundedOrientationVolume(grid.n[0], positive, negative, time.perf_counter() - start)


class _store_dir:
    """The given store path, or a temporary directory removed on exit."""

    def __init__(self, store):
        self.store = store
        self._tmp = None

    def __enter__(self) -> Path:
        if self.store is not None:
            return Path(self.store)
        self._tmp = tempfile.TemporaryDirectory(prefix="sgpgrid-")
        return Path(self._tmp.name) / "workspace.zarr"

    def __exit__(self, *exc):
        if self._tmp is not None:
            self._tmp.cleanup()
