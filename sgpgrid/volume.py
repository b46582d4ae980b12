"""Workspace volumes (paper sections 3.4, 5.1-5.3; SPEC section 4), out of core.

A position cell counts for an aspect if any cell above it (any orientation) is in that
aspect; "largest" counts only cells of the aspect's largest face-connected component (the
paper's *filtered* workspace). Volumes are position-cell counts times the position cell
volume. Everything reads the store chunk by chunk.
"""

from __future__ import annotations

import math
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sgpgrid._kernels.volume import project_block
from sgpgrid.evaluate import evaluate
from sgpgrid.executor import map_chunks
from sgpgrid.grid import Grid
from sgpgrid.label import label_workspace
from sgpgrid.mechanism import Mechanism
from sgpgrid.store import Workspace

PAPER_BOUNDS = ((-3.0, 3.0), (-3.0, 3.0), (0.0, 2.0))  # paper Eq. 18
TABLE2_ANGLE = math.pi / 6  # paper Eq. 20: every angle in [-30, 30] degrees
_ROWS = ("positive", "negative", "largest_positive", "largest_negative")


@dataclass(frozen=True)
class PositionMasks:
    """Position-space projections of a workspace: boolean (nx, ny, nz) arrays."""

    positive: np.ndarray
    negative: np.ndarray
    largest_positive: np.ndarray
    largest_negative: np.ndarray
    cell_volume: float

    def volume(self, name: str) -> float:
        return float(np.count_nonzero(getattr(self, name))) * self.cell_volume

    def cells(self, name: str) -> int:
        return int(np.count_nonzero(getattr(self, name)))


class _ProjectChunk:
    def __init__(self, workspace: Workspace, largest: tuple[int, int], counts: np.ndarray):
        self.state = workspace.state
        self.labels = workspace.group["labels"] if any(largest) else None
        self.largest = largest
        self.counts = counts  # per chunk: positive, negative cells (from evaluation)
        self.position_chunks = workspace.chunks[:3]

    def __call__(self, index):
        if not self.counts[index][:2].any():
            return None  # no cell of either aspect: nothing to project
        block = np.ascontiguousarray(self.state.blocks[index])
        positions = block.shape[:3]
        orientations = int(np.prod(block.shape[3:], dtype=np.int64))
        labels = (
            np.ascontiguousarray(self.labels.blocks[index]).reshape(-1)
            if self.labels is not None
            else np.zeros(1, np.int32)
        )
        out = np.zeros((4, int(np.prod(positions))), np.uint8)
        project_block(
            block.reshape(-1), labels, orientations, self.largest[0], self.largest[1], out
        )
        return out.reshape((4, *positions))


def position_masks(workspace: Workspace, *, workers=None, progress=True) -> PositionMasks:
    """Project a workspace onto position space (both aspects; largest components if labelled).

    Chunks with the same position range are OR-ed together, so memory is the position grid
    (nx ny nz bytes, 4 times) plus a few chunks.
    """
    workspace.require_complete("evaluate", "run `sgpgrid evaluate` first")
    labelled = workspace.stage_complete("label")
    largest = (
        (workspace.largest_component(1), workspace.largest_component(-1)) if labelled else (0, 0)
    )
    counts = workspace.progress("evaluate", payload=4).data
    masks = np.zeros((4, *workspace.grid.shape[:3]), bool)
    task = _ProjectChunk(workspace, largest, counts)
    chunks = workspace.all_chunks()
    for index, out in map_chunks(
        task, chunks, total=len(chunks), workers=workers, description="project", progress=progress
    ):
        if out is not None:
            sl = workspace.chunk_slices(index)[:3]
            masks[(slice(None), *sl)] |= out.astype(bool)
    if not labelled:
        masks[2:] = False
    return PositionMasks(*masks, cell_volume=workspace.grid.cell_volume)


@dataclass(frozen=True)
class FixedOrientationVolume:
    """Table 1 row: the position workspace at one orientation (SPEC section 4)."""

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
    bounds=PAPER_BOUNDS,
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
        workspace = evaluate(
            mechanism, grid, path, chunks=chunks, workers=workers, progress=progress
        )
        table = label_workspace(workspace, workers=workers, progress=progress)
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
    """Bounded-orientation volume of one aspect (paper Table 2, SPEC section 4)."""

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


def bounded_volume_of(workspace: Workspace, *, workers=None, progress=True):
    """Both aspects' bounded-orientation volumes of an evaluated, labelled workspace."""
    masks = position_masks(workspace, workers=workers, progress=progress)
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
    bounds=PAPER_BOUNDS,
    angle_bounds=((-TABLE2_ANGLE, TABLE2_ANGLE),) * 3,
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
        workspace = evaluate(
            mechanism, grid, path, chunks=chunks, workers=workers, progress=progress
        )
        label_workspace(workspace, workers=workers, progress=progress)
        positive, negative, _ = bounded_volume_of(workspace, workers=workers, progress=progress)
    return BoundedOrientationVolume(grid.n[0], positive, negative, time.perf_counter() - start)


def grid_summary(workspace: Workspace) -> dict:
    """Cell counts of a labelled workspace by aspect (the purpose of paper Table 3).

    For each aspect: its cells, the cells of its largest component, the cells in other
    components (fragments the planner cannot reach from the main one) and their share.
    """
    table = workspace.components
    size = workspace.grid.size
    summary = {"grid": list(workspace.grid.shape), "cells": size}
    for aspect, name in ((1, "positive"), (-1, "negative")):
        of_aspect = table.aspect == aspect
        cells = int(table.cells[of_aspect].sum())
        ordered = np.sort(table.cells[of_aspect])[::-1]
        largest = int(ordered[0]) if ordered.size else 0
        summary[name] = {
            "cells": cells,
            "components": int(of_aspect.sum()),
            "largest": largest,
            "second_largest": int(ordered[1]) if ordered.size > 1 else 0,
            "fragments": cells - largest,
            "fragment_share": (cells - largest) / cells if cells else 0.0,
        }
    reachable = summary["positive"]["largest"] + summary["negative"]["largest"]
    summary["planner_cells"] = reachable
    summary["outside"] = size - summary["positive"]["cells"] - summary["negative"]["cells"]
    return summary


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
