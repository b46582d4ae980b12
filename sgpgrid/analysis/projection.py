"""Projection of a 6-D workspace onto position space (paper sections 3.4 and 5.1-5.2).

A position cell counts for an aspect if any cell above it (any orientation) is in that
aspect; "largest" counts only cells of the aspect's largest face-connected component (the
paper's *filtered* workspace). See docs/model.md section 7.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sgpgrid.stages.label.projection import project_chunk, read_projection
from sgpgrid.store import Execution
from sgpgrid.store.blocks import read_block
from sgpgrid.store.occupancy import chunk_counts
from sgpgrid.store.occupancy import occupied as occupied_chunks_of
from sgpgrid.store.task import ChunkTask
from sgpgrid.workspace import Workspace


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


class _ProjectChunk(ChunkTask):
    """Project one chunk onto position space (picklable: runs on threads or Dask workers)."""

    def __init__(self, workspace: Workspace, largest: tuple[int, int], occupied: np.ndarray):
        super().__init__(workspace.store)
        self.largest = largest
        self.occupied = occupied  # per chunk: whether it holds a cell of either aspect

    def __call__(self, index):
        if not self.occupied[index]:
            return None  # no cell of either aspect: nothing to project
        block = read_block(self.array("state"), index, expected=True)
        labels = (
            read_block(self.array("labels"), index, expected=True) if any(self.largest) else None
        )
        return project_chunk(block, labels, self.largest)


def position_masks(
    workspace: Workspace, *, workers=None, progress=True, client=None
) -> PositionMasks:
    """Project a workspace onto position space (both aspects; largest components if labelled).

    A labelling run records the projection as it writes the labels; it is read from there.
    Otherwise (a store labelled by sgpgrid 0.3 or earlier, or not labelled) chunks with the
    same position range are projected and OR-ed together, so memory is the position grid
    (nx ny nz bytes, 4 times) plus a few chunks; chunks the evaluation recorded as holding
    no cell of either aspect are not read.

    Parameters
    ----------
    workspace : Workspace
        An evaluated workspace (labelled, for the largest components).
    workers, progress, client
        As for :class:`~sgpgrid.workspace.Execution`.

    Returns
    -------
    PositionMasks
    """
    workspace.require_complete("evaluate", "run `sgpgrid evaluate` first")
    labelled = workspace.stage_complete("label")
    if labelled and workspace.stages["label"].get("projection"):
        masks = read_projection(workspace.group)
        if masks is not None:
            return PositionMasks(*masks, cell_volume=workspace.grid.cell_volume)
    largest = (
        (workspace.largest_component(1), workspace.largest_component(-1)) if labelled else (0, 0)
    )
    occupied = occupied_chunks_of(chunk_counts(workspace))
    masks = np.zeros((4, *workspace.grid.shape[:3]), bool)
    task = _ProjectChunk(workspace, largest, occupied)
    execution = Execution(workers, progress, client)
    for index, out in execution.map(task, workspace.all_chunks(), "project"):
        if out is not None:
            sl = workspace.chunk_slices(index)[:3]
            masks[(slice(None), *sl)] |= out.astype(bool)
    if not labelled:
        masks[2:] = False
    return PositionMasks(*masks, cell_volume=workspace.grid.cell_volume)
