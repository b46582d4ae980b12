"""The cells of one component and their clearance, in a compact structure read from the store.

A component holds a small share of the grid's cells, so the planner keeps only those: their
flat C-order indices, sorted (membership by binary search), and their clearance beside them.
They are gathered chunk by chunk through the workspace's checked accessors, reading only the
chunks that the component's bounding box touches, so the dense grid is never in memory:
12 bytes per component cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sgpgrid.errors import InputError, StoreDamagedError
from sgpgrid.stages.registry import require_complete
from sgpgrid.store import Execution
from sgpgrid.store.chunking import chunk_slices
from sgpgrid.workspace import Workspace, open_workspace

PLANNING_STAGES = ("evaluate", "label", "clearance")


@dataclass(frozen=True, eq=False)
class ComponentCells:
    """The cells of one component, sorted, with their clearance.

    Attributes
    ----------
    id : int
        The component id (1 is the largest of the workspace).
    aspect : int
        +1 or -1: the sign of det K throughout the component.
    cells : int64 (N,)
        Flat C-order indices of the component's cells, ascending.
    clearance : float32 (N,)
        Each cell's distance, in cell widths, to the nearest cell outside the component.
    shape : int64 (d,)
        The grid's shape.
    lower, spacing : float64 (d,)
        The grid's first node and cell width per axis: index coordinates are
        ``(pose - lower) / spacing``.
    """

    id: int
    aspect: int
    cells: np.ndarray
    clearance: np.ndarray
    shape: np.ndarray
    lower: np.ndarray
    spacing: np.ndarray

    def __len__(self) -> int:
        return int(self.cells.size)

    @property
    def nbytes(self) -> int:
        return int(self.cells.nbytes + self.clearance.nbytes)


def load_component(
    workspace: Workspace,
    component: int,
    *,
    workers: int | None = None,
    progress: bool = True,
    client=None,
) -> ComponentCells:
    """Read component ``component``'s cells and clearance from a labelled workspace.

    Parameters
    ----------
    workspace : Workspace
    component : int
        The component id (1 is the largest).
    workers, progress, client
        Threads, a progress bar, or a Dask client for reading the chunks.

    Raises
    ------
    StageMissingError
        If the workspace lacks a stage planning reads (the message names the command that
        adds it).
    InputError
        If there is no such component.
    StoreDamagedError
        If a chunk is damaged, or the labels disagree with the component table.
    """
    require_planning_stages(workspace)
    table = workspace.components
    if isinstance(component, bool) or not isinstance(component, (int, np.integer)):
        raise InputError(f"a component id is an integer, got {component!r}")
    if not 1 <= component <= len(table):
        raise InputError(f"component {component} does not exist (ids 1 to {len(table)})")
    row = component - 1
    lo, hi = table.bbox_lo[row], table.bbox_hi[row]
    chunks = [c for c in workspace.all_chunks() if _touches(workspace, c, lo, hi)]
    task = _GatherChunk(workspace, component)
    execution = Execution(workers, progress, client)
    parts = dict(execution.map(task, chunks, f"component {component}"))
    empty = (np.zeros(0, np.int64), np.zeros(0, np.float32))
    cells = np.concatenate([parts.get(c, empty)[0] for c in chunks] or [empty[0]])
    values = np.concatenate([parts.get(c, empty)[1] for c in chunks] or [empty[1]])
    del parts  # memory: a component of a 41^6 grid has 24 M cells
    if cells.size != int(table.cells[row]):
        raise StoreDamagedError(
            f"{workspace.location}: component {component} has {int(table.cells[row])} cells in "
            f"the component table but {cells.size} in the labels; the store is damaged: "
            f"`sgpgrid verify {workspace.location}` lists the damage"
        )
    order = np.argsort(cells, kind="stable")
    cells, values = cells[order], values[order]
    del order
    grid = workspace.grid
    return ComponentCells(
        id=int(component),
        aspect=int(table.aspect[row]),
        cells=np.ascontiguousarray(cells),
        clearance=np.ascontiguousarray(values, dtype=np.float32),  # as stored
        shape=np.asarray(grid.shape, np.int64),
        lower=np.asarray(grid.lower, np.float64),
        spacing=np.asarray(grid.spacing, np.float64),
    )


def require_planning_stages(workspace: Workspace) -> None:
    """Raise :class:`~sgpgrid.errors.StageMissingError` unless every stage planning reads is
    complete."""
    for stage in PLANNING_STAGES:
        require_complete(workspace, stage, "planning")


def _touches(workspace: Workspace, chunk, lo, hi) -> bool:
    slices = workspace.chunk_slices(chunk)
    return all(s.start <= h and s.stop > l for s, l, h in zip(slices, lo, hi, strict=True))


class _GatherChunk:
    """The component's cells (global flat indices) and clearance in one chunk (picklable).

    It carries the store object and opens the workspace, in whichever process runs it, on
    first use: both arrays are read through the workspace's checked accessors.
    """

    def __init__(self, workspace: Workspace, component: int):
        self.store = workspace.store
        self.component = component
        self.shape = workspace.grid.shape
        self.chunks = workspace.chunks
        self._arrays = None

    def __getstate__(self):
        return self.__dict__ | {"_arrays": None}

    def _open(self):
        if self._arrays is None:
            workspace = open_workspace(self.store)
            self._arrays = workspace.labels, workspace.clearance
        return self._arrays

    def __call__(self, index):
        labels, clearance = self._open()
        slices = chunk_slices(index, self.chunks, self.shape)
        region = tuple(slice(0, s.stop - s.start) for s in slices)
        block = labels.read_chunk(index)[region]
        local = np.flatnonzero(block.reshape(-1) == self.component)
        if local.size == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.float32)
        values = clearance.read_chunk(index)[region]
        coords = np.unravel_index(local, block.shape)
        origin = [s.start for s in slices]
        flat = np.ravel_multi_index(
            tuple(c + o for c, o in zip(coords, origin, strict=True)), self.shape
        ).astype(np.int64)
        return flat, values.reshape(-1)[local]
