"""The figures a designer compares, for one design: volumes, components, share, margin.

One function, :func:`measure_design`, for a mechanism on a 6-D grid: paper Table 2's
position volumes of both aspects and of their largest components, Table 1's volume at a
fixed orientation, the share of the grid in the largest component and the median
singularity margin over each aspect's largest component (docs/sweeps.md, "What a design
is measured by"). A small grid is evaluated, labelled and projected in memory, one block with no
store; given a store, the design is built there as ``sgpgrid run`` builds it, and read back
through the workspace's checked accessors. Both give the same figures.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from sgpgrid.analysis._checks import check_mechanism
from sgpgrid.analysis._kernels.sample import sample_cells
from sgpgrid.analysis.tables import bounded_volume_of
from sgpgrid.errors import GridError, InputError
from sgpgrid.model.certify import margin
from sgpgrid.model.mechanism import Mechanism
from sgpgrid.stages.evaluate.stage import evaluate_box_counted
from sgpgrid.stages.label.in_memory import BlockComponents, block_components
from sgpgrid.stages.label.projection import MASKS, project_chunk
from sgpgrid.stages.pipeline import build_workspace
from sgpgrid.workspace.components import ComponentTable
from sgpgrid.workspace.grid import Grid

MARGIN_SAMPLES = 512  # cells per largest component whose margin is evaluated (about)
_ASPECTS = ((1, "positive"), (-1, "negative"))


@dataclass(frozen=True)
class DesignMeasures:
    """One design's figures (docs/sweeps.md, "What a design is measured by").

    Attributes
    ----------
    volume_positive, volume_negative : float
        Position volume of each aspect under the grid's bounded orientation (Table 2).
    volume_largest_positive, volume_largest_negative : float
        The same, counting only the aspect's largest 6-D component.
    components_positive, components_negative : int
        Face-connected components of each aspect.
    fixed_volume_positive, fixed_volume_negative : float
        Each aspect's position volume at the fixed orientation (Table 1's unfiltered volume;
        which aspect a design works in at its home orientation depends on its leg order).
    fixed_volume_largest_positive, fixed_volume_largest_negative : float
        The same, of the aspect's largest component (Table 1's filtered volume).
    singularity_free_share : float
        The share of the 6-D grid's cells in its largest component (either aspect): the
        biggest region the platform can move through without meeting a singularity.
    margin_median_positive, margin_median_negative : float
        The median singularity margin (docs/model.md 14.1) over a sample of the cells of the
        aspect's largest component; NaN if the aspect has none.
    seconds : float
        Time taken.
    """

    volume_positive: float
    volume_negative: float
    volume_largest_positive: float
    volume_largest_negative: float
    components_positive: int
    components_negative: int
    fixed_volume_positive: float
    fixed_volume_negative: float
    fixed_volume_largest_positive: float
    fixed_volume_largest_negative: float
    singularity_free_share: float
    margin_median_positive: float
    margin_median_negative: float
    seconds: float

    def as_dict(self) -> dict:
        return asdict(self)


def measure_design(
    mechanism: Mechanism,
    grid: Grid,
    *,
    fixed_orientation=(0.0, 0.0, 0.0),
    margin_samples: int = MARGIN_SAMPLES,
    store=None,
    chunks=None,
    workers: int | None = 1,
) -> DesignMeasures:
    """Every design figure of a mechanism on a 6-D grid.

    Parameters
    ----------
    mechanism : Mechanism
    grid : Grid
        A 6-D grid (bounded orientation, as paper Table 2).
    fixed_orientation : 3 floats
        (alpha, beta, gamma) in radians of the Table 1 volume, on the grid's position axes.
    margin_samples : int
        About this many cells of each largest component have their margin evaluated
        (a fixed hash of the cell index picks them, so the sample depends on the grid only).
    store : path, URL or zarr store, optional
        Build the design's workspace there (resumable, as ``sgpgrid run``); default: in
        memory, with no store.
    chunks : tuple of int, optional
        The store's chunk shape (default: chosen as for :func:`~sgpgrid.build_workspace`).
    workers : int, optional
        Threads for a store's stages (the in-memory path runs on the calling thread).

    Returns
    -------
    DesignMeasures

    Raises
    ------
    InputError
        For a mechanism that is not a Mechanism, or a bad orientation or sample count.
    GridError
        For a grid that is not 6-D.

    Examples
    --------
    The paper's mechanism on a coarse Table 2 grid (5 nodes per axis):

    >>> from sgpgrid import Grid, Mechanism, paper
    >>> from sgpgrid.analysis.design import measure_design
    >>> found = measure_design(Mechanism.paper(), Grid(*zip(*paper.TABLE2_BOUNDS), 5))
    >>> round(found.volume_positive, 6), found.components_positive
    (5.76, 2)
    """
    check_mechanism(mechanism)
    orientation = _orientation(fixed_orientation)
    samples = _samples(margin_samples)
    if not isinstance(grid, Grid) or grid.ndim != 6:
        raise GridError(f"a design needs a 6-D grid, got {_grid_text(grid)}")
    start = time.perf_counter()
    if store is None:
        figures = _in_memory(mechanism, grid, samples)
    else:
        figures = _on_store(mechanism, grid, store, samples, chunks, workers)
    figures.update(_fixed_volumes(mechanism, grid, orientation))
    return DesignMeasures(**figures, seconds=time.perf_counter() - start)


def _in_memory(mechanism: Mechanism, grid: Grid, samples: int) -> dict:
    # no interval test of the whole box first: a design's grid is never wholly outside the
    # leg limits in practice, and the test costs as much as a small design's labelling
    state, _, _, _ = evaluate_box_counted(mechanism, grid, skip=False)
    found = block_components(state)
    table = found.table
    largest = [found.local_label(table.largest(a)) for a, _ in _ASPECTS]
    masks = project_chunk(state, found.local.reshape(state.shape), tuple(largest), found.rows)
    cells = {name: int(np.count_nonzero(m)) for name, m in zip(MASKS, masks, strict=True)}
    figures = _volumes(cells, table, grid)
    for aspect, name in _ASPECTS:
        chosen = _sample_block(found, table.largest(aspect), table, grid, samples)
        figures[f"margin_median_{name}"] = _median_margin(mechanism, grid, chosen)
    return figures


def _on_store(mechanism: Mechanism, grid: Grid, store, samples: int, chunks, workers) -> dict:
    workspace = build_workspace(
        mechanism, grid, store, stages=("label",), chunks=chunks, workers=workers, progress=False
    )
    positive, negative, masks = bounded_volume_of(workspace, workers=workers, progress=False)
    table = workspace.components
    figures = _volumes({name: masks.cells(name) for name in MASKS}, table, grid)
    for aspect, name in _ASPECTS:
        chosen = _sample_store(workspace, table.largest(aspect), table, samples)
        figures[f"margin_median_{name}"] = _median_margin(mechanism, grid, chosen)
    return figures


def _volumes(cells: dict, table: ComponentTable, grid: Grid) -> dict:
    v = grid.cell_volume
    largest = max((int(table.cells[table.largest(a) - 1]) for a, _ in _ASPECTS if table.count(a)),
                  default=0)  # fmt: skip
    return {
        "volume_positive": cells["positive"] * v,
        "volume_negative": cells["negative"] * v,
        "volume_largest_positive": cells["largest_positive"] * v,
        "volume_largest_negative": cells["largest_negative"] * v,
        "components_positive": table.count(1),
        "components_negative": table.count(-1),
        "singularity_free_share": largest / grid.size,
    }


def _fixed_volumes(mechanism: Mechanism, grid: Grid, orientation) -> dict:
    """Table 1's volumes on the grid's position axes at one orientation (in memory)."""
    fixed = Grid(grid.lower[:3], grid.upper[:3], grid.n[:3], orientation=orientation)
    state, _, _, _ = evaluate_box_counted(mechanism, fixed, skip=False)
    table = block_components(state).table
    figures = {}
    for aspect, name in _ASPECTS:
        largest = table.largest(aspect)
        cells = int(table.cells[table.aspect == aspect].sum())
        largest_cells = int(table.cells[largest - 1]) if largest else 0
        figures[f"fixed_volume_{name}"] = cells * fixed.cell_volume
        figures[f"fixed_volume_largest_{name}"] = largest_cells * fixed.cell_volume
    return figures


def _stride(cells: int, samples: int) -> int:
    return max(1, cells // samples)


def _sample_block(found: BlockComponents, component, table, grid: Grid, samples: int):
    """The sampled cells (global flat indices) of ``component`` in an in-memory grid."""
    if component == 0:
        return np.zeros(0, np.int64)
    length = grid.shape[-1]
    stride = _stride(int(table.cells[component - 1]), samples)
    wanted = found.local_label(component)
    while True:
        out = np.empty(8 * samples + 1024, np.int64)
        count = sample_cells(
            found.local, found.rows, length, wanted, stride, found.rows * length, out
        )
        if count < out.size:
            return out[:count]
        stride *= 2  # a full buffer means the sample is cut short: sample more thinly


def _sample_store(workspace, component, table: ComponentTable, samples: int):
    """The sampled cells of ``component`` read chunk by chunk from a store's labels, the
    chunks its bounding box meets only; the same cells as :func:`_sample_block`."""
    if component == 0:
        return np.zeros(0, np.int64)
    labels = workspace.labels
    chunks = np.asarray(labels.chunks)
    shape = np.asarray(labels.shape)
    lo = table.bbox_lo[component - 1] // chunks
    hi = table.bbox_hi[component - 1] // chunks
    stride = _stride(int(table.cells[component - 1]), samples)
    while True:
        picked = [_sample_chunk(labels, lo + offset, chunks, shape, component, stride, samples)
                  for offset in np.ndindex(*(hi - lo + 1))]  # fmt: skip
        if all(p is not None for p in picked):
            return np.sort(np.concatenate(picked)) if picked else np.zeros(0, np.int64)
        stride *= 2


def _sample_chunk(labels, offset, chunks, shape, component, stride, samples):
    index = tuple(int(i) for i in offset)
    block = np.ascontiguousarray(labels.read_chunk(index))
    origin = np.asarray(index) * chunks
    flat = block.reshape(-1)
    length = block.shape[-1]
    rows = np.flatnonzero(flat.reshape(-1, length).any(axis=1)).astype(np.int64)
    lead = np.unravel_index(rows, block.shape[:-1]) if rows.size else [rows] * (block.ndim - 1)
    coords = [c + o for c, o in zip(lead, origin[:-1], strict=True)] + [
        np.full_like(rows, origin[-1])
    ]
    first = np.ravel_multi_index(coords, tuple(shape)).astype(np.int64)
    out = np.empty(8 * samples + 1024, np.int64)
    count = sample_cells(flat, rows, length, component, stride, first, out)
    return out[:count] if count < out.size else None


def _median_margin(mechanism: Mechanism, grid: Grid, cells: np.ndarray) -> float:
    if cells.size == 0:
        return math.nan
    index = np.unravel_index(cells, grid.shape)
    poses = np.stack([grid.nodes(a)[index[a]] for a in range(6)], axis=1)
    return float(np.median(margin(mechanism, poses, parallel=False)))


def _orientation(value) -> tuple[float, float, float]:
    try:
        angles = tuple(float(a) for a in value)
    except (TypeError, ValueError):
        raise InputError(f"fixed_orientation must be 3 angles in radians, got {value!r}") from None
    if len(angles) != 3 or not all(math.isfinite(a) for a in angles):
        raise InputError(f"fixed_orientation must be 3 finite angles in radians, got {value!r}")
    return angles


def _samples(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise InputError(f"margin_samples must be a positive integer, got {value!r}")
    return int(value)


def _grid_text(grid) -> str:
    return f"a {grid.ndim}-D grid" if isinstance(grid, Grid) else type(grid).__name__
