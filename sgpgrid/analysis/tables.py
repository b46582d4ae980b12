"""The paper's volume tables as functions: Table 1 (fixed orientation) and Table 2 (bounded).

Each builds its workspace through :func:`sgpgrid.stages.pipeline.build_workspace` (a
temporary store unless one is given) and counts from it; docs/model.md section 7 defines the
volumes.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sgpgrid import paper
from sgpgrid.analysis._checks import as_workspace, bounds_pairs, check_aspect, check_mechanism
from sgpgrid.analysis.projection import position_masks
from sgpgrid.model.mechanism import Mechanism
from sgpgrid.stages.pipeline import build_workspace
from sgpgrid.workspace.grid import Grid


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
    workers: int | None = None,
    progress: bool = True,
    client=None,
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
    store : path, URL or zarr store, optional
        Where to keep the workspace store; default a temporary directory removed after.
    chunks, workers, progress, client
        As for :func:`sgpgrid.evaluate`.

    Returns
    -------
    FixedOrientationVolume
        Counts, volumes and the seconds taken (evaluation + labelling + counting).

    Raises
    ------
    InputError
        For a mechanism that is not a :class:`~sgpgrid.Mechanism`, malformed bounds or an
        aspect other than +1 or -1.
    GridError
        For an invalid node count or orientation.

    Examples
    --------
    The first row of the paper's Table 1 (n = 11), reproduced exactly:

    >>> from sgpgrid import Mechanism, volume_fixed_orientation
    >>> row = volume_fixed_orientation(Mechanism.paper(), 11, progress=False)
    >>> row.unfiltered_cells, row.filtered_cells, row.components
    (38, 33, 5)
    >>> round(row.unfiltered_volume, 6), round(row.filtered_volume, 6)
    (2.736, 2.376)
    """
    check_mechanism(mechanism)
    check_aspect(aspect)
    lower, upper = bounds_pairs(bounds, 3, "bounds")
    grid = Grid(lower, upper, n, orientation=orientation)
    start = time.perf_counter()
    with _store_dir(store) as path:
        workspace = build_workspace(
            mechanism,
            grid,
            path,
            chunks=chunks,
            workers=workers,
            progress=progress,
            client=client,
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


def bounded_volume_of(workspace, *, workers: int | None = None, progress: bool = True, client=None):
    """Both aspects' bounded-orientation volumes of an evaluated, labelled workspace.

    Parameters
    ----------
    workspace : Workspace or store location
        A labelled 6-D workspace, or where its store is (opened with
        :func:`~sgpgrid.open_workspace`).
    workers, progress, client
        As for :func:`sgpgrid.evaluate`.

    Returns
    -------
    positive, negative : AspectVolume
    masks : PositionMasks
        The position projection they were counted from.
    """
    workspace = as_workspace(workspace)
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
    workers: int | None = None,
    progress: bool = True,
    client=None,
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
    store, chunks, workers, progress, client
        As for :func:`volume_fixed_orientation`.

    Returns
    -------
    BoundedOrientationVolume
        Both aspects' figures and the seconds taken.

    Raises
    ------
    InputError
        For a mechanism that is not a :class:`~sgpgrid.Mechanism` or malformed bounds.
    GridError
        For an invalid node count or angle bounds.

    Examples
    --------
    A coarse Table 2 (5 nodes per axis, 5^6 cells). The positive aspect is the larger one;
    at this resolution its largest 6-D component covers 5 of its 6 position cells:

    >>> from sgpgrid import Mechanism, volume_bounded_orientation
    >>> row = volume_bounded_orientation(Mechanism.paper(), 5, progress=False)
    >>> row.positive.position_cells, row.negative.position_cells
    (6, 2)
    >>> row.positive.position_cells_largest
    5
    """
    check_mechanism(mechanism)
    lower, upper = bounds_pairs(bounds, 3, "bounds")
    angle_lower, angle_upper = bounds_pairs(angle_bounds, 3, "angle_bounds")
    grid = Grid(lower + angle_lower, upper + angle_upper, n)
    start = time.perf_counter()
    with _store_dir(store) as path:
        workspace = build_workspace(
            mechanism,
            grid,
            path,
            chunks=chunks,
            workers=workers,
            progress=progress,
            client=client,
        )
        positive, negative, _ = bounded_volume_of(
            workspace, workers=workers, progress=progress, client=client
        )
    return BoundedOrientationVolume(grid.n[0], positive, negative, time.perf_counter() - start)


class _store_dir:
    """The given store path, or a temporary directory removed on exit."""

    def __init__(self, store):
        self.store = store
        self._tmp = None

    def __enter__(self):
        if self.store is not None:
            return self.store  # a path, a URL or a zarr store: build_workspace opens it
        self._tmp = tempfile.TemporaryDirectory(prefix="sgpgrid-")
        return Path(self._tmp.name) / "workspace.zarr"

    def __exit__(self, *exc):
        if self._tmp is not None:
            self._tmp.cleanup()
