"""Components of a grid held in memory as one block: the labeller's kernels without a store.

For grids small enough to hold whole (a design sweep's designs): one union-find pass over
the block gives every component, so the labeller's cross-chunk merge and relabel passes are
not needed. Ids follow the store's rule (largest first, ties by the representative), so the
table equals the one :func:`sgpgrid.label` writes for the same grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sgpgrid.errors import GridError
from sgpgrid.stages.label._kernels import unionfind as uf
from sgpgrid.stages.label.stage import table_from_rows
from sgpgrid.workspace.components import ComponentTable


@dataclass(frozen=True, eq=False)
class BlockComponents:
    """The components of one in-memory grid.

    Attributes
    ----------
    table : ComponentTable
        Ids 1..N by decreasing size, as the store's.
    local : ndarray of int32
        The block's labels, flattened in C order, in the kernel's own numbering (0 outside).
    local_of_id : ndarray of int64
        ``local_of_id[i - 1]`` is component ``i``'s number in :attr:`local`.
    rows : ndarray of int64
        The block's nonempty rows (along its last axis).
    """

    table: ComponentTable
    local: np.ndarray
    local_of_id: np.ndarray
    rows: np.ndarray

    def local_label(self, component: int) -> int:
        """Component id -> its number in :attr:`local` (0 for id 0, "none")."""
        return int(self.local_of_id[component - 1]) if component > 0 else 0


def block_components(state: np.ndarray) -> BlockComponents:
    """Face-connected components of an int8 grid of +1 / -1 / 0 held in memory.

    Parameters
    ----------
    state : ndarray of int8
        The grid, C-contiguous (copied if not), 1 to 6 dimensions.

    Returns
    -------
    BlockComponents

    Raises
    ------
    GridError
        If ``state`` is not int8 or holds values other than -1, 0 and +1.

    Examples
    --------
    >>> import numpy as np
    >>> from sgpgrid.stages.label.in_memory import block_components
    >>> state = np.array([[1, 1, 0, -1], [0, 1, 0, -1], [1, 0, 0, 0]], np.int8)
    >>> found = block_components(state)
    >>> found.table.cells.tolist(), found.table.aspect.tolist()
    [[3, 2, 1], [1, -1, 1]]
    """
    state = np.asarray(state)
    if state.dtype != np.int8 or not 1 <= state.ndim <= 6:
        raise GridError(f"state must be a 1-6 D int8 array, got {state.ndim}-D {state.dtype}")
    flat = np.ascontiguousarray(state).reshape(-1)
    shape = np.asarray(state.shape, np.int64)
    rows = uf.nonempty_rows(flat, int(state.shape[-1]))
    local = np.zeros(flat.size, np.int32)
    k = uf.label_chunk(flat, shape, rows, local)
    if k < 0:
        raise GridError("state holds values other than -1, 0 and +1")
    origin = np.zeros(state.ndim, np.int64)
    stats = uf.chunk_stats(flat, local, shape, rows, k, origin, uf.c_strides(shape))
    # the store's numbering (stages/label/passes.py): largest first, ties by representative
    order = np.lexsort((stats[:, uf.STAT_REP], -stats[:, uf.STAT_CELLS]))
    table = table_from_rows(stats[order], tuple(state.shape))
    return BlockComponents(table, local, (order + 1).astype(np.int64), rows)
